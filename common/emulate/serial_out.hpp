// A fake serial device's output queue: the bytes waiting to go to the host, and a baud-rate
// switch that takes effect once the bytes queued before it have left (a device answers a
// baud change at the old rate, then switches: docs/protocols/xbus.md §1.1, docs/protocols/vn100.md
// §2.1). Shared by the emulators.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace tumble::emulate {

class SerialOut {
  public:
    explicit SerialOut(uint32_t baud_bps) : line_baud_(baud_bps) { out_.reserve(1 << 16); }

    void push(std::span<const uint8_t> bytes) {
        out_.insert(out_.end(), bytes.begin(), bytes.end());
    }
    // The line goes to `baud_bps` once everything queued so far has been consumed.
    void switch_baud_after_queued(uint32_t baud_bps) {
        switch_at_ = out_.size();
        next_baud_ = baud_bps;
    }
    // What may be written now: up to a pending switch, so nothing leaves at the wrong rate.
    std::span<const uint8_t> output() const {
        return std::span<const uint8_t>(out_).first(std::min(out_.size(), switch_at_));
    }
    void consume(size_t n) {
        n = std::min(n, out_.size());
        out_.erase(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n));
        if (switch_at_ == kNoSwitch) return;
        if (n >= switch_at_) {
            line_baud_ = next_baud_;
            switch_at_ = kNoSwitch;
        } else {
            switch_at_ -= n;
        }
    }
    uint32_t line_baud_bps() const { return line_baud_; }

  private:
    static constexpr size_t kNoSwitch = static_cast<size_t>(-1);
    std::vector<uint8_t> out_;
    uint32_t line_baud_;
    size_t switch_at_ = kNoSwitch;  // output offset where the rate changes
    uint32_t next_baud_ = 0;
};

}  // namespace tumble::emulate
