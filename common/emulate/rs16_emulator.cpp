#include "emulate/rs16_emulator.hpp"

#include <algorithm>

#include "rs16/ucwp.hpp"
#include "util/bytes.hpp"

namespace tumble::emulate {

namespace o = rs16::difop_offset;

Rs16Emulator::Rs16Emulator(const Rs16EmulatorParams& p) : p_(p) {
    state_.mot_spd_rpm = p.rpm;
    state_.cur_rpm = p.rpm;
    state_.return_mode_byte = static_cast<uint8_t>(p.return_mode);
    // BOT_FRM 08.02.09: the first firmware whose return-mode byte is trusted
    // (docs/protocols/rs16.md §4.1).
    state_.bot_frm = {0x08, 0x02, 0x09, 0x00, 0x00};
    rs16::EthConfig eth;
    eth.lidar_ip = p.lidar_ip;
    eth.dest_ip = p.dest_ip;
    eth.mac = {0x00, 0x1C, 0x23, 0x17, 0x4A, 0xCC};
    eth.ports = {rs16::kMsopPort, rs16::kMsopPort, rs16::kDifopPort, rs16::kDifopPort};
    state_.eth_raw = rs16::build_eth(eth);
    state_.vert_angle_raw =
        rs16::vert_angles_to_raw({-15, -13, -11, -9, -7, -5, -3, -1, 15, 13, 11, 9, 7, 5, 3, 1});
}

bool Rs16Emulator::on_recorded_difop(std::span<const uint8_t> in,
                                     std::span<uint8_t, rs16::kPacketBytes> out) {
    std::fill(out.begin(), out.end(), uint8_t{0});
    std::copy_n(in.begin(), std::min(in.size(), out.size()), out.begin());
    rs16::Difop rec;
    if (rs16::decode_difop(in, rec) != rs16::DecodeStatus::kOk) return false;
    if (!host_set_) {
        state_ = rec;  // the recording is the device until the host changes it
        seeded_ = true;
        return true;
    }
    // Only what a UCWP writes is patched, so the rest stays byte-exact (docs/protocols/rs16.md
    // §4.1, §4.2).
    uint8_t* p = out.data();
    store_be16(p + o::kMotSpd, state_.mot_spd_rpm);
    store_be16(p + o::kCurRpm, state_.cur_rpm);
    std::copy(state_.eth_raw.begin(), state_.eth_raw.end(), p + o::kEth);
    store_be16(p + o::kFov, state_.fov_start_cdeg);
    store_be16(p + o::kFov + 2, state_.fov_end_cdeg);
    store_be16(p + o::kMotPhase, state_.motor_phase_deg);
    ++counters_.difop_patched;
    return true;
}

void Rs16Emulator::make_difop(std::span<uint8_t, rs16::kPacketBytes> out) {
    rs16::encode_difop(state_, out);
    ++counters_.difop_synthesised;
}

UcwpResult Rs16Emulator::on_ucwp(std::span<const uint8_t> datagram) {
    ++counters_.ucwp_received;
    if (!p_.answer_ucwp) {
        ++counters_.ucwp_ignored;
        return UcwpResult::kIgnored;
    }
    rs16::Ucwp u;
    if (rs16::decode_ucwp(datagram, u) != rs16::DecodeStatus::kOk) {
        ++counters_.ucwp_rejected;
        return UcwpResult::kBadPacket;
    }
    // §2.3: any other rate stops the real motor; the fake refuses it and keeps spinning, so a
    // host bug shows as "rpm not applied" rather than as a silent lidar.
    if (!rs16::is_legal_rpm(u.rpm)) {
        ++counters_.ucwp_rejected;
        return UcwpResult::kIllegalRpm;
    }
    state_.mot_spd_rpm = u.rpm;
    state_.cur_rpm = u.rpm;  // the motor settles within a DIFOP period; not modelled
    state_.eth_raw = u.eth_raw;
    state_.fov_start_cdeg = u.fov_start_cdeg;
    state_.fov_end_cdeg = u.fov_end_cdeg;
    state_.motor_phase_deg = u.motor_phase_deg;
    host_set_ = true;
    ++counters_.ucwp_applied;
    return UcwpResult::kApplied;
}

}  // namespace tumble::emulate
