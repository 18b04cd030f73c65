// The VN-100 as rigd drives it (docs/protocols/vn100.md §2): pause async output, switch the baud
// rate when the configured one differs (register 5; the reply comes before the switch), turn the
// ASCII async output off (register 6), configure binary output 1 (register 75: time since startup,
// angular rate, acceleration, saturation flags at 800/divisor Hz), read it back, resume. Each
// command is matched by the device's echo; $VNERR ends the try. On loss of data or of the
// port it reconfigures. No I/O: bytes come in through on_bytes(), commands go out through
// Vn100Io.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "devices/imu_io.hpp"
#include "devices/imu_lifecycle.hpp"
#include "devices/step_timer.hpp"
#include "vn100/vn_ascii.hpp"
#include "vn100/vn_binary.hpp"
#include "vn100/vn_framer.hpp"

namespace tumble::devices {

enum class Vn100State : uint8_t {
    kClosed = 0,
    kPause = 1,      // $VNASY,0
    kSetBaud = 2,    // $VNWRG,05,<baud>
    kAdorOff = 3,    // $VNWRG,06,0
    kSetBinary = 4,  // $VNWRG,75,...
    kReadBack = 5,   // $VNRRG,75 compared with the request
    kResume = 6,     // $VNASY,1
    kStreaming = 7,
    kBackoff = 8,
};
const char* to_string(Vn100State s);

struct Vn100Params {
    double rate_hz = 100.0;  // 800 / RateDivisor (docs/protocols/vn100.md §2.1)
    uint32_t baud_bps = 115200;
    uint32_t initial_baud_bps = 115200;
    int64_t stale_ns = 200'000'000;
    // As Mti30Params::partial_frame_timeout_ns.
    int64_t partial_frame_timeout_ns = 50'000'000;
    RetryParams retry{};
    vn100::ChecksumMode checksum = vn100::ChecksumMode::kXor8;
};

struct Vn100Counters {
    uint64_t samples = 0;
    uint64_t decode_errors = 0;
    uint64_t gap_events = 0;  // TimeStartup jumped by more than 1.5 periods
    uint64_t missing = 0;     // samples missing, summed over the gap events
    uint64_t duplicates = 0;  // the same TimeStartup twice
    uint64_t reorders = 0;
    uint64_t time_restarts = 0;   // TimeStartup went back by more than 1 s (device restart)
    uint64_t write_failures = 0;  // commands that could not be written
    uint64_t vn_errors = 0;       // $VNERR replies
    uint64_t ascii_other = 0;     // other sentences (async ASCII output, unmatched replies)
    uint64_t config_attempts = 0;
    uint64_t config_failures = 0;
    uint64_t configured = 0;
    uint64_t reconnects = 0;
    uint64_t stale = 0;
    uint64_t readback_mismatch = 0;
    uint64_t partial_timeouts = 0;  // partial candidates given up after a quiet line
    int last_error_code = 0;
};

using Vn100Sample = ImuDeviceSample<vn100::ImuSample>;
using Vn100Io = ImuIo<Vn100Sample, vn100::Frame>;

class Vn100Device;
// Its open, loss, retries, back-off and streaming (devices/imu_lifecycle.hpp).
using Vn100Lifecycle =
    ImuLifecycle<Vn100Device, Vn100State, Vn100Params, Vn100Counters, Vn100Sample, vn100::Framer>;

class Vn100Device : public Vn100Lifecycle {
  public:
    Vn100Device(const Vn100Params& p, Vn100Io& io);

    const vn100::BinaryOutputConfig& requested_output() const { return requested_; }

  private:
    friend Vn100Lifecycle;
    static constexpr Vn100State kFirstStep = Vn100State::kPause;
    static bool is_command_state(Vn100State s);
    static bool is_waiting_state(Vn100State s) { return s == Vn100State::kBackoff; }
    std::span<const uint8_t> command(Vn100State s);
    void handle_frame(const vn100::Frame& f, int64_t recv_ns, int64_t now_ns);
    void count_sequence(const vn100::ImuSample& s);
    void forget_sequence() { last_time_ns_.reset(); }

    void handle_binary(const vn100::Frame& f, int64_t recv_ns);
    void handle_reply(const vn100::Frame& f, int64_t recv_ns, int64_t now_ns);

    vn100::BinaryOutputConfig requested_;
    std::optional<uint64_t> last_time_ns_;  // the TimeStartup of the newest sample
    vn100::Command command_;
    vn100::Packet scratch_{};
};

}  // namespace tumble::devices
