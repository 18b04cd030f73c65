# Google Benchmark harnesses: one executable per file. They print figures; they are not tests.
file(GLOB TUMBLE_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${TUMBLE_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tumble_common benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE TUMBLE_TEST_DATA="${CMAKE_SOURCE_DIR}/test/data")
  tumble_set_warnings(${name})
endforeach()
