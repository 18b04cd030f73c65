// Bounded exponential back-off for reopening a device that went away (serial unplugged, CAN
// interface down): retry quickly once, then less and less often, never slower than max_ns, so
// a flapping device does not spin the event loop and a returning one is found within max_ns.
#pragma once

#include <cstdint>

namespace tumble::drivers {

class Backoff {
  public:
    Backoff(int64_t initial_ns, int64_t max_ns)
        : initial_ns_(initial_ns > 0 ? initial_ns : 1),
          max_ns_(max_ns > initial_ns_ ? max_ns : initial_ns_),
          next_ns_(initial_ns_) {}

    // The wait before the next attempt: initial, 2x, 4x, ... capped at max.
    int64_t next_ns() {
        const int64_t d = next_ns_;
        next_ns_ = (next_ns_ > max_ns_ / 2) ? max_ns_ : next_ns_ * 2;
        ++attempts_;
        return d;
    }
    void reset() {
        next_ns_ = initial_ns_;
        attempts_ = 0;
    }
    int64_t attempts() const { return attempts_; }
    int64_t initial_ns() const { return initial_ns_; }
    int64_t max_ns() const { return max_ns_; }

  private:
    int64_t initial_ns_;
    int64_t max_ns_;
    int64_t next_ns_;
    int64_t attempts_ = 0;
};

}  // namespace tumble::drivers
