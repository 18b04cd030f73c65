// The VN-100 as a fake (rigreplay, tests, the bench): answers ASCII commands as the device
// does (docs/protocols/vn100.md §2.2: the echo of a write or command, RRG replies, $VNERR for a bad
// command or checksum), switches the line rate after replying to a register-5 write
// (docs/protocols/vn100.md §2.1), and in streaming turns each recorded binary packet into the
// binary output the host configured (register 75: fields, and rate 800/divisor by decimation).
// Fields the recording lacks are sent as zeros, except TimeStartup, which the emulator keeps from
// the replay clock as the device's own. No I/O: host bytes in, device bytes out.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "emulate/serial_emulator.hpp"
#include "vn100/vn_ascii.hpp"
#include "vn100/vn_binary.hpp"
#include "vn100/vn_framer.hpp"

namespace tumble::emulate {

struct Vn100EmulatorParams {
    uint32_t baud_bps = 115200;
    double source_rate_hz = 100.0;  // rate of the recorded packets
    bool answer_config = true;      // false: a mute device
    int refuse_register = -1;       // >= 0: answer writes of this register with $VNERR,07
};

struct Vn100EmulatorCounters {
    uint64_t commands = 0;
    uint64_t errors_sent = 0;  // $VNERR replies
    uint64_t ignored = 0;
    uint64_t sent_packets = 0;
    uint64_t decimated = 0;
    uint64_t passthrough_bytes = 0;  // recorded bytes sent as recorded (host never configured)
    uint64_t recorded_dropped = 0;   // recorded packets not sent (async off)
};

class Vn100Emulator
    : public SerialEmulator<Vn100EmulatorParams, Vn100EmulatorCounters, vn100::Framer> {
  public:
    explicit Vn100Emulator(const Vn100EmulatorParams& p = {});

    void on_host_bytes(std::span<const uint8_t> bytes);
    // A recorded packet (whole, sync..CRC) reaches its time `now_ns` on the replay clock.
    bool on_recorded_packet(std::span<const uint8_t> packet, int64_t now_ns);
    // A piece of the recorded byte stream reaches its time: sent as recorded, byte for byte,
    // until the host configures binary output (the bench mode's byte-exact replay of a real
    // capture, logger text and all); afterwards each binary packet in it is re-encoded by
    // on_recorded_packet(). Returns the packets sent.
    size_t on_recorded_bytes(std::span<const uint8_t> bytes, int64_t now_ns);

    bool async_on() const { return async_on_; }
    const vn100::BinaryOutputConfig& binary_output() const { return bin_; }

  private:
    void handle(const vn100::Frame& f);
    void send_sentence(std::string_view body);
    void send_error(int code);

    bool async_on_ = true;
    vn100::BinaryOutputConfig bin_;
    double phase_ = 0.0;
    bool have_t0_ = false;
    int64_t t0_ns_ = 0;
    vn100::Packet in_{};
    vn100::Packet outp_{};
    std::array<uint8_t, 700> tx_{};
};

}  // namespace tumble::emulate
