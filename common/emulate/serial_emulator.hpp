// What the serial device fakes (XsensEmulator, Vn100Emulator) share: the line to the host
// (SerialOut), a framer for the host's commands and one for the recorded stream, the mute
// switch, and the replay of a recording: byte for byte until the host configures the output,
// re-encoded sample by sample afterwards. Params has baud_bps and answer_config; Counters has
// passthrough_bytes and recorded_dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "emulate/serial_out.hpp"
#include "util/framer_counters.hpp"

namespace tumble::emulate {

template <typename Params, typename Counters, typename Framer>
class SerialEmulator {
  public:
    // Device bytes waiting to go to the host at line_baud_bps(); call consume() with what was
    // written. A reply to a rate change still leaves at the old rate: output() stops at the
    // switch, and consuming up to it moves the line to the new rate.
    std::span<const uint8_t> output() const { return out_.output(); }
    void consume(size_t n) { out_.consume(n); }

    uint32_t line_baud_bps() const { return out_.line_baud_bps(); }
    bool configured_by_host() const { return configured_by_host_; }
    const Counters& counters() const { return counters_; }
    void set_mute(bool mute) { p_.answer_config = !mute; }

  protected:
    explicit SerialEmulator(const Params& p) : p_(p), out_(p.baud_bps) {}

    // A piece of the recorded stream reaches its time while the device is `streaming` or not.
    // Each recorded sample frame (is_sample) counts in `sent_as_recorded` while the bytes go
    // out as recorded, else is handed to resend (true: sent; not sent while not streaming:
    // dropped). The framer runs in every state, so a frame cut across pieces is whole when
    // the mode changes between them. Returns the samples sent.
    template <typename IsSample, typename Resend>
    size_t relay_recorded(std::span<const uint8_t> bytes,
                          bool streaming,
                          uint64_t& sent_as_recorded,
                          IsSample&& is_sample,
                          Resend&& resend) {
        const bool passthrough = streaming && !configured_by_host_;
        if (passthrough) {
            out_.push(bytes);
            counters_.passthrough_bytes += bytes.size();
        }
        size_t sent = 0;
        tumble::feed_all(recorded_framer_, bytes, [&](const typename Framer::frame_type& f) {
            if (!is_sample(f)) return;
            if (passthrough) {
                ++sent_as_recorded;
                ++sent;
            } else if (resend(f)) {
                ++sent;
            } else if (!streaming) {
                ++counters_.recorded_dropped;
            }
        });
        return sent;
    }

    Params p_;
    Framer host_framer_;
    SerialOut out_;
    bool configured_by_host_ = false;
    Counters counters_;

  private:
    Framer recorded_framer_;
};

}  // namespace tumble::emulate
