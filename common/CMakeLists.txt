# LCM message types, generated at build time (package rig).
file(GLOB TUMBLE_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lcm/*.lcm)
set(TUMBLE_LCM_OUT ${CMAKE_CURRENT_BINARY_DIR}/lcmgen)
set(TUMBLE_LCM_HEADERS)
set(TUMBLE_LCM_PY)
foreach(f ${TUMBLE_LCM_FILES})
  get_filename_component(n ${f} NAME_WE)
  list(APPEND TUMBLE_LCM_HEADERS ${TUMBLE_LCM_OUT}/rig/${n}.hpp)
  list(APPEND TUMBLE_LCM_PY ${TUMBLE_LCM_OUT}/py/rig/${n}.py)
endforeach()
add_custom_command(
  OUTPUT ${TUMBLE_LCM_HEADERS} ${TUMBLE_LCM_PY}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TUMBLE_LCM_OUT}/py
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${TUMBLE_LCM_OUT} ${TUMBLE_LCM_FILES}
  COMMAND ${LCM_GEN} --python --ppath ${TUMBLE_LCM_OUT}/py ${TUMBLE_LCM_FILES}
  DEPENDS ${TUMBLE_LCM_FILES}
  COMMENT "lcm-gen: rig message types")
add_custom_target(tumble_lcmgen DEPENDS ${TUMBLE_LCM_HEADERS})
add_library(tumble_lcmtypes INTERFACE)
add_dependencies(tumble_lcmtypes tumble_lcmgen)
target_include_directories(tumble_lcmtypes SYSTEM INTERFACE ${TUMBLE_LCM_OUT})
target_link_libraries(tumble_lcmtypes INTERFACE lcm::lcm)

# The no-I/O core: codecs, time, SAAVE, geometry. One folder per module; every .cpp below
# common/ (except generated code and the sensor emulators) is part of the library.
file(GLOB_RECURSE TUMBLE_COMMON_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
list(FILTER TUMBLE_COMMON_SRC EXCLUDE REGEX ".*/emulate/.*")
add_library(tumble_common STATIC ${TUMBLE_COMMON_SRC})
target_include_directories(tumble_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# nlohmann-json: util/json.hpp, the JSON output of rigd and the tools.
target_link_libraries(tumble_common PUBLIC Eigen3::Eigen tumble_lcmtypes nlohmann_json::nlohmann_json)
tumble_set_warnings(tumble_common)
tumble_apply_sanitizers(tumble_common)
# toml++ 3.3's formatter sizes a float's inline width with size_t(log10(|x|)), negative for
# |x| < 1: UBSan's float-cast-overflow in the library's own code (it only picks between an
# inline and a multi-line array, never a value). Not checked in the one file that prints TOML.
if(TUMBLE_SANITIZE)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/config/writer.cpp PROPERTIES
                              COMPILE_OPTIONS -fno-sanitize=float-cast-overflow)
endif()
if(TUMBLE_FUZZ)
  target_compile_options(tumble_common PRIVATE -fsanitize=fuzzer-no-link)
endif()

# The sensors' emulators (no I/O either): rigreplay's fakes and the tests' benches. Their own
# library, so that what rigd ships with does not carry them.
file(GLOB TUMBLE_EMULATE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/emulate/*.cpp)
add_library(tumble_emulate STATIC ${TUMBLE_EMULATE_SRC})
target_link_libraries(tumble_emulate PUBLIC tumble_common)
tumble_set_warnings(tumble_emulate)
tumble_apply_sanitizers(tumble_emulate)
