include(GoogleTest)

# One executable per test file (as small_gicp does), discovered into CTest.
# test/protocol/*: the codecs, also run under ASan+UBSan (label "protocol").
# test/unit/*: everything else of the no-I/O core and the edges.
set(TUMBLE_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

function(tumble_add_test src label)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE TUMBLE_TEST_DATA="${TUMBLE_TEST_DATA}"
                                             TUMBLE_BINARY_DIR="${CMAKE_BINARY_DIR}")
  tumble_set_warnings(${name})
  tumble_apply_sanitizers(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB TUMBLE_PROTOCOL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/protocol/*_test.cpp)
foreach(t ${TUMBLE_PROTOCOL_TESTS})
  tumble_add_test(${t} protocol tumble_common)
endforeach()

file(GLOB TUMBLE_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
foreach(t ${TUMBLE_UNIT_TESTS})
  tumble_add_test(${t} unit tumble_common tumble_lcmtypes)
endforeach()

# Tools run as a user runs them (rigdecode on the real captures, ...).
file(GLOB TUMBLE_TOOL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*_test.cpp)
if(TUMBLE_BUILD_TOOLS)
  foreach(t ${TUMBLE_TOOL_TESTS})
    tumble_add_test(${t} tools tumble_common tumble_emulate tumble_io)
  endforeach()
endif()

# The simulator's physics, ray casting and sensor models (label "sim").
file(GLOB TUMBLE_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*_test.cpp)
if(TARGET rigsim_core)
  foreach(t ${TUMBLE_SIM_TESTS})
    tumble_add_test(${t} sim rigsim_core)
  endforeach()
endif()

# The daemon's drivers and devices (label "firmware"; also cross-built for arm64).
file(GLOB TUMBLE_FIRMWARE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/*_test.cpp)
if(TARGET rigd_core)
  foreach(t ${TUMBLE_FIRMWARE_TESTS})
    tumble_add_test(${t} firmware rigd_core tumble_emulate)
  endforeach()
endif()

# The host mapper (label "host").
file(GLOB TUMBLE_HOST_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/*_test.cpp)
if(TARGET rigmap_core)
  foreach(t ${TUMBLE_HOST_TESTS})
    tumble_add_test(${t} host rigmap_core tumble_io)
  endforeach()
endif()

# Tests that run the programs as a user does need them built first, also when only the
# test target is asked for.
foreach(exe rigdecode rigsim rigreplay rigsaave rigd rigmap rigmap_bench rigeval_saave rigeval_scans)
  if(TARGET ${exe})
    foreach(t ${TUMBLE_TOOL_TESTS} ${TUMBLE_FIRMWARE_TESTS} ${TUMBLE_HOST_TESTS} ${TUMBLE_SIM_TESTS})
      get_filename_component(name ${t} NAME_WE)
      if(TARGET ${name})
        add_dependencies(${name} ${exe})
      endif()
    endforeach()
  endif()
endforeach()

# Every file a document, comment or string cites is in the repository (label "docs"): a Python
# script on the source tree, nothing to build.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME doc_refs
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/doc_refs_test.py)
  set_tests_properties(doc_refs PROPERTIES LABELS docs WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()

# The rig and the host on two machines (docs/host.md "How this page is tested"): rigd and the
# fakes in one network namespace, rigmap --live and lcm-logger in another, set up by
# docs/host.md's marked blocks (label "netns"). Needs root and network namespaces, else it
# exits 77 (skipped). About 80 s on 2 cores; alone, since it times live processes.
if(Python3_Interpreter_FOUND AND TARGET rigd AND TARGET rigmap AND TARGET rigsim AND TARGET rigreplay)
  add_test(NAME two_machine
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/two_machine_test.py
                   ${CMAKE_BINARY_DIR})
  set_tests_properties(two_machine PROPERTIES LABELS netns TIMEOUT 300 SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()

# Damaged logs cost what was damaged: seeded corruptions of a rigsim log through rigsaave and
# rigmap (label "tools"; about 25 s).
if(Python3_Interpreter_FOUND AND TARGET rigsim AND TARGET rigsaave AND TARGET rigmap)
  add_test(NAME corruption
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/corruption_test.py
                   ${CMAKE_BINARY_DIR})
  set_tests_properties(corruption PROPERTIES LABELS tools TIMEOUT 300
                       WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()

# tools/bench's own checks (its TOML writer, config merge, loss accounting; label "tools").
add_test(NAME bench_self_test COMMAND ${PROJECT_SOURCE_DIR}/tools/bench --self-test)
set_tests_properties(bench_self_test PROPERTIES LABELS tools)

# The tree is formatted as .clang-format says (label "format"). Required where warnings are
# errors (tools/test, CI); elsewhere only when clang-format is installed.
find_program(TUMBLE_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(TUMBLE_WERROR)
  tumble_require(TUMBLE_CLANG_FORMAT clang-format-14)
endif()
if(TUMBLE_CLANG_FORMAT)
  add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/tools/check-format)
  set_tests_properties(clang_format PROPERTIES LABELS format
                       ENVIRONMENT CLANG_FORMAT=${TUMBLE_CLANG_FORMAT})
endif()

if(TUMBLE_FUZZ)
  add_subdirectory(fuzz)
endif()
