// MSOP, the point-data packet (docs/protocols/rs16.md §1): the raw layout (decode and encode, exact
// round trip) and an encoder from ranges per firing and laser.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "rs16/constants.hpp"
#include "rs16/ymd_time.hpp"

namespace tumble::rs16 {

// The packet as on the wire, fields unscaled. Fixed size: decoding allocates nothing.
struct MsopRaw {
    YmdTime header_time{};   // §1.1.1, time of the first point
    uint8_t model_byte = 0;  // §1.1 byte 30 (value table not known)
    uint8_t temp_lo = 0;     // §1.1.2 bytes 38, 39
    uint8_t temp_hi = 0;
    std::array<uint16_t, kBlocks> azimuth_cdeg{};  // §1.2, 0.01°, 0..35999
    std::array<std::array<uint16_t, kRecordsPerBlock>, kBlocks> distance_raw{};
    std::array<std::array<uint8_t, kRecordsPerBlock>, kBlocks> intensity{};
    std::array<uint8_t, 4> tail_reserved{};  // §1.4 (RSD: index, ROS: revolution+status)
};

// Checks size, magic, every block flag FF EE, azimuths < 36000 and the tail 00 FF.
DecodeStatus decode_msop(std::span<const uint8_t> bytes, MsopRaw& out);

// The same checks, and only the header time out: what rigd needs of every MSOP (its stamp
// and sync), without copying the 384 records that rigmap decodes.
DecodeStatus check_msop(std::span<const uint8_t> bytes, YmdTime& header_time);
void encode_msop(const MsopRaw& raw, std::span<uint8_t, kPacketBytes> out);

// §1.1.2: 0.0625 °C steps, bit 7 of byte 39 the sign.
double temperature_c(uint8_t b38, uint8_t b39);
void store_temperature(double celsius, uint8_t& b38, uint8_t& b39);

// What the encoder needs, in physical units. Single return: 24 firings of 16 lasers (block
// b holds firings 2b and 2b+1). Dual: firings 0..11, one per block, first and second return.
struct MsopBuildInput {
    ReturnMode mode = ReturnMode::kStrongest;
    int64_t header_utc_ns = kYmdMinUtcNs;  // truncated to 1 µs on the wire
    double temperature_c = 25.0;
    double start_azimuth_cdeg = 0.0;  // azimuth of block 0
    double block_step_cdeg = 40.0;    // per block; 40 is single return at 600 rpm
    double range_resolution_m = 0.005;
    std::array<std::array<double, kLasers>, 2 * kBlocks> range_m{};  // 0: no return
    std::array<std::array<uint8_t, kLasers>, 2 * kBlocks> intensity{};
    std::array<std::array<double, kLasers>, kBlocks> range2_m{};  // dual: second return
    std::array<std::array<uint8_t, kLasers>, kBlocks> intensity2{};
};

// Block azimuths are round(start + b*step) mod 36000, ranges round(r/res) clamped to 16 bit.
MsopRaw build_msop(const MsopBuildInput& in);

}  // namespace tumble::rs16
