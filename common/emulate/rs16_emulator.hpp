// The RS-16 as a fake (rigreplay, tests, the bench): the device-information state a DIFOP
// reports (set rpm, measured rpm, return mode, the ETH network bytes, FOV, motor phase) and
// the answer to a UCWP (docs/protocols/rs16.md §4.2): a legal rpm (300/600/1200, §2.3) and the
// ETH/FOV/phase bytes become what every later DIFOP reports. Recorded DIFOPs are passed on
// byte-exact except for the fields the host has changed; with no recorded DIFOP one is synthesised
// from the state. MSOP is not touched (replayed as recorded: the point cloud stays the recorded one
// whatever rpm the host sets). No I/O: datagrams in, datagrams out.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "rs16/constants.hpp"
#include "rs16/difop.hpp"

namespace tumble::emulate {

struct Rs16EmulatorParams {
    // The state before a recorded DIFOP has been seen (and of synthesised DIFOPs).
    uint16_t rpm = 600;
    rs16::ReturnMode return_mode = rs16::ReturnMode::kStrongest;
    std::array<uint8_t, 4> lidar_ip{192, 168, 1, 200};  // docs/protocols/rs16.md §4.3 defaults
    std::array<uint8_t, 4> dest_ip{192, 168, 1, 102};
    bool answer_ucwp = true;  // false: a mute device (UCWP received and ignored)
};

struct Rs16EmulatorCounters {
    uint64_t ucwp_received = 0;
    uint64_t ucwp_applied = 0;   // legal rpm: the state changed (or was confirmed)
    uint64_t ucwp_rejected = 0;  // not a UCWP, or an rpm the motor does not take
    uint64_t ucwp_ignored = 0;   // received while mute
    uint64_t difop_patched = 0;  // recorded DIFOPs sent with host-set fields
    uint64_t difop_synthesised = 0;
};

enum class UcwpResult : uint8_t { kApplied, kBadPacket, kIllegalRpm, kIgnored };

class Rs16Emulator {
  public:
    explicit Rs16Emulator(const Rs16EmulatorParams& p = {});

    // A recorded DIFOP reaches its time: `out` gets what the device sends now. The first
    // valid one seeds the state fields the host has not set. False when `in` is not a DIFOP
    // (it is then copied unchanged: the replay sends what was recorded).
    bool on_recorded_difop(std::span<const uint8_t> in, std::span<uint8_t, rs16::kPacketBytes> out);
    // A DIFOP from the state alone (a run without recorded DIFOPs).
    void make_difop(std::span<uint8_t, rs16::kPacketBytes> out);
    UcwpResult on_ucwp(std::span<const uint8_t> datagram);

    uint16_t rpm() const { return state_.mot_spd_rpm; }
    rs16::ReturnMode return_mode() const { return rs16::return_mode(state_); }
    const rs16::Difop& state() const { return state_; }
    bool host_set() const { return host_set_; }
    bool seen_recorded_difop() const { return seeded_; }
    const Rs16EmulatorCounters& counters() const { return counters_; }
    void set_mute(bool mute) { p_.answer_ucwp = !mute; }

  private:
    Rs16EmulatorParams p_;
    rs16::Difop state_{};
    bool seeded_ = false;    // a recorded DIFOP has been seen
    bool host_set_ = false;  // a UCWP was applied: its fields override the recording
    Rs16EmulatorCounters counters_;
};

}  // namespace tumble::emulate
