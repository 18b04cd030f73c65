# Each dependency is a Debian bookworm package; a missing one stops the configure step with
# the package name and the command that installs it.
macro(tumble_require found pkg)
  if(NOT ${found})
    message(FATAL_ERROR "tumble: missing dependency '${pkg}'. Install it with:\n"
                        "  sudo apt-get install -y ${pkg}\n"
                        "or install everything the project needs with:  sudo tools/setup")
  endif()
endmacro()

find_package(Eigen3 3.3 QUIET NO_MODULE)
tumble_require(Eigen3_FOUND libeigen3-dev)

# Debian's liblcm-dev ships no CMake package and a .pc that needs glib's -dev: find it directly.
find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp)
find_library(LCM_LIBRARY lcm)
tumble_require(LCM_INCLUDE_DIR liblcm-dev)
tumble_require(LCM_LIBRARY liblcm-dev)
if(NOT TARGET lcm::lcm)
  add_library(lcm::lcm UNKNOWN IMPORTED)
  set_target_properties(lcm::lcm PROPERTIES IMPORTED_LOCATION ${LCM_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES ${LCM_INCLUDE_DIR})
endif()
find_program(LCM_GEN lcm-gen)
tumble_require(LCM_GEN liblcm-bin)
find_program(LCM_LOGGER lcm-logger)
tumble_require(LCM_LOGGER liblcm-bin)

find_package(Threads REQUIRED)

if(TUMBLE_BUILD_TESTS)
  find_package(GTest QUIET)
  tumble_require(GTest_FOUND libgtest-dev)
endif()

if(TUMBLE_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  tumble_require(benchmark_FOUND libbenchmark-dev)
endif()

if(TUMBLE_BUILD_HOST)
  find_package(Ceres QUIET)
  tumble_require(Ceres_FOUND libceres-dev)
  find_package(PCL 1.12 QUIET COMPONENTS common io kdtree search filters features)
  tumble_require(PCL_FOUND libpcl-dev)
endif()
