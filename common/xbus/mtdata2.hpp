// MTData2 (MID 0x36) payload codec, docs/protocols/xbus.md §1.4: a sequence of (DataID u16 BE, Size
// u8, data) packets decoded into typed values in SI units (as the device sends them: rad/s, m/s²,
// m/s, degrees for Euler angles and latitude/longitude, °C).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace tumble::xbus {

// Format bits 1..0 of a data id (docs/protocols/xbus.md §1.4).
enum class Precision : uint8_t { kFloat32 = 0, kFp1220 = 1, kFp1632 = 2, kFloat64 = 3 };
// Format bits 3..2 (orientation and velocity groups).
enum class CoordFrame : uint8_t { kEnu = 0x0, kNed = 0x4, kNwu = 0x8 };

inline constexpr uint16_t kPrecisionMask = 0x0003;
inline constexpr uint16_t kFrameMask = 0x000C;
inline constexpr uint16_t kTypeMask = 0xFFF0;  // group + type, format bits cleared

// Data ids with the format nibble clear (docs/protocols/xbus.md §1.4 table, plus ids seen in the
// captures).
namespace id {
inline constexpr uint16_t kTemperature = 0x0810;
inline constexpr uint16_t kUtcTime = 0x1010;
inline constexpr uint16_t kPacketCounter = 0x1020;
inline constexpr uint16_t kSampleTimeFine = 0x1060;
inline constexpr uint16_t kSampleTimeCoarse = 0x1070;
inline constexpr uint16_t kQuaternion = 0x2010;
inline constexpr uint16_t kRotationMatrix = 0x2020;
inline constexpr uint16_t kEulerAngles = 0x2030;
inline constexpr uint16_t kBaroPressure = 0x3010;
inline constexpr uint16_t kDeltaV = 0x4010;
inline constexpr uint16_t kAcceleration = 0x4020;
inline constexpr uint16_t kFreeAcceleration = 0x4030;
inline constexpr uint16_t kAccelerationHr = 0x4040;
inline constexpr uint16_t kAltitudeEllipsoid = 0x5020;
inline constexpr uint16_t kPositionEcef = 0x5030;
inline constexpr uint16_t kLatLon = 0x5040;
inline constexpr uint16_t kGnssPvtData = 0x7010;
inline constexpr uint16_t kGnssSatInfo = 0x7020;
inline constexpr uint16_t kRateOfTurn = 0x8020;
inline constexpr uint16_t kDeltaQ = 0x8030;
inline constexpr uint16_t kRateOfTurnHr = 0x8040;
inline constexpr uint16_t kMagneticField = 0xC020;
inline constexpr uint16_t kVelocityXyz = 0xD010;
inline constexpr uint16_t kStatusByte = 0xE010;
inline constexpr uint16_t kStatusWord = 0xE020;
}  // namespace id

// Fields the decoder knows; one bit each in MtData2::present.
enum class Field : uint8_t {
    kPacketCounter,
    kSampleTimeFine,
    kSampleTimeCoarse,
    kUtcTime,
    kQuaternion,
    kRotationMatrix,
    kEulerAngles,
    kDeltaV,
    kAcceleration,
    kFreeAcceleration,
    kAccelerationHr,
    kRateOfTurn,
    kDeltaQ,
    kRateOfTurnHr,
    kMagneticField,
    kTemperature,
    kBaroPressure,
    kStatusByte,
    kStatusWord,
    kLatLon,
    kAltitudeEllipsoid,
    kPositionEcef,
    kVelocityXyz,
    kGnssPvt,
    kCount
};
inline constexpr size_t kFieldCount = static_cast<size_t>(Field::kCount);

// The static description of one field: its id, name and wire shape.
struct FieldInfo {
    Field field;
    uint16_t base_id;       // format nibble clear
    std::string_view name;  // Xsens name, e.g. "RateOfTurn"
    std::string_view key;   // snake_case key for JSON, e.g. "rate_of_turn"
    uint8_t reals;          // number of real values (0: fixed-layout integer field)
    uint8_t fixed_bytes;    // size of an integer field (reals == 0)
};
std::span<const FieldInfo> field_table();
const FieldInfo& field_info(Field f);
// The field an id belongs to, or nullptr for an id this decoder does not know (or a
// precision on an integer field, which the device does not define).
const FieldInfo* find_field(uint16_t data_id);

size_t precision_bytes(Precision p);
// One real in the given precision (docs/protocols/xbus.md §1.4 fixed-point definitions); exact for
// every precision (a fixed-point value is an integer times a power of two).
double load_real(const uint8_t* p, Precision prec);
// Rounds to the nearest representable value, saturating the fixed-point ranges.
void store_real(uint8_t* p, double v, Precision prec);

struct UtcTime {
    uint32_t nanosecond = 0;
    uint16_t year = 0;
    uint8_t month = 0, day = 0, hour = 0, minute = 0, second = 0;
    uint8_t flags = 0;  // validity bits
    friend bool operator==(const UtcTime&, const UtcTime&) = default;
};

// "2019-01-20T13:47:24.1219Z": RFC 3339, fraction without trailing zeros. Writes into buf.
inline constexpr size_t kUtcIsoBytes = 32;
std::string_view format_utc_iso(const UtcTime& u, std::span<char, kUtcIsoBytes> buf);

