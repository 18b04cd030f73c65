// DIFOP, the device-information packet (docs/protocols/rs16.md §4.1), decoded and encoded.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "rs16/angles.hpp"
#include "rs16/constants.hpp"
#include "rs16/ymd_time.hpp"

namespace tumble::rs16 {

// §4.1 ETH, 22 bytes; the same layout in UCWP (§4.2). Ports per §4.3: [0] lidar MSOP source,
// [1] PC MSOP destination, [2] lidar DIFOP source, [3] PC DIFOP destination.
inline constexpr size_t kEthBytes = 22;
struct EthConfig {
    std::array<uint8_t, 4> lidar_ip{};
    std::array<uint8_t, 4> dest_ip{};
    std::array<uint8_t, 6> mac{};
    std::array<uint16_t, 4> ports{};
};
EthConfig parse_eth(std::span<const uint8_t, kEthBytes> raw);
std::array<uint8_t, kEthBytes> build_eth(const EthConfig& eth);

// Offsets of the fields we use (§4.1, §3).
namespace difop_offset {
inline constexpr size_t kMotSpd = 8;
inline constexpr size_t kEth = 10;
inline constexpr size_t kFov = 32;
inline constexpr size_t kMotPhase = 38;
inline constexpr size_t kTopFrm = 40;
inline constexpr size_t kBotFrm = 45;
inline constexpr size_t kSerial = 292;
inline constexpr size_t kReturnMode = 300;
inline constexpr size_t kSwVer = 301;
inline constexpr size_t kUtcTime = 303;
inline constexpr size_t kCurRpm = 373;
inline constexpr size_t kVertAngles = 1165;
inline constexpr size_t kTail = 1246;
}  // namespace difop_offset

struct Difop {
    uint16_t mot_spd_rpm = 600;                // set rotation rate; 0 is read as 600 (RSD)
    std::array<uint8_t, kEthBytes> eth_raw{};  // as on the wire: UCWP must echo it exactly
    uint16_t fov_start_cdeg = 0;               // 0.01°, 0..36000
    uint16_t fov_end_cdeg = 36000;
    uint16_t motor_phase_deg = 0;
    std::array<uint8_t, 5> top_frm{};
    std::array<uint8_t, 5> bot_frm{};
    std::array<uint8_t, 6> serial{};
    uint8_t return_mode_byte = 1;  // 0 dual, 1 strongest, 2 last
    std::array<uint8_t, 2> sw_ver{};
    YmdTime utc_time{};
    uint16_t cur_rpm = 0;  // measured rate at 373 (RSD struct, not checked against MAN)
    // §3: magnitudes in 0.0001°, 24-bit; ids 0..7 negative, 8..15 positive.
    std::array<uint32_t, kLasers> vert_angle_raw{};
};

DecodeStatus decode_difop(std::span<const uint8_t> bytes, Difop& out);
// Writes every field of `d`; the bytes the struct does not model are zero.
void encode_difop(const Difop& d, std::span<uint8_t, kPacketBytes> out);

inline EthConfig eth(const Difop& d) { return parse_eth(d.eth_raw); }
// §4.1: 0 rpm is treated as 600 (RSD).
double difop_rpm(const Difop& d);
// §3: false when bytes 1165..1168 are each 0x00 or 0xFF (never flashed, ROS rule).
bool vertical_angles_flashed(const Difop& d);
// The calibrated table, or the nominal one when never flashed.
VerticalAngles vertical_angles(const Difop& d);
// Encodes signed elevations (sign implied by id) into the raw 0.0001° magnitudes.
std::array<uint32_t, kLasers> vert_angles_to_raw(const std::array<double, kLasers>& deg);

// §1.3 ROS rule on TOP_FRM bytes 2-4 (DIFOP 41..43): 00 00 00, FF FF FF, 55 AA 5A or E9 01 00
// mean 1 cm, anything else 0.5 cm.
double range_resolution_m(const Difop& d);

// §4.1 byte 300, trusted only when BOT_FRM >= 08.02.09 (ROS); otherwise single return
// (strongest). Unknown values are also read as strongest.
ReturnMode return_mode(const Difop& d);

}  // namespace tumble::rs16
