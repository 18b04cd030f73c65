// A stream's times against the stream (docs/host.md "Messages that are not the rig's"): a time
// far ahead of the stream is either a spike (a damaged or foreign message: the stream goes on
// from where it was) or a step (an outage of the link, a clock that jumped: the stream goes on
// from the new time). What follows tells them apart: the gate holds the far message and at most
// `confirm` more that agree with it; a message that agrees with the old time proves a spike (the
// held ones are dropped), `confirm` + 1 that agree with the new time prove a step (the held ones
// are released in order). The delay is bounded by confirm + 1 messages. Times earlier than the
// stream are left to the caller (its own time-backwards rule). No I/O, no allocation.
#pragma once

#include <cstdint>

namespace tumble::time {

struct TimeGateParams {
    // A time more than this after the stream's last is far [s]. A tigs run's IMU at 100 Hz and
    // the RS-16's MSOP at 1.33 ms come a hundred and a thousand times closer.
    double max_forward_s = 1.0;
    // Messages after a far one that must agree with it before it counts as a step.
    int confirm = 2;
};

// What to do with a message. Before it, drop the first dropped() held messages (a spike); with
// kRelease, use the released() held messages in order, then this one.
enum class GateVerdict : uint8_t {
    kPass,     // use the message
    kHold,     // keep the message aside: the gate has not decided yet
    kRelease,  // a step: use the held messages in order, then this one
};

class TimeGate {
  public:
    explicit TimeGate(TimeGateParams p = {}) : p_(p) {}
    /// Judges one message's time [s].
    GateVerdict judge(double t_s);
    /// End of the stream: held messages were never confirmed. Returns how many (drop them).
    int finish();
    /// Held messages the last judge() found to be a spike: the caller drops them.
    int dropped() const { return dropped_; }
    /// Held messages the last judge() (kRelease) found to be a step: the caller uses them.
    int released() const { return released_; }
    /// Messages held now.
    int held() const { return held_; }
    uint64_t spikes() const { return spikes_; }            // messages dropped as spikes
    uint64_t steps() const { return steps_; }              // steps accepted
    uint64_t unconfirmed() const { return unconfirmed_; }  // dropped by finish()

  private:
    bool agrees(double t_s, double ref_s) const;
    TimeGateParams p_;
    bool started_ = false;
    double ref_s_ = 0.0;   // the stream's last passed time
    double held_s_ = 0.0;  // the last held time
    int held_ = 0, dropped_ = 0, released_ = 0;
    uint64_t spikes_ = 0, steps_ = 0, unconfirmed_ = 0;
};

}  // namespace tumble::time