// GNSS PVT data (id 0x7010, 94 bytes): the receiver's navigation solution, as sent
// (u-blox NAV-PVT units: ms, ns, 1e-7 deg, mm, mm/s, 1e-5 deg, DOPs ×0.01).
struct GnssPvt {
    uint32_t itow_ms = 0;
    uint16_t year = 0;
    uint8_t month = 0, day = 0, hour = 0, minute = 0, second = 0, valid = 0;
    uint32_t t_acc_ns = 0;
    int32_t nano_ns = 0;
    uint8_t fix_type = 0, flags = 0, num_sv = 0, reserved1 = 0;
    int32_t lon_1e7deg = 0, lat_1e7deg = 0, height_mm = 0, hmsl_mm = 0;
    uint32_t h_acc_mm = 0, v_acc_mm = 0;
    int32_t vel_n_mmps = 0, vel_e_mmps = 0, vel_d_mmps = 0, g_speed_mmps = 0;
    int32_t head_mot_1e5deg = 0;
    uint32_t s_acc_mmps = 0, head_acc_1e5deg = 0;
    int32_t head_veh_1e5deg = 0;
    uint16_t gdop = 0, pdop = 0, tdop = 0, vdop = 0, hdop = 0, ndop = 0, edop = 0;
    friend bool operator==(const GnssPvt&, const GnssPvt&) = default;
};
inline constexpr size_t kGnssPvtBytes = 94;
// The PVT fields in wire order, as (snake_case name with unit, value) for printing.
inline constexpr size_t kGnssPvtFieldCount = 35;
std::span<const std::string_view, kGnssPvtFieldCount> gnss_pvt_names();
std::array<int64_t, kGnssPvtFieldCount> gnss_pvt_values(const GnssPvt& g);

// A real-valued field: up to 9 values, with the precision and frame it came in (the encoder
// writes it back the same way).
struct RealField {
    std::array<double, 9> v{};
    Precision precision = Precision::kFloat32;
    CoordFrame frame = CoordFrame::kEnu;
};

struct MtData2 {
    uint32_t present = 0;  // bit per Field
    uint16_t packet_counter = 0;
    uint32_t sample_time_fine = 0;    // 10 kHz ticks
    uint32_t sample_time_coarse = 0;  // s
    uint32_t baro_pressure_pa = 0;
    uint8_t status_byte = 0;
    uint32_t status_word = 0;
    UtcTime utc;
    GnssPvt gnss_pvt;
    // Real-valued fields, indexed by Field: quaternion q0..q3 (scalar first), rotation
    // matrix (9), euler_angles deg (roll, pitch, yaw), delta_v m/s, acceleration m/s²,
    // free_acceleration m/s², acceleration_hr m/s², rate_of_turn rad/s, delta_q (4),
    // rate_of_turn_hr rad/s, magnetic_field a.u., temperature °C, lat_lon deg,
    // altitude_ellipsoid m, position_ecef m, velocity_xyz m/s.
    std::array<RealField, kFieldCount> real{};
    uint16_t unknown_ids = 0;  // packets skipped by size because their id is not known

    bool has(Field f) const { return (present >> static_cast<unsigned>(f)) & 1u; }
    void set(Field f) { present |= 1u << static_cast<unsigned>(f); }
    const RealField& r(Field f) const { return real[static_cast<size_t>(f)]; }
    RealField& r(Field f) { return real[static_cast<size_t>(f)]; }
};

enum class Mtdata2Status : uint8_t {
    kOk,
    kTruncated,  // a packet header or its data runs past the payload
    kBadSize,    // a known id whose size does not match its precision
};
std::string_view to_string(Mtdata2Status s);

// Decodes a whole MTData2 payload. On an error the fields decoded before it are kept and
// `error_offset` (if given) says where in the payload it happened.
Mtdata2Status decode_mtdata2(std::span<const uint8_t> payload,
                             MtData2& out,
                             size_t* error_offset = nullptr);

// Writes one packet (id, size, data). Returns bytes written, 0 if it does not fit.
size_t put_packet(std::span<uint8_t> out, uint16_t data_id, std::span<const uint8_t> data);
// Writes a real-valued packet in the precision and frame given by `data_id`'s format bits.
size_t put_reals(std::span<uint8_t> out, uint16_t data_id, std::span<const double> values);
// Encodes every present field of `m` in the Field order (with each real field's precision
// and frame). Returns the payload size, 0 if `out` is too small.
size_t encode_mtdata2(const MtData2& m, std::span<uint8_t> out);

// docs/protocols/xbus.md §1.5 StatusWord bits the rig cares about.
struct StatusFlags {
    bool self_test = false;
    bool filter_valid = false;
    bool gnss_fix = false;
    std::array<bool, 3> accel_clip{};  // bits 8..10
    std::array<bool, 3> gyro_clip{};   // bits 11..13
    std::array<bool, 3> mag_clip{};    // bits 14..16
    bool clipping = false;             // bit 19: any of bits 8..16
    bool sync_in = false;              // bit 21
    bool sync_out = false;             // bit 22
    uint8_t filter_mode = 0;           // bits 23..25
};
StatusFlags decode_status_word(uint32_t w);

// What the daemon takes from one MTData2 message.
struct ImuSample {
    std::array<double, 3> rate_of_turn_radps{};
    std::array<double, 3> acceleration_mps2{};
    uint16_t packet_counter = 0;
    uint32_t sample_time_fine = 0;  // 10 kHz ticks
    uint32_t status_word = 0;       // bits 0..7 only when the device sent StatusByte
    std::array<bool, 3> gyro_clip{};
    std::array<bool, 3> accel_clip{};
    bool has_rate_of_turn = false;
    bool has_acceleration = false;
    bool has_packet_counter = false;
    bool has_sample_time_fine = false;
    bool has_status_word = false;  // StatusWord (with clip bits) was present
    bool has_status_byte = false;  // only StatusByte (no clip bits) was present
};
ImuSample to_imu_sample(const MtData2& m);

}  // namespace tumble::xbus
