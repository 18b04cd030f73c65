# rigsaave: SAAVE with the full RTS smoother over an LCM log (docs/saave-evaluation.md).
# rigsaave_core is shared with rigeval, so the evaluation measures what the tool writes.
file(GLOB RIGSAAVE_CORE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER RIGSAAVE_CORE_SRC EXCLUDE REGEX ".*/main\\.cpp$")
add_library(rigsaave_core STATIC ${RIGSAAVE_CORE_SRC})
target_include_directories(rigsaave_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rigsaave_core PUBLIC tumble_common tumble_io tumble_lcmtypes)
tumble_set_warnings(rigsaave_core)
tumble_apply_sanitizers(rigsaave_core)

add_executable(rigsaave main.cpp)
target_link_libraries(rigsaave PRIVATE rigsaave_core tumble_cli)
tumble_set_warnings(rigsaave)
tumble_apply_sanitizers(rigsaave)
