# The file edge shared by the programs: the one LCM log reader (docs/lcm.md), /proc/self/status.
# Not part of the no-I/O core (common/); also in rigd (proc_status: --stats).
add_library(tumble_io STATIC lcm_log.cpp proc_status.cpp)
target_include_directories(tumble_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tumble_io PUBLIC tumble_common)
tumble_set_warnings(tumble_io)
tumble_apply_sanitizers(tumble_io)
