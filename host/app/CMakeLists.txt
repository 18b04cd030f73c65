# rigmap, the host mapper executable (docs/rigmap.md): the LCM log reader, the live LCM
# subscriber and the output writers around rigmap_core's pipeline.
add_executable(rigmap main.cpp lcm_log.cpp live.cpp outputs.cpp)
target_link_libraries(rigmap PRIVATE rigmap_core Threads::Threads)
tumble_set_warnings(rigmap)
