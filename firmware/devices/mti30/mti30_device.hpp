// The MTi-30 over Xbus (docs/protocols/xbus.md §1): an explicit state machine that configures the
// device and then streams. Configuration (issue "rigd", Devices): GoToConfig with retries (the
// device keeps streaming until it acks), check the device id, switch the baud rate when the
// configured one differs (SetBaudrate, then Reset: docs/protocols/xbus.md §1.1),
// SetOutputConfiguration (packet counter, sample time fine, status word, rate of turn,
// acceleration), read it back, GoToMeasurement. On loss of data (stale) or of the port it
// reconfigures.
//
// The device does no I/O itself: bytes come in through on_bytes(), commands go out through
// Mti30Io, so the same code runs against a serial port, a pty fake or a test.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "devices/imu_io.hpp"
#include "devices/imu_lifecycle.hpp"
#include "devices/step_timer.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::devices {

enum class Mti30State : uint8_t {
    kClosed = 0,      // no port
    kGoToConfig = 1,  // sending GoToConfig until acked
    kReqDid = 2,      // asking the device id
    kSetBaud = 3,     // SetBaudrate to the streaming rate
    kReset = 4,       // Reset so the new baud takes effect; then GoToConfig again
    kSetOutput = 5,   // SetOutputConfiguration, ack compared with the request
    kReqOutput = 6,   // ReqOutputConfiguration: read back and compare
    kGoToMeasurement = 7,
    kStreaming = 8,
    kBackoff = 9,       // a step ran out of tries: wait, then start over
    kWrongDevice = 10,  // the device id is not an MTi 10-series: wait, then start over
};
const char* to_string(Mti30State s);

struct Mti30Params {
    double rate_hz = 100.0;              // rate of turn and acceleration output rate
    uint32_t baud_bps = 115200;          // streaming line rate
    uint32_t initial_baud_bps = 115200;  // rate the device answers at (factory default)
    int64_t stale_ns = 200'000'000;      // no MTData2 for this long while streaming: reconfigure
    // A candidate frame still waiting for bytes after the line has been quiet this long is
    // given up (its bytes rescanned one by one): a false start in the last bytes of a burst
    // would otherwise hold the valid frames behind it until the device sends again, which
    // during configuration or at shutdown may be never. Far above USB serial's chunk gaps.
    int64_t partial_frame_timeout_ns = 50'000'000;
    RetryParams retry{};
    // Accept only MTi 10-series device ids (0368xxxx RS232+USB, 0369 RS422, 036B RS485:
    // docs/protocols/xbus.md §1.3). Off for the MTi-G-710 captures and other families.
    bool require_mti10_id = true;
};

struct Mti30Counters {
    uint64_t samples = 0;           // MTData2 messages decoded
    uint64_t decode_errors = 0;     // MTData2 whose payload did not decode
    uint64_t gap_events = 0;        // packet counter jumped forward by more than one
    uint64_t missing = 0;           // samples missing, summed over the gap events
    uint64_t duplicates = 0;        // the same packet counter twice
    uint64_t reorders = 0;          // packet counter went back a little (<= 256)
    uint64_t counter_restarts = 0;  // packet counter went far back: the device restarted it
    uint64_t write_failures = 0;    // commands that could not be written
    uint64_t device_errors = 0;     // Xbus Error (0x42) messages
    uint64_t config_attempts = 0;   // commands sent during configuration
    uint64_t config_failures = 0;   // steps that ran out of tries
    uint64_t configured = 0;        // times streaming started
    uint64_t reconnects = 0;        // reconfigurations after the first (loss of port or data)
    uint64_t stale = 0;             // data stopped while streaming
    uint64_t wrong_device = 0;
    uint64_t readback_mismatch = 0;  // applied output configuration differs from the request
    uint64_t partial_timeouts = 0;   // partial candidates given up after a quiet line
};

// One decoded MTData2 message as the daemon publishes it.
using Mti30Sample = ImuDeviceSample<xbus::ImuSample>;
using Mti30Io = ImuIo<Mti30Sample, xbus::FrameView>;

class Mti30Device;
// Its open, loss, retries, back-off and streaming (devices/imu_lifecycle.hpp).
using Mti30Lifecycle =
    ImuLifecycle<Mti30Device, Mti30State, Mti30Params, Mti30Counters, Mti30Sample, xbus::Framer>;

class Mti30Device : public Mti30Lifecycle {
  public:
    Mti30Device(const Mti30Params& p, Mti30Io& io);

    uint64_t device_id() const { return device_id_; }
    // The configuration asked of the device (for tests and the fake).
    const xbus::OutputConfiguration& requested_output() const { return requested_; }

  private:
    friend Mti30Lifecycle;
    static constexpr Mti30State kFirstStep = Mti30State::kGoToConfig;
    static bool is_command_state(Mti30State s);
    static bool is_waiting_state(Mti30State s) {
        return s == Mti30State::kBackoff || s == Mti30State::kWrongDevice;
    }
    std::span<const uint8_t> command(Mti30State s);
    void handle_frame(const xbus::FrameView& f, int64_t recv_ns, int64_t now_ns);
    void count_sequence(const xbus::ImuSample& s);
    void forget_sequence() { last_counter_.reset(); }

    void handle_mtdata2(const xbus::FrameView& f, int64_t recv_ns);
    bool reply_advances(const xbus::FrameView& f, int64_t now_ns);
    bool output_matches(std::span<const uint8_t> payload) const;

    xbus::OutputConfiguration requested_;
    uint64_t device_id_ = 0;
    std::optional<uint16_t> last_counter_;  // the packet counter of the newest sample
    std::array<uint8_t, 160> tx_{};
    xbus::MtData2 scratch_{};
};

}  // namespace tumble::devices
