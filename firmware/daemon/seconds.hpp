// The configuration gives durations in seconds (daemon/config.hpp); the clock and the devices
// count ns on CLOCK_MONOTONIC (docs/design.md "One clock").
#pragma once

#include <cstdint>

namespace tumble::rigd {

constexpr int64_t seconds_to_ns(double s) { return static_cast<int64_t>(s * 1e9); }

}  // namespace tumble::rigd
