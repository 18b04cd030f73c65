# libFuzzer targets (clang-14 from Debian). Each is also a CTest test that runs briefly over
# its seed corpus (made from the real captures), so CI exercises them under ASan+UBSan.
set(TUMBLE_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs in CTest")
file(GLOB TUMBLE_FUZZERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(src ${TUMBLE_FUZZERS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tumble_common tumble_io)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  tumble_set_warnings(${name})
  string(REPLACE "_fuzz" "" corpus ${name})
  set(seed ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus-${corpus})
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                   sh -c "mkdir -p ${work} && exec $<TARGET_FILE:${name}> -max_total_time=${TUMBLE_FUZZ_SECONDS} -rss_limit_mb=1024 -print_final_stats=1 ${work} ${seed}")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz;protocol" TIMEOUT 300)
endforeach()
