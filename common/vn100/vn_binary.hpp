// VN-100 binary output packets (docs/protocols/vn100.md §2.3, §2.4): header, size table, decoder to
// typed SI values, encoder (for the simulator and the fake device), and the IMU sample a daemon
// uses.
//
//   0xFA | groups u8 | one LE u16 field word per set group bit | payload | CRC16 big-endian
//
// No I/O; decode and encode work on caller-provided byte spans.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

namespace tumble::vn100 {

inline constexpr uint8_t kSync = 0xFA;
inline constexpr int kNumGroups = 7;  // groups 1..7 = group-byte bits 0..6 (bit 7: extension)
inline constexpr size_t kDefaultMaxPacketBytes = 600;  // VNPL's cap (docs/protocols/vn100.md §2.3)

// Group index (bit number in the group byte; the manual numbers them from 1).
enum GroupIndex : int {
    kCommon = 0,
    kTime = 1,
    kImu = 2,
    kGps = 3,
    kAttitude = 4,
    kIns = 5,
    kGps2 = 6,
};
inline constexpr uint8_t group_bit(int g) { return static_cast<uint8_t>(1u << g); }

// Field bits of the three groups a VN-100 fw2 has (docs/protocols/vn100.md §2.3 table).
namespace common {
inline constexpr uint16_t kTimeStartup = 1u << 0;
inline constexpr uint16_t kTimeSyncIn = 1u << 2;
inline constexpr uint16_t kYawPitchRoll = 1u << 3;
inline constexpr uint16_t kQuaternion = 1u << 4;
inline constexpr uint16_t kAngularRate = 1u << 5;
inline constexpr uint16_t kAccel = 1u << 8;
inline constexpr uint16_t kImu = 1u << 9;
inline constexpr uint16_t kMagPres = 1u << 10;
inline constexpr uint16_t kDeltaTheta = 1u << 11;
inline constexpr uint16_t kVpeStatus = 1u << 12;
inline constexpr uint16_t kSyncInCnt = 1u << 13;
}  // namespace common
namespace imu {
inline constexpr uint16_t kImuStatus = 1u << 0;
inline constexpr uint16_t kUncompMag = 1u << 1;
inline constexpr uint16_t kUncompAccel = 1u << 2;
inline constexpr uint16_t kUncompGyro = 1u << 3;
inline constexpr uint16_t kTemp = 1u << 4;
inline constexpr uint16_t kPres = 1u << 5;
inline constexpr uint16_t kDeltaTheta = 1u << 6;
inline constexpr uint16_t kDeltaVel = 1u << 7;
inline constexpr uint16_t kMag = 1u << 8;
inline constexpr uint16_t kAccel = 1u << 9;
inline constexpr uint16_t kAngularRate = 1u << 10;
inline constexpr uint16_t kSensSat = 1u << 11;
inline constexpr uint16_t kRaw = 1u << 12;
}  // namespace imu
namespace attitude {
inline constexpr uint16_t kVpeStatus = 1u << 0;
inline constexpr uint16_t kYawPitchRoll = 1u << 1;
inline constexpr uint16_t kQuaternion = 1u << 2;
inline constexpr uint16_t kDcm = 1u << 3;
inline constexpr uint16_t kMagNed = 1u << 4;
inline constexpr uint16_t kAccelNed = 1u << 5;
inline constexpr uint16_t kLinearAccelBody = 1u << 6;
inline constexpr uint16_t kLinearAccelNed = 1u << 7;
inline constexpr uint16_t kYprU = 1u << 8;
}  // namespace attitude

// Fields a VN-100 fw2 can output, per group (docs/protocols/vn100.md §2.3: groups 1, 3, 5 only).
inline constexpr std::array<uint16_t, kNumGroups> kVn100Fields = {
    0x3F3D, 0, 0x1FFF, 0, 0x01FF, 0, 0};

// Size in bytes of field `bit` of group `g`, 0 where no size is known (an unknown field makes
// the packet length underivable). Groups 1, 3, 5 from docs/protocols/vn100.md §2.3; the other
// groups (other VectorNav products) from the same VNPL size table, so a CRC-valid packet of theirs
// is recognised whole instead of being rescanned byte by byte.
size_t field_size(int g, int bit);

// Which fields a packet carries: the group byte and one field word per group (0 when unset).
struct Selection {
    uint8_t groups = 0;
    std::array<uint16_t, kNumGroups> fields{};

