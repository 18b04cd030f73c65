#include "time/time_gate.hpp"

namespace tumble::time {

bool TimeGate::agrees(double t_s, double ref_s) const { return t_s - ref_s <= p_.max_forward_s; }

GateVerdict TimeGate::judge(double t_s) {
    dropped_ = released_ = 0;
    if (!started_) {
        started_ = true;
        ref_s_ = t_s;
        return GateVerdict::kPass;
    }
    // The old stream goes on: anything held was a spike.
    if (agrees(t_s, ref_s_)) {
        dropped_ = held_;
        spikes_ += static_cast<uint64_t>(held_);
        held_ = 0;
        if (t_s > ref_s_) ref_s_ = t_s;
        return GateVerdict::kPass;
    }
    const bool with_held = held_ > 0 && t_s >= held_s_ - p_.max_forward_s && agrees(t_s, held_s_);
    if (!with_held) {
        // Far from the stream and from what is held: this one is the new candidate.
        dropped_ = held_;
        spikes_ += static_cast<uint64_t>(held_);
        held_ = 1;
        held_s_ = t_s;
        return GateVerdict::kHold;
    }
    if (held_ >= p_.confirm) {
        ++steps_;
        released_ = held_;
        held_ = 0;
        ref_s_ = t_s > held_s_ ? t_s : held_s_;
        return GateVerdict::kRelease;
    }
    ++held_;
    if (t_s > held_s_) held_s_ = t_s;
    return GateVerdict::kHold;
}

int TimeGate::finish() {
    const int n = held_;
    unconfirmed_ += static_cast<uint64_t>(n);
    held_ = 0;
    return n;
}

}  // namespace tumble::time
