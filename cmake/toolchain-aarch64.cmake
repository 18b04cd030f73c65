# Cross build for the rig's Raspberry Pi 4 (arm64, Debian bookworm) with Debian's multiarch
# cross toolchain: g++-aarch64-linux-gnu (its libc and libstdc++ live in /usr/aarch64-linux-gnu)
# and qemu-aarch64-static to run the tests on the build machine. Exact commands, and why the
# arm64 libraries come from a sysroot folder rather than `apt-get install liblcm-dev:arm64`
# (that removes the amd64 liblcm-dev and lcm-gen): docs/deploy-drivers.md.
#
#   cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64.cmake \
#         -DTUMBLE_BUILD_HOST=OFF -DTUMBLE_BUILD_TOOLS=OFF -DTUMBLE_BUILD_BENCHMARKS=OFF
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# Where the arm64 packages that the cross toolchain lacks (liblcm, glib, gtest) are unpacked
# (dpkg -x). Installed :arm64 packages under /usr/lib/aarch64-linux-gnu are found as well.
set(TUMBLE_ARM64_SYSROOT "/opt/tumble-arm64" CACHE PATH "unpacked arm64 libraries (dpkg -x)")
set(_tumble_arm64_libs
    ${TUMBLE_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu ${TUMBLE_ARM64_SYSROOT}/lib/aarch64-linux-gnu)

set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu ${TUMBLE_ARM64_SYSROOT})
# Build tools (lcm-gen) are the host's; libraries only the target's; headers and CMake package
# files also from the host, since those used here are architecture-independent (Eigen, LCM
# headers) or live under the arch-qualified lib/aarch64-linux-gnu/cmake (GTest).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# liblcm.so.1 needs libglib-2.0.so.0: let the linker find the arm64 one for the check.
string(JOIN ":" _tumble_arm64_path ${_tumble_arm64_libs} /usr/lib/aarch64-linux-gnu)
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_tumble_arm64_path}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_tumble_arm64_path}")

# Test executables (and gtest_discover_tests) run under user-mode QEMU: -L gives the guest
# its loader and libc, -E the library path of the unpacked packages.
find_program(TUMBLE_QEMU_AARCH64 qemu-aarch64-static REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR
    ${TUMBLE_QEMU_AARCH64} -L /usr/aarch64-linux-gnu -E LD_LIBRARY_PATH=${_tumble_arm64_path})
