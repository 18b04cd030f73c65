#include "vn100/vn_binary.hpp"

#include <cstring>

#include "util/bytes.hpp"
#include "vn100/crc16.hpp"

namespace tumble::vn100 {
namespace {

// Field sizes in bytes, [group][bit], 0 = unknown (docs/protocols/vn100.md §2.3; groups other than
// 1, 3, 5 from the VNPL size table the spec cites). Group 1 bits 1, 6, 7, 14 (GPS time, position,
// velocity, PPS time) exist on INS units only; their sizes still frame such packets. Group 4 bit 12
// and group 5 bits 9-12 differ between VectorNav library versions, so they stay unknown; group 7
// (GNSS2) mirrors group 4.
constexpr uint8_t kSizes[kNumGroups][16] = {
    {8, 8, 8, 12, 16, 12, 24, 12, 12, 24, 20, 28, 2, 4, 8, 0},   // 1 Common
    {8, 8, 8, 2, 8, 8, 8, 4, 0, 0, 0, 0, 0, 0, 0, 0},            // 2 Time
    {2, 12, 12, 12, 4, 4, 16, 12, 12, 12, 12, 2, 40, 0, 0, 0},   // 3 IMU
    {8, 8, 2, 1, 1, 24, 24, 12, 12, 12, 4, 4, 0, 0, 0, 0},       // 4 GPS
    {2, 12, 16, 36, 12, 12, 12, 12, 12, 0, 0, 0, 0, 0, 0, 0},    // 5 Attitude
    {2, 24, 24, 12, 12, 12, 12, 12, 12, 4, 4, 68, 64, 0, 0, 0},  // 6 INS
    {8, 8, 2, 1, 1, 24, 24, 12, 12, 12, 4, 4, 0, 0, 0, 0},       // 7 GPS2
};

constexpr uint8_t kExtensionGroupBit = 0x80;
constexpr uint16_t kExtensionFieldBit = 0x8000;
constexpr size_t kCrcBytes = 2;

using P = Packet;
// The parts table: one row per wire item. Lambdas give the address of each value.
constexpr FieldPart kParts[] = {
    // Group 1, Common
    {kCommon,
     common::kTimeStartup,
     "time_startup",
     PartKind::kU64,
     1,
     [](P& p) -> void* { return &p.common.time_startup_ns; }},
    {kCommon,
     common::kTimeSyncIn,
     "time_sync_in",
     PartKind::kU64,
     1,
     [](P& p) -> void* { return &p.common.time_sync_in_ns; }},
    {kCommon,
     common::kYawPitchRoll,
     "yaw_pitch_roll",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.yaw_pitch_roll_deg; }},
    {kCommon,
     common::kQuaternion,
     "quaternion",
     PartKind::kF32,
     4,
     [](P& p) -> void* { return p.common.quaternion; }},
    {kCommon,
     common::kAngularRate,
     "angular_rate",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.angular_rate_radps; }},
    {kCommon,
     common::kAccel,
     "accel",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.accel_mps2; }},
    {kCommon,
     common::kImu,
     "uncomp_angular_rate",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.uncomp_angular_rate_radps; }},
    {kCommon,
     common::kImu,
     "uncomp_accel",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.uncomp_accel_mps2; }},
    {kCommon,
     common::kMagPres,
     "mag",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.mag_gauss; }},
    {kCommon,
     common::kMagPres,
     "temp",
     PartKind::kF32,
     1,
     [](P& p) -> void* { return &p.common.temp_degc; }},
    {kCommon,
     common::kMagPres,
     "pres",
     PartKind::kF32,
     1,
     [](P& p) -> void* { return &p.common.pres_kpa; }},
    {kCommon,
     common::kDeltaTheta,
     "delta_time",
     PartKind::kF32,
     1,
     [](P& p) -> void* { return &p.common.delta_time_s; }},
    {kCommon,
     common::kDeltaTheta,
     "delta_theta",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.delta_theta_deg; }},
    {kCommon,
     common::kDeltaTheta,
     "delta_vel",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.common.delta_vel_mps; }},
    {kCommon,
     common::kVpeStatus,
     "vpe_status",
     PartKind::kU16,
     1,
     [](P& p) -> void* { return &p.common.vpe_status; }},
    {kCommon,
     common::kSyncInCnt,
     "sync_in_cnt",
     PartKind::kU32,
     1,
     [](P& p) -> void* { return &p.common.sync_in_cnt; }},
    // Group 3, IMU
    {kImu,
     imu::kImuStatus,
     "imu_status",
     PartKind::kU16,
     1,
     [](P& p) -> void* { return &p.imu.imu_status; }},
    {kImu,
     imu::kUncompMag,
     "uncomp_mag",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.imu.uncomp_mag_gauss; }},
    {kImu,
     imu::kUncompAccel,
     "uncomp_accel",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.imu.uncomp_accel_mps2; }},
    {kImu,
     imu::kUncompGyro,
     "uncomp_gyro",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.imu.uncomp_gyro_radps; }},
    {kImu, imu::kTemp, "temp", PartKind::kF32, 1, [](P& p) -> void* { return &p.imu.temp_degc; }},
    {kImu, imu::kPres, "pres", PartKind::kF32, 1, [](P& p) -> void* { return &p.imu.pres_kpa; }},
    {kImu,
     imu::kDeltaTheta,
     "delta_time",
     PartKind::kF32,
     1,
     [](P& p) -> void* { return &p.imu.delta_time_s; }},
    {kImu,
     imu::kDeltaTheta,
     "delta_theta",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.imu.delta_theta_deg; }},
    {kImu,
     imu::kDeltaVel,
     "delta_vel",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.imu.delta_vel_mps; }},
    {kImu, imu::kMag, "mag", PartKind::kF32, 3, [](P& p) -> void* { return p.imu.mag_gauss; }},
    {kImu, imu::kAccel, "accel", PartKind::kF32, 3, [](P& p) -> void* { return p.imu.accel_mps2; }},
    {kImu,
     imu::kAngularRate,
     "angular_rate",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.imu.angular_rate_radps; }},
    {kImu,
     imu::kSensSat,
     "sens_sat",
     PartKind::kU16,
     1,
     [](P& p) -> void* { return &p.imu.sens_sat; }},
    {kImu, imu::kRaw, "raw", PartKind::kU8, 40, [](P& p) -> void* { return p.imu.raw; }},
    // Group 5, Attitude
    {kAttitude,
     attitude::kVpeStatus,
     "vpe_status",
     PartKind::kU16,
     1,
     [](P& p) -> void* { return &p.attitude.vpe_status; }},
    {kAttitude,
     attitude::kYawPitchRoll,
     "yaw_pitch_roll",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.attitude.yaw_pitch_roll_deg; }},
    {kAttitude,
     attitude::kQuaternion,
     "quaternion",
     PartKind::kF32,
     4,
     [](P& p) -> void* { return p.attitude.quaternion; }},
    {kAttitude,
     attitude::kDcm,
     "dcm",
     PartKind::kF32,
     9,
     [](P& p) -> void* { return p.attitude.dcm; }},
    {kAttitude,
     attitude::kMagNed,
     "mag_ned",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.attitude.mag_ned_gauss; }},
    {kAttitude,
     attitude::kAccelNed,
     "accel_ned",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.attitude.accel_ned_mps2; }},
    {kAttitude,
     attitude::kLinearAccelBody,
     "linear_accel_body",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.attitude.linear_accel_body_mps2; }},
    {kAttitude,
     attitude::kLinearAccelNed,
     "linear_accel_ned",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.attitude.linear_accel_ned_mps2; }},
    {kAttitude,
     attitude::kYprU,
     "ypr_u",
     PartKind::kF32,
     3,
     [](P& p) -> void* { return p.attitude.ypr_u_deg; }},
};

