// Thread CPU time, the clock of every stage figure of the mapper (docs/rigmap.md "Figures"):
// per core and immune to other processes' load on a shared machine, unlike wall time.
#pragma once

#include <ctime>

namespace tumble::icp {

/// CPU time consumed by the calling thread [s].
inline double thread_cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace tumble::icp
