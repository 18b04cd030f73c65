# rigmap: the host mapper (Ceres, PCL, Eigen, LCM). The library rigmap_core holds every
# host/<module>/*.cpp; executables live in host/app/ (added below when present).
file(GLOB_RECURSE RIGMAP_CORE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
list(FILTER RIGMAP_CORE_SRC EXCLUDE REGEX "/app/")
if(NOT RIGMAP_CORE_SRC)
  return()
endif()
add_library(rigmap_core STATIC ${RIGMAP_CORE_SRC})
target_include_directories(rigmap_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# PCL and Ceres headers are not warning-clean under our flags: include them as system headers.
target_include_directories(rigmap_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(rigmap_core PUBLIC tumble_common tumble_lcmtypes Ceres::ceres
                      ${PCL_LIBRARIES})
target_compile_definitions(rigmap_core PUBLIC ${PCL_DEFINITIONS})
tumble_set_warnings(rigmap_core)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt)
  add_subdirectory(app)
endif()