constexpr size_t kind_bytes(PartKind k) {
    switch (k) {
        case PartKind::kU8: return 1;
        case PartKind::kU16: return 2;
        case PartKind::kU32: return 4;
        case PartKind::kU64: return 8;
        case PartKind::kF32: return 4;
    }
    return 0;
}

constexpr int bit_of(uint16_t field) {
    int b = 0;
    while (b < 16 && !(field & (1u << b))) ++b;
    return b;
}

// The parts of each VN-100 field add up to the size table, and the VN-100 field masks name
// exactly the fields the parts table has.
constexpr bool parts_match_table() {
    std::array<std::array<size_t, 16>, kNumGroups> sum{};
    std::array<uint16_t, kNumGroups> seen{};
    for (const auto& p : kParts) {
        sum[static_cast<size_t>(p.group)][static_cast<size_t>(bit_of(p.field))] +=
            kind_bytes(p.kind) * p.count;
        seen[static_cast<size_t>(p.group)] =
            static_cast<uint16_t>(seen[static_cast<size_t>(p.group)] | p.field);
    }
    for (size_t g = 0; g < kNumGroups; ++g) {
        if (seen[g] != kVn100Fields[g]) return false;
        for (size_t b = 0; b < 16; ++b)
            if ((seen[g] >> b) & 1u && sum[g][b] != kSizes[g][b]) return false;
    }
    return true;
}
static_assert(parts_match_table(), "VN-100 parts table disagrees with the size table");

