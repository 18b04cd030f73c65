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

# toml++ is used header-only (common/config/reader.cpp): Debian's CMake package points at its
# shared library, which is built with exceptions; the header is architecture-independent, so
# the arm64 cross build finds it too.
find_path(TOMLPP_INCLUDE_DIR toml++/toml.h)
tumble_require(TOMLPP_INCLUDE_DIR libtomlplusplus-dev)

find_package(Threads REQUIRED)

# JSON output of rigd and the tools (header-only, architecture-independent: the arm64 cross
# build finds the same /usr/share/cmake package, see cmake/toolchain-aarch64.cmake).
find_package(nlohmann_json 3 QUIET)
tumble_require(nlohmann_json_FOUND nlohmann-json3-dev)

# rigsim's run.yaml. Debian's 0.7 package exports the target `yaml-cpp` (no namespace).
if(TUMBLE_BUILD_TOOLS)
  find_package(yaml-cpp QUIET)
  tumble_require(yaml-cpp_FOUND libyaml-cpp-dev)
endif()

# CLI11 (header-only): every program's command line (tools/cli/cli.hpp).
find_package(CLI11 2.1 CONFIG QUIET)
tumble_require(CLI11_FOUND libcli11-dev)
# Cross builds find the host's package (architecture-independent headers), whose include
# folder is the host's /usr/include: given to the cross compiler, that would put the host's C
# headers before its own. Expose only CLI/ there, through a folder of its own.
get_target_property(_tumble_cli11_inc CLI11::CLI11 INTERFACE_INCLUDE_DIRECTORIES)
if(CMAKE_CROSSCOMPILING AND _tumble_cli11_inc STREQUAL "/usr/include")
  set(_tumble_cli11_only ${CMAKE_BINARY_DIR}/cli11-include)
  file(MAKE_DIRECTORY ${_tumble_cli11_only})
  file(CREATE_LINK ${_tumble_cli11_inc}/CLI ${_tumble_cli11_only}/CLI SYMBOLIC)
  set_target_properties(CLI11::CLI11 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES
                                                ${_tumble_cli11_only})
endif()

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
