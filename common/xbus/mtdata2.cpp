#include "xbus/mtdata2.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "util/bytes.hpp"

namespace tumble::xbus {

namespace {

// docs/protocols/xbus.md §1.4 table; LatLon .. GnssPvt are the extra ids of the MTi-G-710 captures.
constexpr FieldInfo kFields[] = {
    {Field::kPacketCounter, id::kPacketCounter, "PacketCounter", "packet_counter", 0, 2},
    {Field::kSampleTimeFine, id::kSampleTimeFine, "SampleTimeFine", "sample_time_fine", 0, 4},
    {Field::kSampleTimeCoarse,
     id::kSampleTimeCoarse,
     "SampleTimeCoarse",
     "sample_time_coarse",
     0,
     4},
    {Field::kUtcTime, id::kUtcTime, "UtcTime", "utc_time", 0, 12},
    {Field::kQuaternion, id::kQuaternion, "Quaternion", "quaternion", 4, 0},
    {Field::kRotationMatrix, id::kRotationMatrix, "RotationMatrix", "rotation_matrix", 9, 0},
    {Field::kEulerAngles, id::kEulerAngles, "EulerAngles", "euler_angles", 3, 0},
    {Field::kDeltaV, id::kDeltaV, "DeltaV", "delta_v", 3, 0},
    {Field::kAcceleration, id::kAcceleration, "Acceleration", "acceleration", 3, 0},
    {Field::kFreeAcceleration,
     id::kFreeAcceleration,
     "FreeAcceleration",
     "free_acceleration",
     3,
     0},
    {Field::kAccelerationHr, id::kAccelerationHr, "AccelerationHR", "acceleration_hr", 3, 0},
    {Field::kRateOfTurn, id::kRateOfTurn, "RateOfTurn", "rate_of_turn", 3, 0},
    {Field::kDeltaQ, id::kDeltaQ, "DeltaQ", "delta_q", 4, 0},
    {Field::kRateOfTurnHr, id::kRateOfTurnHr, "RateOfTurnHR", "rate_of_turn_hr", 3, 0},
    {Field::kMagneticField, id::kMagneticField, "MagneticField", "magnetic_field", 3, 0},
    {Field::kTemperature, id::kTemperature, "Temperature", "temperature", 1, 0},
    {Field::kBaroPressure, id::kBaroPressure, "BaroPressure", "baro_pressure", 0, 4},
    {Field::kStatusByte, id::kStatusByte, "StatusByte", "status_byte", 0, 1},
    {Field::kStatusWord, id::kStatusWord, "StatusWord", "status_word", 0, 4},
    {Field::kLatLon, id::kLatLon, "LatLon", "lat_lon", 2, 0},
    {Field::kAltitudeEllipsoid,
     id::kAltitudeEllipsoid,
     "AltitudeEllipsoid",
     "altitude_ellipsoid",
     1,
     0},
    {Field::kPositionEcef, id::kPositionEcef, "PositionEcef", "position_ecef", 3, 0},
    {Field::kVelocityXyz, id::kVelocityXyz, "VelocityXYZ", "velocity_xyz", 3, 0},
    {Field::kGnssPvt, id::kGnssPvtData, "GnssPvtData", "gnss_pvt", 0, kGnssPvtBytes},
};
static_assert(std::size(kFields) == kFieldCount);

constexpr bool table_in_field_order() {
    for (size_t i = 0; i < std::size(kFields); ++i)
        if (static_cast<size_t>(kFields[i].field) != i) return false;
    return true;
}
static_assert(table_in_field_order(), "field_info() indexes kFields by Field");

constexpr double kTwo20 = 1048576.0;     // 2^20
constexpr double kTwo32 = 4294967296.0;  // 2^32
constexpr int64_t kFp1632Max = (int64_t{1} << 47) - 1;

int64_t round_clamped(double x, int64_t lo, int64_t hi) {
    if (std::isnan(x)) return 0;
    if (x <= static_cast<double>(lo)) return lo;
    if (x >= static_cast<double>(hi)) return hi;
    return std::llround(x);
}

void decode_utc(const uint8_t* p, UtcTime& u) {
    u.nanosecond = load_be32(p);
    u.year = load_be16(p + 4);
    u.month = p[6];
    u.day = p[7];
    u.hour = p[8];
    u.minute = p[9];
    u.second = p[10];
    u.flags = p[11];
}

void encode_utc(uint8_t* p, const UtcTime& u) {
    store_be32(p, u.nanosecond);
    store_be16(p + 4, u.year);
    p[6] = u.month;
    p[7] = u.day;
    p[8] = u.hour;
    p[9] = u.minute;
    p[10] = u.second;
    p[11] = u.flags;
}

int32_t load_bei32(const uint8_t* p) { return static_cast<int32_t>(load_be32(p)); }
void store_bei32(uint8_t* p, int32_t v) { store_be32(p, static_cast<uint32_t>(v)); }

// GNSS PVT layout, big-endian like every Xbus field (offsets checked against the golden
// values of the MTi-G-710 capture).
void decode_pvt(const uint8_t* p, GnssPvt& g) {
    g.itow_ms = load_be32(p + 0);
    g.year = load_be16(p + 4);
    g.month = p[6];
    g.day = p[7];
    g.hour = p[8];
    g.minute = p[9];
    g.second = p[10];
    g.valid = p[11];
    g.t_acc_ns = load_be32(p + 12);
    g.nano_ns = load_bei32(p + 16);
    g.fix_type = p[20];
    g.flags = p[21];
    g.num_sv = p[22];
    g.reserved1 = p[23];
    g.lon_1e7deg = load_bei32(p + 24);
    g.lat_1e7deg = load_bei32(p + 28);
    g.height_mm = load_bei32(p + 32);
    g.hmsl_mm = load_bei32(p + 36);
    g.h_acc_mm = load_be32(p + 40);
    g.v_acc_mm = load_be32(p + 44);
    g.vel_n_mmps = load_bei32(p + 48);
    g.vel_e_mmps = load_bei32(p + 52);
    g.vel_d_mmps = load_bei32(p + 56);
    g.g_speed_mmps = load_bei32(p + 60);
    g.head_mot_1e5deg = load_bei32(p + 64);
    g.s_acc_mmps = load_be32(p + 68);
    g.head_acc_1e5deg = load_be32(p + 72);
    g.head_veh_1e5deg = load_bei32(p + 76);
    g.gdop = load_be16(p + 80);
    g.pdop = load_be16(p + 82);
    g.tdop = load_be16(p + 84);
    g.vdop = load_be16(p + 86);
    g.hdop = load_be16(p + 88);
    g.ndop = load_be16(p + 90);
    g.edop = load_be16(p + 92);
}

void encode_pvt(uint8_t* p, const GnssPvt& g) {
    store_be32(p + 0, g.itow_ms);
    store_be16(p + 4, g.year);
    p[6] = g.month;
    p[7] = g.day;
    p[8] = g.hour;
    p[9] = g.minute;
    p[10] = g.second;
    p[11] = g.valid;
    store_be32(p + 12, g.t_acc_ns);
    store_bei32(p + 16, g.nano_ns);
    p[20] = g.fix_type;
    p[21] = g.flags;
    p[22] = g.num_sv;
    p[23] = g.reserved1;
    store_bei32(p + 24, g.lon_1e7deg);
    store_bei32(p + 28, g.lat_1e7deg);
    store_bei32(p + 32, g.height_mm);
    store_bei32(p + 36, g.hmsl_mm);
    store_be32(p + 40, g.h_acc_mm);
    store_be32(p + 44, g.v_acc_mm);
    store_bei32(p + 48, g.vel_n_mmps);
    store_bei32(p + 52, g.vel_e_mmps);
    store_bei32(p + 56, g.vel_d_mmps);
    store_bei32(p + 60, g.g_speed_mmps);
    store_bei32(p + 64, g.head_mot_1e5deg);
    store_be32(p + 68, g.s_acc_mmps);
    store_be32(p + 72, g.head_acc_1e5deg);
    store_bei32(p + 76, g.head_veh_1e5deg);
    store_be16(p + 80, g.gdop);
    store_be16(p + 82, g.pdop);
    store_be16(p + 84, g.tdop);
    store_be16(p + 86, g.vdop);
    store_be16(p + 88, g.hdop);
    store_be16(p + 90, g.ndop);
    store_be16(p + 92, g.edop);
}

// Integer fields: size already checked against FieldInfo::fixed_bytes.
void decode_fixed(Field f, const uint8_t* p, MtData2& m) {
    switch (f) {
        case Field::kPacketCounter: m.packet_counter = load_be16(p); break;
        case Field::kSampleTimeFine: m.sample_time_fine = load_be32(p); break;
        case Field::kSampleTimeCoarse: m.sample_time_coarse = load_be32(p); break;
        case Field::kUtcTime: decode_utc(p, m.utc); break;
        case Field::kBaroPressure: m.baro_pressure_pa = load_be32(p); break;
        case Field::kStatusByte: m.status_byte = p[0]; break;
        case Field::kStatusWord: m.status_word = load_be32(p); break;
        case Field::kGnssPvt: decode_pvt(p, m.gnss_pvt); break;
        default: break;
    }
}

void encode_fixed(Field f, uint8_t* p, const MtData2& m) {
    switch (f) {
        case Field::kPacketCounter: store_be16(p, m.packet_counter); break;
        case Field::kSampleTimeFine: store_be32(p, m.sample_time_fine); break;
        case Field::kSampleTimeCoarse: store_be32(p, m.sample_time_coarse); break;
        case Field::kUtcTime: encode_utc(p, m.utc); break;
        case Field::kBaroPressure: store_be32(p, m.baro_pressure_pa); break;
        case Field::kStatusByte: p[0] = m.status_byte; break;
        case Field::kStatusWord: store_be32(p, m.status_word); break;
        case Field::kGnssPvt: encode_pvt(p, m.gnss_pvt); break;
        default: break;
    }
}

size_t field_bytes(const FieldInfo& fi, Precision prec) {
    return fi.reals ? size_t{fi.reals} * precision_bytes(prec) : fi.fixed_bytes;
}

}  // namespace

std::span<const std::string_view, kGnssPvtFieldCount> gnss_pvt_names() {
    static constexpr std::string_view kNames[kGnssPvtFieldCount] = {"itow_ms",
                                                                    "year",
                                                                    "month",
                                                                    "day",
                                                                    "hour",
                                                                    "min",
                                                                    "sec",
                                                                    "valid",
                                                                    "t_acc_ns",
                                                                    "nano_ns",
                                                                    "fix_type",
                                                                    "flags",
                                                                    "num_sv",
                                                                    "reserved1",
                                                                    "lon_1e7deg",
                                                                    "lat_1e7deg",
                                                                    "height_mm",
                                                                    "hmsl_mm",
                                                                    "h_acc_mm",
                                                                    "v_acc_mm",
                                                                    "vel_n_mmps",
                                                                    "vel_e_mmps",
                                                                    "vel_d_mmps",
                                                                    "g_speed_mmps",
                                                                    "head_mot_1e5deg",
                                                                    "s_acc_mmps",
                                                                    "head_acc_1e5deg",
                                                                    "head_veh_1e5deg",
                                                                    "gdop_1e2",
                                                                    "pdop_1e2",
                                                                    "tdop_1e2",
                                                                    "vdop_1e2",
                                                                    "hdop_1e2",
                                                                    "ndop_1e2",
                                                                    "edop_1e2"};
    return std::span<const std::string_view, kGnssPvtFieldCount>(kNames);
}

std::array<int64_t, kGnssPvtFieldCount> gnss_pvt_values(const GnssPvt& g) {
    return {g.itow_ms,
            g.year,
            g.month,
            g.day,
            g.hour,
            g.minute,
            g.second,
            g.valid,
            g.t_acc_ns,
            g.nano_ns,
            g.fix_type,
            g.flags,
            g.num_sv,
            g.reserved1,
            g.lon_1e7deg,
            g.lat_1e7deg,
            g.height_mm,
            g.hmsl_mm,
            g.h_acc_mm,
            g.v_acc_mm,
            g.vel_n_mmps,
            g.vel_e_mmps,
            g.vel_d_mmps,
            g.g_speed_mmps,
            g.head_mot_1e5deg,
            g.s_acc_mmps,
            g.head_acc_1e5deg,
            g.head_veh_1e5deg,
            g.gdop,
            g.pdop,
            g.tdop,
            g.vdop,
            g.hdop,
            g.ndop,
            g.edop};
}

std::span<const FieldInfo> field_table() { return kFields; }
const FieldInfo& field_info(Field f) { return kFields[static_cast<size_t>(f)]; }

const FieldInfo* find_field(uint16_t data_id) {
    const auto base = static_cast<uint16_t>(data_id & kTypeMask);
    const auto format = static_cast<uint16_t>(data_id & 0x000Fu);
    for (const FieldInfo& fi : kFields) {
        if (fi.base_id != base) continue;
        if (fi.reals == 0) return format == 0 ? &fi : nullptr;
        // Frame code 0xC is not defined (docs/protocols/xbus.md §1.4).
        return (format & kFrameMask) == kFrameMask ? nullptr : &fi;
    }
    return nullptr;
}

size_t precision_bytes(Precision p) {
    switch (p) {
        case Precision::kFloat32: return 4;
        case Precision::kFp1220: return 4;
        case Precision::kFp1632: return 6;
        case Precision::kFloat64: return 8;
    }
    return 4;
}

double load_real(const uint8_t* p, Precision prec) {
    switch (prec) {
        case Precision::kFloat32: return static_cast<double>(load_be_f32(p));
        case Precision::kFp1220: return static_cast<double>(load_bei32(p)) / kTwo20;
        case Precision::kFp1632: {
            // docs/protocols/xbus.md §1.4: 32-bit fraction (BE) first, then the signed 16-bit
            // integer part.
            const auto ipart = static_cast<int16_t>(load_be16(p + 4));
            const int64_t raw = int64_t{ipart} * (int64_t{1} << 32) + int64_t{load_be32(p)};
            return static_cast<double>(raw) / kTwo32;
        }
        case Precision::kFloat64: return load_be_f64(p);
    }
    return 0.0;
}

void store_real(uint8_t* p, double v, Precision prec) {
    switch (prec) {
        case Precision::kFloat32: {
            constexpr auto kMax = static_cast<double>(std::numeric_limits<float>::max());
            // Out-of-range double to float is undefined; saturate to infinity instead.
            const float f = v > kMax    ? std::numeric_limits<float>::infinity()
                            : v < -kMax ? -std::numeric_limits<float>::infinity()
                                        : static_cast<float>(v);
            store_be_f32(p, f);
            break;
        }
        case Precision::kFp1220: {
            const int64_t raw = round_clamped(v * kTwo20,
                                              std::numeric_limits<int32_t>::min(),
                                              std::numeric_limits<int32_t>::max());
            store_be32(p, static_cast<uint32_t>(raw));
            break;
        }
        case Precision::kFp1632: {
            const int64_t raw = round_clamped(v * kTwo32, -kFp1632Max - 1, kFp1632Max);
            const auto u = static_cast<uint64_t>(raw);
            store_be32(p, static_cast<uint32_t>(u));
            store_be16(p + 4, static_cast<uint16_t>(u >> 32));
            break;
        }
        case Precision::kFloat64: store_be_f64(p, v); break;
    }
}

std::string_view to_string(Mtdata2Status s) {
    switch (s) {
        case Mtdata2Status::kOk: return "ok";
        case Mtdata2Status::kTruncated: return "truncated";
        case Mtdata2Status::kBadSize: return "bad_size";
    }
    return "?";
}

Mtdata2Status decode_mtdata2(std::span<const uint8_t> payload, MtData2& out, size_t* error_offset) {
    out = MtData2{};
    size_t i = 0;
    const size_t n = payload.size();
    auto fail = [&](Mtdata2Status s) {
        if (error_offset) *error_offset = i;
        return s;
    };
    while (i < n) {
        if (n - i < 3) return fail(Mtdata2Status::kTruncated);
        const uint16_t data_id = load_be16(&payload[i]);
        const size_t size = payload[i + 2];
        if (n - i - 3 < size) return fail(Mtdata2Status::kTruncated);
        const uint8_t* d = &payload[i + 3];
        const FieldInfo* fi = find_field(data_id);
        if (!fi) {
            // docs/protocols/xbus.md §1.4: an unknown packet is skipped by its Size.
            ++out.unknown_ids;
        } else {
            const auto prec = static_cast<Precision>(data_id & kPrecisionMask);
            if (size != field_bytes(*fi, prec)) return fail(Mtdata2Status::kBadSize);
            if (fi->reals == 0) {
                decode_fixed(fi->field, d, out);
            } else {
                RealField& rf = out.r(fi->field);
                rf.precision = prec;
                rf.frame = static_cast<CoordFrame>(data_id & kFrameMask);
                const size_t step = precision_bytes(prec);
                for (size_t k = 0; k < fi->reals; ++k) rf.v[k] = load_real(d + k * step, prec);
            }
            out.set(fi->field);
        }
        i += 3 + size;
    }
    return Mtdata2Status::kOk;
}

size_t put_packet(std::span<uint8_t> out, uint16_t data_id, std::span<const uint8_t> data) {
    if (data.size() > 0xFF || out.size() < 3 + data.size()) return 0;
    store_be16(out.data(), data_id);
    out[2] = static_cast<uint8_t>(data.size());
    if (!data.empty()) std::memcpy(out.data() + 3, data.data(), data.size());
    return 3 + data.size();
}

size_t put_reals(std::span<uint8_t> out, uint16_t data_id, std::span<const double> values) {
    const auto prec = static_cast<Precision>(data_id & kPrecisionMask);
    const size_t step = precision_bytes(prec);
    const size_t size = values.size() * step;
    if (size > 0xFF || out.size() < 3 + size) return 0;
    store_be16(out.data(), data_id);
    out[2] = static_cast<uint8_t>(size);
    for (size_t k = 0; k < values.size(); ++k)
        store_real(out.data() + 3 + k * step, values[k], prec);
    return 3 + size;
}

size_t encode_mtdata2(const MtData2& m, std::span<uint8_t> out) {
    size_t i = 0;
    for (const FieldInfo& fi : kFields) {
        if (!m.has(fi.field)) continue;
        size_t w = 0;
        if (fi.reals == 0) {
            if (out.size() - i < 3 + size_t{fi.fixed_bytes}) return 0;
            store_be16(&out[i], fi.base_id);
            out[i + 2] = fi.fixed_bytes;
            encode_fixed(fi.field, &out[i + 3], m);
            w = 3 + size_t{fi.fixed_bytes};
        } else {
            const RealField& rf = m.r(fi.field);
            const auto data_id = static_cast<uint16_t>(
                fi.base_id | static_cast<uint16_t>(rf.frame) | static_cast<uint16_t>(rf.precision));
            w = put_reals(out.subspan(i), data_id, std::span(rf.v.data(), fi.reals));
            if (w == 0) return 0;
        }
        i += w;
    }
    return i;
}

std::string_view format_utc_iso(const UtcTime& u, std::span<char, kUtcIsoBytes> buf) {
    // RFC 3339 with the fraction's trailing zeros dropped (and no fraction when it is 0),
    // the form of the golden files.
    auto put = [&buf](size_t at, unsigned v, int digits) {
        for (int d = digits - 1; d >= 0; --d) {
            buf[at + static_cast<size_t>(d)] = static_cast<char>('0' + v % 10);
            v /= 10;
        }
    };
    put(0, u.year, 4);
    buf[4] = '-';
    put(5, u.month, 2);
    buf[7] = '-';
    put(8, u.day, 2);
    buf[10] = 'T';
    put(11, u.hour, 2);
    buf[13] = ':';
    put(14, u.minute, 2);
    buf[16] = ':';
    put(17, u.second, 2);
    size_t n = 19;
    if (u.nanosecond != 0) {
        buf[n++] = '.';
        put(n, u.nanosecond % 1000000000u, 9);
        n += 9;
        while (buf[n - 1] == '0') --n;
    }
    buf[n++] = 'Z';
    return {buf.data(), n};
}

StatusFlags decode_status_word(uint32_t w) {
    auto bit = [w](unsigned b) { return ((w >> b) & 1u) != 0; };
    StatusFlags s;
    s.self_test = bit(0);
    s.filter_valid = bit(1);
    s.gnss_fix = bit(2);
    for (unsigned a = 0; a < 3; ++a) {
        s.accel_clip[a] = bit(8 + a);
        s.gyro_clip[a] = bit(11 + a);
        s.mag_clip[a] = bit(14 + a);
    }
    s.clipping = bit(19);
    s.sync_in = bit(21);
    s.sync_out = bit(22);
    s.filter_mode = static_cast<uint8_t>((w >> 23) & 0x7u);
    return s;
}

ImuSample to_imu_sample(const MtData2& m) {
    ImuSample s;
    if (m.has(Field::kRateOfTurn)) {
        s.has_rate_of_turn = true;
        for (size_t a = 0; a < 3; ++a) s.rate_of_turn_radps[a] = m.r(Field::kRateOfTurn).v[a];
    }
    if (m.has(Field::kAcceleration)) {
        s.has_acceleration = true;
        for (size_t a = 0; a < 3; ++a) s.acceleration_mps2[a] = m.r(Field::kAcceleration).v[a];
    }
    s.has_packet_counter = m.has(Field::kPacketCounter);
    s.packet_counter = m.packet_counter;
    s.has_sample_time_fine = m.has(Field::kSampleTimeFine);
    s.sample_time_fine = m.sample_time_fine;
    if (m.has(Field::kStatusWord)) {
        s.has_status_word = true;
        s.status_word = m.status_word;
        const StatusFlags f = decode_status_word(m.status_word);
        s.gyro_clip = f.gyro_clip;
        s.accel_clip = f.accel_clip;
    } else if (m.has(Field::kStatusByte)) {
        // docs/protocols/xbus.md §1.4: StatusByte is bits 0..7 of the StatusWord; no clip bits in
        // it.
        s.has_status_byte = true;
        s.status_word = m.status_byte;
    }
    return s;
}

}  // namespace tumble::xbus
