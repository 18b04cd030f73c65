# rigsim: the simulator of the rig and its world (docs/rigsim.md).
file(GLOB RIGSIM_CORE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER RIGSIM_CORE_SRC EXCLUDE REGEX ".*/main\\.cpp$")
add_library(rigsim_core STATIC ${RIGSIM_CORE_SRC})
target_include_directories(rigsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# run.lcm is rigd's replay of the run folder (firmware/daemon/replay.hpp): rigsim needs rigd.
if(NOT TARGET rigd_core)
  message(FATAL_ERROR "rigsim writes run.lcm through rigd's replay: build the firmware too")
endif()
target_link_libraries(rigsim_core PUBLIC tumble_common tumble_lcmtypes rigd_core PRIVATE yaml-cpp)
tumble_set_warnings(rigsim_core)
tumble_apply_sanitizers(rigsim_core)

add_executable(rigsim main.cpp)
target_link_libraries(rigsim PRIVATE rigsim_core tumble_cli)
tumble_set_warnings(rigsim)
tumble_apply_sanitizers(rigsim)
