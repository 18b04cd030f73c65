# rigd and its drivers: common + LCM + POSIX only, so it cross-builds for arm64
# (cmake/toolchain-aarch64.cmake, docs/deploy-drivers.md). No PCL, no Ceres here.
file(GLOB RIGD_CORE_SRC CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/drivers/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/devices/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/devices/*/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/daemon/*.cpp)
add_library(rigd_core STATIC ${RIGD_CORE_SRC})
# Include root is firmware/, so "drivers/serial_port.hpp" and "devices/...".
target_include_directories(rigd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rigd_core PUBLIC tumble_common tumble_io tumble_lcmtypes Threads::Threads)
tumble_set_warnings(rigd_core)
tumble_apply_sanitizers(rigd_core)

add_executable(rigd app/rigd_main.cpp)
target_link_libraries(rigd PRIVATE rigd_core tumble_cli)
tumble_set_warnings(rigd)
tumble_apply_sanitizers(rigd)
