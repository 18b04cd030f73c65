#include "time/realtime_mono.hpp"

namespace tumble::time {

bool RealtimeMonoMap::update(const ClockSample& sample) {
    const int64_t bracket_ns = sample.mono_after_ns - sample.mono_before_ns;
    if (bracket_ns < 0 || bracket_ns > params_.max_bracket_ns ||
        (valid_ && sample.mono_before_ns < last_mono_ns_)) {
        ++rejected_samples_;
        return false;
    }
    // The realtime read happened somewhere inside the bracket: take its middle.
    const int64_t mono_mid_ns = sample.mono_before_ns + bracket_ns / 2;
    const int64_t offset_ns = sample.realtime_ns - mono_mid_ns;
    if (valid_) {
        const int64_t change_ns = offset_ns - offset_ns_;
        if (change_ns > params_.step_threshold_ns || change_ns < -params_.step_threshold_ns) {
            ++steps_;
            last_step_ns_ = change_ns;
        }
        previous_offset_ns_ = offset_ns_;
    } else {
        previous_offset_ns_ = offset_ns;
    }
    offset_ns_ = offset_ns;
    last_mono_ns_ = sample.mono_after_ns;
    valid_ = true;
    return true;
}

ConvertResult RealtimeMonoMap::to_mono(int64_t realtime_ns,
                                       int64_t not_before_mono_ns,
                                       int64_t not_after_mono_ns) {
    const int64_t lo_ns = not_before_mono_ns - params_.window_tolerance_ns;
    const int64_t hi_ns = not_after_mono_ns + params_.window_tolerance_ns;
    if (valid_) {
        const int64_t current_ns = realtime_ns - offset_ns_;
        if (current_ns >= lo_ns && current_ns <= hi_ns) {
            return {current_ns, ConvertSource::kCurrentOffset};
        }
        // The datagram was stamped before the step that the last sample saw.
        const int64_t previous_ns = realtime_ns - previous_offset_ns_;
        if (previous_ns >= lo_ns && previous_ns <= hi_ns) {
            ++previous_offset_uses_;
            return {previous_ns, ConvertSource::kPreviousOffset};
        }
    }
    ++fallbacks_;
    return {not_after_mono_ns, ConvertSource::kFallback};
}

}  // namespace tumble::time
