#include "rs16/difop.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "util/bytes.hpp"

namespace tumble::rs16 {

namespace o = difop_offset;

EthConfig parse_eth(std::span<const uint8_t, kEthBytes> raw) {
    EthConfig e;
    std::copy_n(raw.data(), 4, e.lidar_ip.begin());
    std::copy_n(raw.data() + 4, 4, e.dest_ip.begin());
    std::copy_n(raw.data() + 8, 6, e.mac.begin());
    for (size_t i = 0; i < 4; ++i) e.ports[i] = load_be16(raw.data() + 14 + 2 * i);
    return e;
}

std::array<uint8_t, kEthBytes> build_eth(const EthConfig& e) {
    std::array<uint8_t, kEthBytes> raw{};
    std::copy(e.lidar_ip.begin(), e.lidar_ip.end(), raw.begin());
    std::copy(e.dest_ip.begin(), e.dest_ip.end(), raw.begin() + 4);
    std::copy(e.mac.begin(), e.mac.end(), raw.begin() + 8);
    for (size_t i = 0; i < 4; ++i) store_be16(raw.data() + 14 + 2 * i, e.ports[i]);
    return raw;
}

DecodeStatus decode_difop(std::span<const uint8_t> b, Difop& d) {
    if (b.size() != kPacketBytes) return DecodeStatus::kBadSize;
    if (!std::equal(kDifopMagic.begin(), kDifopMagic.end(), b.begin()))
        return DecodeStatus::kBadMagic;
    if (b[o::kTail] != 0x0F || b[o::kTail + 1] != 0xF0) return DecodeStatus::kBadTail;
    const uint8_t* p = b.data();
    d.mot_spd_rpm = load_be16(p + o::kMotSpd);
    std::copy_n(p + o::kEth, kEthBytes, d.eth_raw.begin());
    d.fov_start_cdeg = load_be16(p + o::kFov);
    d.fov_end_cdeg = load_be16(p + o::kFov + 2);
    d.motor_phase_deg = load_be16(p + o::kMotPhase);
    std::copy_n(p + o::kTopFrm, 5, d.top_frm.begin());
    std::copy_n(p + o::kBotFrm, 5, d.bot_frm.begin());
    std::copy_n(p + o::kSerial, 6, d.serial.begin());
    d.return_mode_byte = p[o::kReturnMode];
    std::copy_n(p + o::kSwVer, 2, d.sw_ver.begin());
    d.utc_time = load_ymd(p + o::kUtcTime);
    d.cur_rpm = load_be16(p + o::kCurRpm);
    for (size_t i = 0; i < kLasers; ++i)
        d.vert_angle_raw[i] = load_be24(p + o::kVertAngles + 3 * i);
    return DecodeStatus::kOk;
}

void encode_difop(const Difop& d, std::span<uint8_t, kPacketBytes> out) {
    uint8_t* p = out.data();
    std::memset(p, 0, kPacketBytes);
    std::copy(kDifopMagic.begin(), kDifopMagic.end(), p);
    store_be16(p + o::kMotSpd, d.mot_spd_rpm);
    std::copy(d.eth_raw.begin(), d.eth_raw.end(), p + o::kEth);
    store_be16(p + o::kFov, d.fov_start_cdeg);
    store_be16(p + o::kFov + 2, d.fov_end_cdeg);
    store_be16(p + o::kMotPhase, d.motor_phase_deg);
    std::copy(d.top_frm.begin(), d.top_frm.end(), p + o::kTopFrm);
    std::copy(d.bot_frm.begin(), d.bot_frm.end(), p + o::kBotFrm);
    std::copy(d.serial.begin(), d.serial.end(), p + o::kSerial);
    p[o::kReturnMode] = d.return_mode_byte;
    std::copy(d.sw_ver.begin(), d.sw_ver.end(), p + o::kSwVer);
    store_ymd(p + o::kUtcTime, d.utc_time);
    store_be16(p + o::kCurRpm, d.cur_rpm);
    for (size_t i = 0; i < kLasers; ++i)
        store_be24(p + o::kVertAngles + 3 * i, d.vert_angle_raw[i] & 0xFFFFFFu);
    p[o::kTail] = 0x0F;
    p[o::kTail + 1] = 0xF0;
}

double difop_rpm(const Difop& d) {
    return d.mot_spd_rpm == 0 ? 600.0 : static_cast<double>(d.mot_spd_rpm);
}

bool vertical_angles_flashed(const Difop& d) {
    // Bytes 1165..1168: the three bytes of id 0 and the first byte of id 1.
    const uint32_t a = d.vert_angle_raw[0], b = d.vert_angle_raw[1];
    const uint8_t bytes[4] = {static_cast<uint8_t>(a >> 16),
                              static_cast<uint8_t>(a >> 8),
                              static_cast<uint8_t>(a),
                              static_cast<uint8_t>(b >> 16)};
    return !std::all_of(
        std::begin(bytes), std::end(bytes), [](uint8_t x) { return x == 0x00 || x == 0xFF; });
}

VerticalAngles vertical_angles(const Difop& d) {
    if (!vertical_angles_flashed(d)) return nominal_vertical_angles();
    std::array<double, kLasers> deg{};
    for (size_t i = 0; i < kLasers; ++i) {
        const double mag = static_cast<double>(d.vert_angle_raw[i]) * 1e-4;
        deg[i] = i < 8 ? -mag : mag;  // §3 sign implied by id
    }
    return make_vertical_angles(deg, true);
}

std::array<uint32_t, kLasers> vert_angles_to_raw(const std::array<double, kLasers>& deg) {
    std::array<uint32_t, kLasers> raw{};
    for (size_t i = 0; i < kLasers; ++i) {
        const double mag = std::min(std::abs(deg[i]) * 1e4, double{0xFFFFFF});
        raw[i] = static_cast<uint32_t>(std::lround(mag));
    }
    return raw;
}

double range_resolution_m(const Difop& d) {
    static constexpr uint8_t kOneCm[4][3] = {
        {0x00, 0x00, 0x00}, {0xFF, 0xFF, 0xFF}, {0x55, 0xAA, 0x5A}, {0xE9, 0x01, 0x00}};
    const uint8_t* f = d.top_frm.data() + 1;  // DIFOP bytes 41..43
    for (const auto& v : kOneCm)
        if (std::equal(v, v + 3, f)) return 0.01;
    return 0.005;
}

ReturnMode return_mode(const Difop& d) {
    static constexpr uint8_t kMinBot[3] = {0x08, 0x02, 0x09};
    const bool trusted = !std::lexicographical_compare(
        d.bot_frm.begin(), d.bot_frm.begin() + 3, kMinBot, kMinBot + 3);
    if (!trusted) return ReturnMode::kStrongest;
    switch (d.return_mode_byte) {
        case 0x00: return ReturnMode::kDual;
        case 0x02: return ReturnMode::kLast;
        default: return ReturnMode::kStrongest;
    }
}

}  // namespace tumble::rs16