void load_part(const FieldPart& part, const uint8_t* src, Packet& p) {
    void* dst = part.at(p);
    for (size_t i = 0; i < part.count; ++i) {
        switch (part.kind) {
            case PartKind::kU8: static_cast<uint8_t*>(dst)[i] = src[i]; break;
            case PartKind::kU16: static_cast<uint16_t*>(dst)[i] = load_le16(src + 2 * i); break;
            case PartKind::kU32: static_cast<uint32_t*>(dst)[i] = load_le32(src + 4 * i); break;
            case PartKind::kU64: static_cast<uint64_t*>(dst)[i] = load_le64(src + 8 * i); break;
            case PartKind::kF32: static_cast<float*>(dst)[i] = load_le_f32(src + 4 * i); break;
        }
    }
}

void store_part(const FieldPart& part, const Packet& p, uint8_t* out) {
    // `at` is written for a mutable Packet; the store only reads through it.
    const void* src = part.at(const_cast<Packet&>(p));
    for (size_t i = 0; i < part.count; ++i) {
        switch (part.kind) {
            case PartKind::kU8: out[i] = static_cast<const uint8_t*>(src)[i]; break;
            case PartKind::kU16:
                store_le16(out + 2 * i, static_cast<const uint16_t*>(src)[i]);
                break;
            case PartKind::kU32:
                store_le32(out + 4 * i, static_cast<const uint32_t*>(src)[i]);
                break;
            case PartKind::kU64:
                store_le64(out + 8 * i, static_cast<const uint64_t*>(src)[i]);
                break;
            case PartKind::kF32:
                store_le_f32(out + 4 * i, static_cast<const float*>(src)[i]);
                break;
        }
    }
}

}  // namespace

size_t field_size(int g, int bit) {
    if (g < 0 || g >= kNumGroups || bit < 0 || bit >= 16) return 0;
    return kSizes[g][bit];
}

bool is_vn100(const Selection& sel) {
    if (sel.groups & kExtensionGroupBit) return false;
    for (int g = 0; g < kNumGroups; ++g) {
        const uint16_t f = sel.fields[static_cast<size_t>(g)];
        const bool set = sel.groups & group_bit(g);
        if (!set && f) return false;
        if (set && (f == 0 || (f & ~kVn100Fields[static_cast<size_t>(g)]))) return false;
    }
    return sel.groups != 0;
}

HeaderStatus parse_header(std::span<const uint8_t> bytes, size_t max_packet_bytes, Header& out) {
    if (bytes.empty()) return HeaderStatus::kNeedMore;
    if (bytes[0] != kSync) return HeaderStatus::kBadSync;
    if (bytes.size() < 2) return HeaderStatus::kNeedMore;
    const uint8_t groups = bytes[1];
    if (groups & kExtensionGroupBit) return HeaderStatus::kExtension;
    if (groups == 0) return HeaderStatus::kNoGroups;
    const size_t n_groups = static_cast<size_t>(std::popcount(unsigned{groups}));
    const size_t header_bytes = 2 + 2 * n_groups;
    if (bytes.size() < header_bytes) return HeaderStatus::kNeedMore;

    Header h;
    h.sel.groups = groups;
    h.header_bytes = header_bytes;
    size_t word = 0;
    for (int g = 0; g < kNumGroups; ++g) {
        if (!(groups & group_bit(g))) continue;
        const uint16_t f = load_le16(bytes.data() + 2 + 2 * word++);
        if (f & kExtensionFieldBit) return HeaderStatus::kExtension;
        if (f == 0) return HeaderStatus::kNoGroups;
        for (int b = 0; b < 16; ++b) {
            if (!((f >> b) & 1u)) continue;
            const size_t s = kSizes[g][b];
            if (s == 0) return HeaderStatus::kUnknownField;
            h.payload_bytes += s;
        }
        h.sel.fields[static_cast<size_t>(g)] = f;
    }
    h.packet_bytes = h.header_bytes + h.payload_bytes + kCrcBytes;
    if (h.packet_bytes > max_packet_bytes) return HeaderStatus::kTooLong;
    out = h;
    return HeaderStatus::kOk;
}

size_t packet_size(const Selection& sel) {
    uint8_t hdr[2 + 2 * kNumGroups];
    hdr[0] = kSync;
    hdr[1] = sel.groups;
    size_t n = 2;
    for (int g = 0; g < kNumGroups; ++g) {
        if (!(sel.groups & group_bit(g))) continue;
        store_le16(hdr + n, sel.fields[static_cast<size_t>(g)]);
        n += 2;
    }
    Header h;
    // No cap here: the length of whatever the selection describes.
    if (parse_header({hdr, n}, SIZE_MAX, h) != HeaderStatus::kOk) return 0;
    return h.packet_bytes;
}

std::span<const FieldPart> field_parts() { return kParts; }
size_t part_bytes(const FieldPart& p) { return kind_bytes(p.kind) * p.count; }

