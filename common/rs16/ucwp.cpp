#include "rs16/ucwp.hpp"

#include <algorithm>
#include <cstring>

#include "util/bytes.hpp"

namespace tumble::rs16 {

namespace o = ucwp_offset;

std::optional<Ucwp> ucwp_from_difop(const Difop& d, uint16_t rpm, std::optional<int64_t> utc_ns) {
    if (!is_legal_rpm(rpm)) return std::nullopt;
    Ucwp u;
    u.rpm = rpm;
    u.eth_raw = d.eth_raw;
    u.fov_start_cdeg = d.fov_start_cdeg;
    u.fov_end_cdeg = d.fov_end_cdeg;
    u.motor_phase_deg = d.motor_phase_deg;
    if (utc_ns) {
        u.time = utc_ns_to_ymd(*utc_ns);
        if (!u.time) return std::nullopt;
    }
    return u;
}

void encode_ucwp(const Ucwp& u, std::span<uint8_t, kPacketBytes> out) {
    uint8_t* p = out.data();
    std::memset(p, 0, kPacketBytes);
    std::copy(kUcwpMagic.begin(), kUcwpMagic.end(), p);
    store_be16(p + o::kMotSpd, u.rpm);
    std::copy(u.eth_raw.begin(), u.eth_raw.end(), p + o::kEth);
    store_be16(p + o::kFov, u.fov_start_cdeg);
    store_be16(p + o::kFov + 2, u.fov_end_cdeg);
    if (u.time) store_ymd(p + o::kTime, *u.time);
    store_be16(p + o::kMotPhase, u.motor_phase_deg);
}

DecodeStatus decode_ucwp(std::span<const uint8_t> b, Ucwp& u) {
    if (b.size() != kPacketBytes) return DecodeStatus::kBadSize;
    if (!std::equal(kUcwpMagic.begin(), kUcwpMagic.end(), b.begin()))
        return DecodeStatus::kBadMagic;
    const uint8_t* p = b.data();
    u.rpm = load_be16(p + o::kMotSpd);
    std::copy_n(p + o::kEth, kEthBytes, u.eth_raw.begin());
    u.fov_start_cdeg = load_be16(p + o::kFov);
    u.fov_end_cdeg = load_be16(p + o::kFov + 2);
    const YmdTime t = load_ymd(p + o::kTime);
    u.time = ymd_is_zero(t) ? std::nullopt : std::optional<YmdTime>(t);
    u.motor_phase_deg = load_be16(p + o::kMotPhase);
    return DecodeStatus::kOk;
}

}  // namespace tumble::rs16