    bool has(int g, uint16_t field_bits) const {
        return (groups & group_bit(g)) && (fields[static_cast<size_t>(g)] & field_bits);
    }
    void add(int g, uint16_t field_bits) {
        groups = static_cast<uint8_t>(groups | group_bit(g));
        fields[static_cast<size_t>(g)] =
            static_cast<uint16_t>(fields[static_cast<size_t>(g)] | field_bits);
    }
    bool operator==(const Selection&) const = default;
};

// True when every selected group and field exists on a VN-100 fw2.
bool is_vn100(const Selection& sel);

enum class HeaderStatus {
    kOk,
    kNeedMore,      // fewer bytes than the header needs
    kBadSync,       // first byte is not 0xFA
    kNoGroups,      // group byte 0, or a set group with field word 0: no packet is empty
    kExtension,     // group bit 7 or field bit 15 (other products' extension words)
    kUnknownField,  // a field with no known size
    kTooLong,       // derived length over the cap
};

struct Header {
    Selection sel;
    size_t header_bytes = 0;  // sync + group byte + field words
    size_t payload_bytes = 0;
    size_t packet_bytes = 0;  // header + payload + CRC
};

// Parses the header at the start of `bytes` (which may hold only part of a packet) and
// derives the length from the size table. Never reads past bytes.size().
HeaderStatus parse_header(std::span<const uint8_t> bytes, size_t max_packet_bytes, Header& out);

// Whole-packet length for a selection (0 when the selection is empty or has unknown fields).
size_t packet_size(const Selection& sel);

// --- Decoded values (SI where the spec gives SI: rad/s, m/s², ns; Gauss, °C, kPa, degrees as
// the device sends them, docs/protocols/vn100.md §2.3)
// -----------------------------------------------------

struct CommonData {  // group 1
    uint64_t time_startup_ns = 0;
    uint64_t time_sync_in_ns = 0;  // since the last SyncIn edge
    float yaw_pitch_roll_deg[3]{};
    float quaternion[4]{};          // x, y, z, w (scalar last)
    float angular_rate_radps[3]{};  // bias-compensated
    float accel_mps2[3]{};
    float uncomp_angular_rate_radps[3]{};  // field Imu, first half
    float uncomp_accel_mps2[3]{};          // field Imu, second half
    float mag_gauss[3]{};                  // field MagPres
    float temp_degc = 0;
    float pres_kpa = 0;
    float delta_time_s = 0;  // field DeltaTheta: dtime, dtheta, dvel
    float delta_theta_deg[3]{};
    float delta_vel_mps[3]{};
    uint16_t vpe_status = 0;
    uint32_t sync_in_cnt = 0;
    bool operator==(const CommonData&) const = default;
};

struct ImuData {              // group 3
    uint16_t imu_status = 0;  // reserved, 0
    float uncomp_mag_gauss[3]{};
    float uncomp_accel_mps2[3]{};
    float uncomp_gyro_radps[3]{};
    float temp_degc = 0;
    float pres_kpa = 0;
    float delta_time_s = 0;  // field DeltaTheta: dtime, dtheta
    float delta_theta_deg[3]{};
    float delta_vel_mps[3]{};
    float mag_gauss[3]{};
    float accel_mps2[3]{};
    float angular_rate_radps[3]{};
    uint16_t sens_sat = 0;
    uint8_t raw[40]{};  // Raw: not documented for fw2, kept as bytes
    bool operator==(const ImuData&) const = default;
};

struct AttitudeData {  // group 5
    uint16_t vpe_status = 0;
    float yaw_pitch_roll_deg[3]{};
    float quaternion[4]{};  // x, y, z, w
    float dcm[9]{};         // in the device's order
    float mag_ned_gauss[3]{};
    float accel_ned_mps2[3]{};
    float linear_accel_body_mps2[3]{};
    float linear_accel_ned_mps2[3]{};
    float ypr_u_deg[3]{};  // attitude uncertainty
    bool operator==(const AttitudeData&) const = default;
};

// A decoded packet: what it carried (sel) and the values; fields not selected stay zero.
struct Packet {
    Selection sel;
    CommonData common;
    ImuData imu;
    AttitudeData attitude;
    bool operator==(const Packet&) const = default;
};

// One wire item of a field, in wire order. Composite fields (common Imu, MagPres, DeltaTheta;
// IMU DeltaTheta) have several parts with the same group and bit. `key` is the snake_case
// name used by rigdecode (without its group prefix, see docs/protocols/vn100.md).
enum class PartKind : uint8_t { kU8, kU16, kU32, kU64, kF32 };
struct FieldPart {
    int group;
    uint16_t field;
    const char* key;
    PartKind kind;
    uint8_t count;
    void* (*at)(Packet&);  // first element of the value in a Packet
};
// Every part of every VN-100 field, sorted by group, bit, then wire order.
std::span<const FieldPart> field_parts();
size_t part_bytes(const FieldPart& p);

enum class DecodeStatus {
    kOk,
    kBadSync,
    kBadHeader,  // no derivable length (see HeaderStatus)
    kTruncated,  // fewer bytes than the header says
    kBadCrc,
    kUnsupported,  // valid packet but a group or field a VN-100 fw2 does not have
};

// Decodes one whole packet (sync through CRC; extra bytes after it are an error: kTruncated is
// for short input, a longer span is kBadHeader). Verifies the CRC itself.
DecodeStatus decode_packet(std::span<const uint8_t> packet, Packet& out);

// Encodes p's selection and values into out; returns the bytes written, 0 when the selection
// is not VN-100 or out is too small.
size_t encode_packet(const Packet& p, std::span<uint8_t> out);

// --- Status words -------------------------------------------------------------------------

struct SensSat {  // IMU group bit 11 (docs/protocols/vn100.md §2.3, SensSat table)
    bool mag[3]{};
    bool accel[3]{};  // bits 3-5
    bool gyro[3]{};   // bits 6-8
    bool pressure = false;
};
SensSat decode_sens_sat(uint16_t w);

struct VpeStatus {                 // docs/protocols/vn100.md §2.3, VpeStatus table
    uint8_t attitude_quality = 0;  // bits 0-1
    bool gyro_saturation = false;
    bool gyro_saturation_recovery = false;
    uint8_t mag_disturbance = 0;  // bits 4-5
    bool mag_saturation = false;
    uint8_t acc_disturbance = 0;  // bits 7-8
    bool acc_saturation = false;
    bool known_mag_disturbance = false;
    bool known_accel_disturbance = false;
};
VpeStatus decode_vpe_status(uint16_t w);

// --- The sample a daemon publishes --------------------------------------------------------

struct ImuSample {
    bool has_angular_rate = false;
    bool has_accel = false;
    bool has_time_startup = false;
    bool has_sens_sat = false;
    float angular_rate_radps[3]{};  // IMU-group AngularRate, else common AngularRate
    float accel_mps2[3]{};          // IMU-group Accel, else common Accel
    uint64_t time_startup_ns = 0;
    uint16_t sens_sat = 0;
    bool gyro_sat[3]{};   // SensSat bits 6-8
    bool accel_sat[3]{};  // SensSat bits 3-5
};
ImuSample to_sample(const Packet& p);

}  // namespace tumble::vn100
