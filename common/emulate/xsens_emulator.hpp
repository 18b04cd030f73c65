// The Xsens MTi as a fake (rigreplay, tests, the bench): answers the configuration dialogue
// as the real device does (docs/protocols/xbus.md §1.3: GoToConfig/GoToMeasurement/Reset acks,
// ReqDID, Set/ReqOutputConfiguration with the applied list, Set/ReqBaudrate, WakeUp after a reset)
// and, in measurement, turns each recorded MTData2 message into what the host asked for:
// only the requested data ids, in the requested precisions, decimated to the requested rates,
// with its own packet counter. No I/O: host bytes in, device bytes out.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "emulate/serial_emulator.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::emulate {

struct XsensEmulatorParams {
    uint32_t device_id = 0x03680042;   // an MTi-30 (RS232+USB) id
    uint32_t baud_bps = 115200;        // line rate at power-up
    double source_rate_hz = 100.0;     // rate of the recorded stream
    bool answer_config = true;         // false: ignore every command (a mute device fault)
    bool start_in_measurement = true;  // a powered device streams until told otherwise
};

struct XsensEmulatorCounters {
    uint64_t commands = 0;        // host frames answered
    uint64_t ignored = 0;         // host frames not answered (mute, unknown)
    uint64_t host_bad_bytes = 0;  // resync bytes in what the host sent
    uint64_t sent_frames = 0;     // MTData2 streamed
    uint64_t decimated = 0;       // recorded samples not sent (rate below the source's)
    uint64_t resets = 0;
    uint64_t passthrough_bytes = 0;  // recorded bytes sent as recorded (host never configured)
    uint64_t recorded_dropped = 0;   // recorded frames not sent (config state, decode failure)
};

class XsensEmulator
    : public SerialEmulator<XsensEmulatorParams, XsensEmulatorCounters, xbus::Framer> {
  public:
    explicit XsensEmulator(const XsensEmulatorParams& p = {});

    // What the host wrote. Replies are appended to the output.
    void on_host_bytes(std::span<const uint8_t> bytes);
    // One recorded MTData2 payload reaches its time: in measurement it becomes a frame in the
    // configured output (or nothing when decimated). Returns whether a frame was appended.
    bool on_recorded_sample(std::span<const uint8_t> mtdata2_payload);
    // A piece of the recorded byte stream (a capture chunk, any cut) reaches its time. Until
    // the host configures the output it goes out as recorded, byte for byte (the bench mode's
    // byte-exact replay of a real capture); afterwards each MTData2 frame in it is re-encoded
    // by on_recorded_sample(). Returns the frames sent.
    size_t on_recorded_bytes(std::span<const uint8_t> bytes);
    // After a Reset, as after a rate change, the reply still leaves at the old rate
    // (SerialEmulator::output()).

    bool measuring() const { return measuring_; }
    const xbus::OutputConfiguration& output_configuration() const { return config_; }

  private:
    void handle(const xbus::FrameView& f);
    void reply(size_t n);
    void reset_device();

    std::array<uint8_t, 2048> tx_{};
    bool measuring_ = true;
    uint32_t stored_baud_;
    xbus::OutputConfiguration config_;
    std::array<double, xbus::kMaxOutputConfigEntries> phase_{};  // decimation accumulators
    uint16_t packet_counter_ = 0;
    xbus::MtData2 in_{};
    xbus::MtData2 outmsg_{};
};

}  // namespace tumble::emulate
