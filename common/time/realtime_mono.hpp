// CLOCK_REALTIME -> CLOCK_MONOTONIC conversion (docs/design.md "One clock"). Kernel socket stamps
// (SO_TIMESTAMPNS) are CLOCK_REALTIME; the rig's one clock is CLOCK_MONOTONIC. The offset
// (realtime - mono) is sampled by the caller (firmware/drivers/mono_clock.hpp) and fed here;
// a jump of the offset is a step of CLOCK_REALTIME (the Pi has no RTC, so the time daemon
// steps the clock at boot) and is counted. No I/O: the samples come in as numbers.
#pragma once

#include <cstdint>

namespace tumble::time {

struct RealtimeMonoParams {
    // An offset change larger than this between two samples is a step, not a slew: NTP
    // slews at most 500 ppm, i.e. 0.5 ms per second between samples.
    int64_t step_threshold_ns = 2'000'000;
    // A sample whose mono bracket is wider than this was preempted: its offset is unsure.
    int64_t max_bracket_ns = 1'000'000;
    // A converted stamp may lie this far outside its window (the offset sample's own
    // uncertainty, half a bracket at most) before it is judged wrong.
    int64_t window_tolerance_ns = 500'000;
};

// One simultaneous reading of both clocks: mono read before and after the realtime read.
struct ClockSample {
    int64_t mono_before_ns = 0;
    int64_t realtime_ns = 0;
    int64_t mono_after_ns = 0;
};

enum class ConvertSource : uint8_t {
    kCurrentOffset,   // realtime - current offset
    kPreviousOffset,  // a step fell between the stamp and the sample: the older offset fits
    kFallback,        // neither offset gives a plausible stamp: the caller's bound is used
};

struct ConvertResult {
    int64_t mono_ns = 0;
    ConvertSource source = ConvertSource::kCurrentOffset;
};

class RealtimeMonoMap {
  public:
    explicit RealtimeMonoMap(const RealtimeMonoParams& params = {}) : params_(params) {}

    // Feeds one sample; returns false if it was rejected (bracket too wide, or mono went
    // backwards). A step is detected and counted here.
    bool update(const ClockSample& sample);

    // Converts a kernel CLOCK_REALTIME stamp of an event known to lie in
    // [not_before_mono_ns, not_after_mono_ns]: after the previous datagram of the same socket
    // (arrival order) and before the user-space receive time. A step between the stamp and
    // the last sample puts the converted stamp outside that window by the step; then the
    // offset before the step is tried, then the bound is used (counted). Before the first
    // sample the fallback is used.
    ConvertResult to_mono(int64_t realtime_ns,
                          int64_t not_before_mono_ns,
                          int64_t not_after_mono_ns);

    bool valid() const { return valid_; }
    int64_t offset_ns() const { return offset_ns_; }
    int64_t steps() const { return steps_; }
    int64_t last_step_ns() const { return last_step_ns_; }
    int64_t rejected_samples() const { return rejected_samples_; }
    int64_t fallbacks() const { return fallbacks_; }
    int64_t previous_offset_uses() const { return previous_offset_uses_; }

  private:
    RealtimeMonoParams params_;
    bool valid_ = false;
    int64_t offset_ns_ = 0;
    int64_t previous_offset_ns_ = 0;
    int64_t last_mono_ns_ = 0;
    int64_t steps_ = 0;
    int64_t last_step_ns_ = 0;
    int64_t rejected_samples_ = 0;
    int64_t fallbacks_ = 0;
    int64_t previous_offset_uses_ = 0;
};

}  // namespace tumble::time
