# rigmap, the host mapper executable (docs/rigmap.md): the LCM log reader, the live LCM
# subscriber and the output writers around rigmap_core's pipeline.
add_executable(rigmap main.cpp live.cpp outputs.cpp)
target_link_libraries(rigmap PRIVATE rigmap_core tumble_io tumble_cli Threads::Threads)
tumble_set_warnings(rigmap)

# rigmap_bench: the cost figures (docs/rigmap.md "Figures"): scans/s on one core per method,
# per-stage time, peak RSS, the Stretch/ICP cost ratio.
add_executable(rigmap_bench bench_main.cpp)
target_link_libraries(rigmap_bench PRIVATE rigmap_core tumble_io tumble_cli)
tumble_set_warnings(rigmap_bench)
