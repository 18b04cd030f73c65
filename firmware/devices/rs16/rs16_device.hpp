// The RS-16 as rigd drives it (docs/protocols/rs16.md §1, §4): an explicit state machine over the
// DIFOP and MSOP datagrams. It reads DIFOP (rpm, return mode, calibration angles, firmware -> range
// resolution), sets the rpm by UCWP when the configured one differs and verifies it through
// DIFOP (the UCWP is built from the last DIFOP, never zero-filled: its network bytes would
// otherwise change the lidar's address), and checks MSOP continuity from the header time:
// gaps, duplicates, reorders and staleness are counted. No I/O: datagrams come in, a UCWP
// goes out through Rs16Io.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "devices/step_timer.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/scan.hpp"

namespace tumble::devices {

enum class Rs16State : uint8_t {
    kWaitDifop = 0,  // no DIFOP yet (MSOP still passes through)
    kSetRpm = 1,     // UCWP sent, waiting for DIFOP to report the configured rpm
    kStreaming = 2,
    kStale = 3,      // no MSOP for stale_ns
    kRpmFailed = 4,  // the lidar kept its rpm after every try: streaming at its rate
};
const char* to_string(Rs16State s);

struct Rs16Params {
    uint16_t rpm = 600;  // 0: keep the lidar's
    int64_t stale_ns = 500'000'000;
    RetryParams retry{.tries_per_step = 5, .retry_period_ns = 2'500'000'000};  // DIFOP ~1 Hz
    double range_resolution_override_m = 0.0;  // 0: the DIFOP rule (docs/protocols/rs16.md §1.3)
};

struct Rs16Counters {
    uint64_t msop = 0;
    uint64_t difop = 0;
    uint64_t bad_msop = 0;  // failed decode (magic, block flag, tail, azimuth)
    uint64_t bad_difop = 0;
    uint64_t gap_events = 0;  // header time jumped by more than a packet
    uint64_t missing = 0;     // packets missing, summed over the gap events
    uint64_t duplicates = 0;  // same header time twice
    uint64_t reorders = 0;    // header time went back
    uint64_t stale = 0;       // times the stream stopped
    uint64_t time_jumps = 0;  // header time moved by more than 1 s (clock set or restarted)
    uint64_t ucwp_sent = 0;
    uint64_t ucwp_send_failures = 0;
    uint64_t rpm_failures = 0;
};

struct Rs16MsopInfo {
    bool ok = false;
    std::optional<int64_t> header_utc_ns;  // first point's time, lidar clock
    // The header time against the MSOP before it (rs16::PacketContinuity), when it has one.
    std::optional<rs16::ContinuityResult> continuity;
};

class Rs16Io {
  public:
    virtual ~Rs16Io() = default;
    virtual bool send_ucwp(std::span<const uint8_t> packet) = 0;
};

class Rs16Device {
  public:
    Rs16Device(const Rs16Params& p, Rs16Io& io);

    Rs16MsopInfo on_msop(std::span<const uint8_t> datagram, int64_t now_ns);
    void on_difop(std::span<const uint8_t> datagram, int64_t now_ns);
    void tick(int64_t now_ns);

    Rs16State state() const { return state_; }
    const Rs16Counters& counters() const { return counters_; }
    const std::optional<rs16::Difop>& last_difop() const { return difop_; }
    double range_resolution_m() const;
    rs16::ReturnMode return_mode() const;
    int64_t last_msop_ns() const { return last_msop_ns_; }

  private:
    void send_ucwp();
    rs16::ContinuityResult check_continuity(int64_t t_ns);

    Rs16Params p_;
    Rs16Io& io_;
    StepTimer timer_;
    Rs16State state_ = Rs16State::kWaitDifop;
    std::optional<rs16::Difop> difop_;
    rs16::PacketContinuity continuity_;
    int64_t last_msop_ns_ = 0;
    bool seen_msop_ = false;
    Rs16Counters counters_;
    std::array<uint8_t, rs16::kPacketBytes> tx_{};
};

}  // namespace tumble::devices
