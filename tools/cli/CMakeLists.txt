# tumble_cli: the command-line edge shared by every program (tools/cli/cli.hpp): CLI11 and the
# exit-code rule of common/util/exit_codes.hpp. Header-only; added from the top level because
# rigd (firmware/) uses it too, also when TUMBLE_BUILD_TOOLS is off (the arm64 build).
add_library(tumble_cli INTERFACE)
target_include_directories(tumble_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(tumble_cli INTERFACE CLI11::CLI11)
