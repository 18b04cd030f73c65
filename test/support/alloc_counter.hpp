// Counting replacement of the global allocation functions, for the tests and benches that
// check the real-time path makes no heap allocation per frame or sample (docs/design.md
// "Conventions"). Include it from exactly ONE translation unit of an executable: a program
// may replace operator new only once.
//
// Counted: every operator new / new[] (plain, nothrow and over-aligned; new[] and nothrow
// forward to the replaced plain form by the standard library's definition). Not counted:
// malloc called directly, which is how Eigen allocates its dynamic-size matrices, so a path
// using those needs EIGEN_RUNTIME_NO_MALLOC as well.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace tumble::test {

inline std::atomic<uint64_t> g_allocations{0};

// Allocations so far; take the difference around the code under test.
inline uint64_t allocations() { return g_allocations.load(std::memory_order_relaxed); }

}  // namespace tumble::test

// gcc sees free() of operator new's memory as a mismatched pair even inside the replacement
// pair itself; here both sides are ours and both use malloc/free.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
    tumble::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}

void* operator new(std::size_t n, std::align_val_t al) {
    tumble::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    const auto a = static_cast<std::size_t>(al);
    // aligned_alloc wants a size that is a multiple of the alignment.
    const std::size_t rounded = (n + a - 1) / a * a;
    if (void* p = std::aligned_alloc(a, rounded ? rounded : a)) return p;
    throw std::bad_alloc();
}

void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
