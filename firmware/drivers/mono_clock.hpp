// The rig's one clock (docs/design.md "One clock"): CLOCK_MONOTONIC in ns, and the sample of both
// clocks that feeds tumble::time::RealtimeMonoMap (common/time/realtime_mono.hpp).
#pragma once

#include <cstdint>

#include "time/realtime_mono.hpp"

namespace tumble::drivers {

int64_t mono_now_ns();
int64_t realtime_now_ns();

// CLOCK_MONOTONIC read before and after CLOCK_REALTIME: the bracket bounds the sample's error.
time::ClockSample sample_clocks();

// Sleeps until a CLOCK_MONOTONIC instant (absolute, so EINTR cannot stretch the wait).
void sleep_until_mono_ns(int64_t mono_ns);

}  // namespace tumble::drivers