DecodeStatus decode_packet(std::span<const uint8_t> packet, Packet& out) {
    Header h;
    switch (parse_header(packet, SIZE_MAX, h)) {
        case HeaderStatus::kOk: break;
        case HeaderStatus::kNeedMore: return DecodeStatus::kTruncated;
        case HeaderStatus::kBadSync: return DecodeStatus::kBadSync;
        default: return DecodeStatus::kBadHeader;
    }
    if (packet.size() < h.packet_bytes) return DecodeStatus::kTruncated;
    if (packet.size() > h.packet_bytes) return DecodeStatus::kBadHeader;
    // Running the CRC over group byte .. CRC gives 0 for a valid packet (docs/protocols/vn100.md
    // §2.4).
    if (crc16(packet.subspan(1)) != 0) return DecodeStatus::kBadCrc;
    if (!is_vn100(h.sel)) return DecodeStatus::kUnsupported;

    out = Packet{};
    out.sel = h.sel;
    const uint8_t* cur = packet.data() + h.header_bytes;
    for (const auto& part : kParts) {
        if (!h.sel.has(part.group, part.field)) continue;
        load_part(part, cur, out);
        cur += part_bytes(part);
    }
    return DecodeStatus::kOk;
}

size_t encode_packet(const Packet& p, std::span<uint8_t> out) {
    if (!is_vn100(p.sel)) return 0;
    const size_t n = packet_size(p.sel);
    if (n == 0 || out.size() < n) return 0;
    uint8_t* w = out.data();
    *w++ = kSync;
    *w++ = p.sel.groups;
    for (int g = 0; g < kNumGroups; ++g) {
        if (!(p.sel.groups & group_bit(g))) continue;
        store_le16(w, p.sel.fields[static_cast<size_t>(g)]);
        w += 2;
    }
    for (const auto& part : kParts) {
        if (!p.sel.has(part.group, part.field)) continue;
        store_part(part, p, w);
        w += part_bytes(part);
    }
    const uint16_t crc = crc16({out.data() + 1, static_cast<size_t>(w - out.data() - 1)});
    store_be16(w, crc);  // big-endian, MSB first (docs/protocols/vn100.md §2.3)
    return n;
}

SensSat decode_sens_sat(uint16_t w) {
    SensSat s;
    for (int i = 0; i < 3; ++i) {
        s.mag[i] = (w >> i) & 1u;
        s.accel[i] = (w >> (3 + i)) & 1u;
        s.gyro[i] = (w >> (6 + i)) & 1u;
    }
    s.pressure = (w >> 9) & 1u;
    return s;
}

VpeStatus decode_vpe_status(uint16_t w) {
    VpeStatus v;
    v.attitude_quality = static_cast<uint8_t>(w & 3u);
    v.gyro_saturation = (w >> 2) & 1u;
    v.gyro_saturation_recovery = (w >> 3) & 1u;
    v.mag_disturbance = static_cast<uint8_t>((w >> 4) & 3u);
    v.mag_saturation = (w >> 6) & 1u;
    v.acc_disturbance = static_cast<uint8_t>((w >> 7) & 3u);
    v.acc_saturation = (w >> 9) & 1u;
    v.known_mag_disturbance = (w >> 11) & 1u;
    v.known_accel_disturbance = (w >> 12) & 1u;
    return v;
}

ImuSample to_sample(const Packet& p) {
    ImuSample s;
    const auto copy3 = [](float* dst, const float* src) {
        std::memcpy(dst, src, 3 * sizeof(float));
    };
    if (p.sel.has(kImu, imu::kAngularRate)) {
        copy3(s.angular_rate_radps, p.imu.angular_rate_radps);
        s.has_angular_rate = true;
    } else if (p.sel.has(kCommon, common::kAngularRate)) {
        copy3(s.angular_rate_radps, p.common.angular_rate_radps);
        s.has_angular_rate = true;
    }
    if (p.sel.has(kImu, imu::kAccel)) {
        copy3(s.accel_mps2, p.imu.accel_mps2);
        s.has_accel = true;
    } else if (p.sel.has(kCommon, common::kAccel)) {
        copy3(s.accel_mps2, p.common.accel_mps2);
        s.has_accel = true;
    }
    if (p.sel.has(kCommon, common::kTimeStartup)) {
        s.time_startup_ns = p.common.time_startup_ns;
        s.has_time_startup = true;
    }
    if (p.sel.has(kImu, imu::kSensSat)) {
        s.sens_sat = p.imu.sens_sat;
        s.has_sens_sat = true;
        const SensSat ss = decode_sens_sat(p.imu.sens_sat);
        for (int i = 0; i < 3; ++i) {
            s.gyro_sat[i] = ss.gyro[i];
            s.accel_sat[i] = ss.accel[i];
        }
    }
    return s;
}

}  // namespace tumble::vn100
