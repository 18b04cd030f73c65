#include "drivers/mono_clock.hpp"

#include <time.h>

#include <cerrno>

namespace tumble::drivers {
namespace {

int64_t read_clock(clockid_t id) {
    timespec ts{};
    ::clock_gettime(id, &ts);
    return int64_t{ts.tv_sec} * 1'000'000'000 + int64_t{ts.tv_nsec};
}

}  // namespace

int64_t mono_now_ns() { return read_clock(CLOCK_MONOTONIC); }
int64_t realtime_now_ns() { return read_clock(CLOCK_REALTIME); }

time::ClockSample sample_clocks() {
    time::ClockSample s;
    s.mono_before_ns = read_clock(CLOCK_MONOTONIC);
    s.realtime_ns = read_clock(CLOCK_REALTIME);
    s.mono_after_ns = read_clock(CLOCK_MONOTONIC);
    return s;
}

void sleep_until_mono_ns(int64_t mono_ns) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(mono_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(mono_ns % 1'000'000'000);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

}  // namespace tumble::drivers
