// MSOP decode against closed forms (docs/protocols/rs16.md §1, §2): the encoder writes known ranges
// at known azimuths; the oracle is the manual's timing formula t = 55.5 µs (seq-1) + 2.8 µs
// (laser-1) and, for a constant block step, azimuth linear in that time.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"

namespace tumble::rs16 {
namespace {

// XYZ and azimuths are computed in double from the wire-quantised range: the only error is
// floating-point rounding (~1e-13 m), so 1e-6 m and 1e-9° are loose but meaningful bounds.
constexpr double kXyzTol_m = 1e-6;
constexpr double kAzTol_deg = 1e-9;
constexpr double kPi = std::numbers::pi;

// 2024-03-01T12:00:00.250125Z
constexpr int64_t kHeaderNs = 1709294400LL * 1000000000LL + 250125000LL;

MsopBuildInput single_input(double start_cdeg, double step_cdeg, double res_m) {
    MsopBuildInput in;
    in.header_utc_ns = kHeaderNs;
    in.start_azimuth_cdeg = start_cdeg;
    in.block_step_cdeg = step_cdeg;
    in.range_resolution_m = res_m;
    for (size_t f = 0; f < 24; ++f)
        for (size_t l = 0; l < 16; ++l) {
            in.range_m[f][l] = 1.0 + 0.731 * static_cast<double>(f) + 3.17 * static_cast<double>(l);
            in.intensity[f][l] = static_cast<uint8_t>(f * 16 + l);
        }
    return in;
}

MsopPoints decode(const MsopBuildInput& in, const SensorModel& m) {
    std::array<uint8_t, kPacketBytes> wire{};
    encode_msop(build_msop(in), wire);
    MsopRaw raw;
    EXPECT_EQ(decode_msop(wire, raw), DecodeStatus::kOk);
    MsopPoints pts;
    convert_msop(raw, m, pts);
    return pts;
}

double quantised(double r, double res) { return std::round(r / res) * res; }

void expect_point(const Point& p, double range_m, double elev_deg, double az_deg) {
    const double w = elev_deg * kPi / 180.0, a = az_deg * kPi / 180.0;
    EXPECT_NEAR(p.range_m, range_m, 1e-12);
    EXPECT_NEAR(p.x_m, range_m * std::cos(w) * std::cos(a) + 0.03825 * std::cos(a), kXyzTol_m);
    EXPECT_NEAR(p.y_m, -range_m * std::cos(w) * std::sin(a) - 0.03825 * std::sin(a), kXyzTol_m);
    EXPECT_NEAR(p.z_m, range_m * std::sin(w), kXyzTol_m);
}

double wrap360(double deg) { return deg - 360.0 * std::floor(deg / 360.0); }

class SingleReturn : public ::testing::TestWithParam<double> {};

TEST_P(SingleReturn, XyzTimeAndAzimuthMatchClosedForm) {
    const double res = GetParam();
    const auto in = single_input(12345, 40, res);  // 40 cdeg/block = 2 x 20 nominal at 600 rpm
    SensorModel m;
    m.range_resolution_m = res;
    const MsopPoints pts = decode(in, m);
    ASSERT_TRUE(pts.header_utc_ns.has_value());
    EXPECT_EQ(*pts.header_utc_ns, kHeaderNs);
    const auto nominal = nominal_vertical_angles();
    for (size_t f = 0; f < 24; ++f) {
        for (size_t l = 0; l < 16; ++l) {
            const Point& p = pts.points[(f / 2) * 32 + (f % 2) * 16 + l];
            // MAN App. A: seq = f + 1, laser = l + 1.
            const double t_us = 55.5 * static_cast<double>(f) + 2.8 * static_cast<double>(l);
            EXPECT_NEAR(static_cast<double>(p.time_offset_ns), t_us * 1000.0, 1000.0);  // 1 µs
            EXPECT_EQ(p.time_offset_ns, std::llround(t_us * 1000.0));  // and exact in ns
            const double az = wrap360((12345.0 + 40.0 * t_us / 111.0) / 100.0);
            EXPECT_NEAR(p.azimuth_deg, az, kAzTol_deg) << "f=" << f << " l=" << l;
            expect_point(p, quantised(in.range_m[f][l], res), nominal.elevation_deg[l], az);
            EXPECT_EQ(p.laser, l);
            EXPECT_EQ(p.intensity, in.intensity[f][l]);
            EXPECT_EQ(p.return_index, 0);
            EXPECT_TRUE(p.valid);
        }
    }
    EXPECT_EQ(pts.n_valid, 384);
}

INSTANTIATE_TEST_SUITE_P(BothResolutions, SingleReturn, ::testing::Values(0.005, 0.01));

TEST(Rs16Msop, KnownGeometryAndClockwiseSign) {
    // One point at 90° azimuth, laser 8 (+15°), 10 m: it lies on -y (clockwise, §1.5).
    MsopBuildInput in;
    in.start_azimuth_cdeg = 9000;
    in.block_step_cdeg = 0;  // Δ = 0: every point of block 0 sits at exactly 90°
    in.range_m[0][8] = 10.0;
    const MsopPoints pts = decode(in, SensorModel{});
    const Point& p = pts.points[8];
    const double w = 15.0 * kPi / 180.0;
    EXPECT_NEAR(p.x_m, 0.0, kXyzTol_m);
    EXPECT_NEAR(p.y_m, -(10.0 * std::cos(w) + 0.03825), kXyzTol_m);
    EXPECT_NEAR(p.z_m, 10.0 * std::sin(w), kXyzTol_m);
    EXPECT_EQ(pts.n_valid, 1);
}

class DualReturn : public ::testing::TestWithParam<double> {};

TEST_P(DualReturn, BothReturnsShareTimeAndAzimuth) {
    const double res = GetParam();
    MsopBuildInput in;
    in.mode = ReturnMode::kDual;
    in.header_utc_ns = kHeaderNs;
    in.start_azimuth_cdeg = 200;
    in.block_step_cdeg = 20;  // one sequence per block at 600 rpm
    in.range_resolution_m = res;
    for (size_t b = 0; b < 12; ++b)
        for (size_t l = 0; l < 16; ++l) {
            in.range_m[b][l] = 2.0 + 1.3 * static_cast<double>(b) + 0.9 * static_cast<double>(l);
            in.range2_m[b][l] = in.range_m[b][l] + 7.77;
            in.intensity2[b][l] = static_cast<uint8_t>(200 + l);
        }
    SensorModel m;
    m.mode = ReturnMode::kDual;
    m.range_resolution_m = res;
    const MsopPoints pts = decode(in, m);
    const auto nominal = nominal_vertical_angles();
    for (size_t b = 0; b < 12; ++b) {
        for (size_t l = 0; l < 16; ++l) {
            const Point& p1 = pts.points[b * 32 + l];
            const Point& p2 = pts.points[b * 32 + 16 + l];
            const double t_us = 55.5 * static_cast<double>(b) + 2.8 * static_cast<double>(l);
            EXPECT_EQ(p1.time_offset_ns, std::llround(t_us * 1000.0));
            EXPECT_EQ(p2.time_offset_ns, p1.time_offset_ns);
            const double az = (200.0 + 20.0 * t_us / 55.5) / 100.0;
            EXPECT_NEAR(p1.azimuth_deg, az, kAzTol_deg);
            EXPECT_NEAR(p2.azimuth_deg, az, kAzTol_deg);
            expect_point(p1, quantised(in.range_m[b][l], res), nominal.elevation_deg[l], az);
            expect_point(p2, quantised(in.range2_m[b][l], res), nominal.elevation_deg[l], az);
            EXPECT_EQ(p1.return_index, 0);
            EXPECT_EQ(p2.return_index, 1);
            EXPECT_EQ(p2.laser, l);
            EXPECT_EQ(p2.intensity, 200 + l);
        }
    }
    EXPECT_EQ(pts.n_valid, 384);
}

INSTANTIATE_TEST_SUITE_P(BothResolutions, DualReturn, ::testing::Values(0.005, 0.01));

// check_msop (rigd's path) accepts and refuses exactly what decode_msop does, with its header.
TEST(Rs16Msop, CheckAgreesWithTheFullDecode) {
    std::array<uint8_t, kPacketBytes> wire{};
    encode_msop(build_msop(single_input(1000, 40, 0.005)), wire);
    const auto verdict = [&](std::span<const uint8_t> b) {
        MsopRaw raw;
        YmdTime t{};
        const DecodeStatus full = decode_msop(b, raw);
        EXPECT_EQ(check_msop(b, t), full);
        if (full == DecodeStatus::kOk) {
            EXPECT_EQ(ymd_to_utc_ns(t), ymd_to_utc_ns(raw.header_time));
        }
        return full;
    };
    EXPECT_EQ(verdict(wire), DecodeStatus::kOk);
    for (size_t at : {size_t{0}, kHeaderBytes, kHeaderBytes + 2, kPacketBytes - 1}) {
        auto bad = wire;
        bad[at] ^= 0xFF;
        EXPECT_NE(verdict(bad), DecodeStatus::kOk) << at;
    }
    EXPECT_EQ(verdict(std::span<const uint8_t>(wire).first(kPacketBytes - 1)),
              DecodeStatus::kBadSize);
}

TEST(Rs16Msop, AzimuthWrapsAt36000) {
    const auto in = single_input(35990, 40, 0.005);
    const MsopPoints pts = decode(in, SensorModel{});
    MsopRaw raw = build_msop(in);
    EXPECT_EQ(raw.azimuth_cdeg[0], 35990);
    EXPECT_EQ(raw.azimuth_cdeg[1], 30);  // the wire wrapped: Δ = 30 - 35990 + 36000 = 40
    for (size_t i = 0; i < kPointsPerPacket; ++i) {
        const Point& p = pts.points[i];
        const size_t f = (i / 32) * 2 + (i % 32) / 16, l = i % 16;
        const double t_us = 55.5 * static_cast<double>(f) + 2.8 * static_cast<double>(l);
        EXPECT_GE(p.azimuth_deg, 0.0);
        EXPECT_LT(p.azimuth_deg, 360.0);
        EXPECT_NEAR(p.azimuth_deg, wrap360((35990.0 + 40.0 * t_us / 111.0) / 100.0), kAzTol_deg);
    }
    // Block 0 record 16 sits at 359.90 + 0.20 = 0.10°, past the wrap.
    EXPECT_NEAR(pts.points[16].azimuth_deg, 0.10, kAzTol_deg);
}

TEST(Rs16Msop, LastBlockUsesNominalDelta) {
    // Old-firmware-like step of 37 cdeg: blocks 0..10 interpolate with 37, block 11 with the
    // nominal 2 x round(36000 * 10 * 55.5e-6) = 40 at 600 rpm, or 2 x 40 = 80 at 1200 rpm.
    const auto in = single_input(1000, 37, 0.005);
    SensorModel m;
    MsopPoints pts = decode(in, m);
    const double az11 = std::round(1000.0 + 37.0 * 11.0);
    EXPECT_NEAR(pts.points[16].azimuth_deg, (1000.0 + 37.0 / 2.0) / 100.0, kAzTol_deg);
    EXPECT_NEAR(pts.points[11 * 32 + 16].azimuth_deg, (az11 + 40.0 / 2.0) / 100.0, kAzTol_deg);
    EXPECT_EQ(block_az_duration_cdeg(600), 20);
    EXPECT_EQ(block_az_duration_cdeg(1200), 40);
    EXPECT_EQ(block_az_duration_cdeg(300), 10);
    m.rpm = 1200;
    pts = decode(in, m);
    EXPECT_NEAR(pts.points[11 * 32 + 16].azimuth_deg, (az11 + 80.0 / 2.0) / 100.0, kAzTol_deg);
    // Dual: the nominal is one BLOCK_AZ_DURATION; record 5 of the last block at 14 µs.
    m = SensorModel{};
    m.mode = ReturnMode::kDual;
    pts = decode(in, m);
    EXPECT_NEAR(
        pts.points[11 * 32 + 5].azimuth_deg, (az11 + 20.0 * 14.0 / 55.5) / 100.0, kAzTol_deg);
}

TEST(Rs16Msop, BlindZoneRuleWhenDeltaExceedsOneDegree) {
    // FOV 240° -> 80° (the MAN B.3 example): blind range (24000 - 8000) = 16000 cdeg.
    auto in = single_input(7800, 40, 0.005);
    MsopRaw raw = build_msop(in);
    for (size_t b = 6; b < 12; ++b)
        raw.azimuth_cdeg[b] = static_cast<uint16_t>(24000 + 40 * (b - 6));
    SensorModel m;
    m.fov_start_cdeg = 24000;
    m.fov_end_cdeg = 8000;
    EXPECT_EQ(fov_blind_range_cdeg(24000, 8000), 16000);
    MsopPoints pts;
    convert_msop(raw, m, pts);
    EXPECT_EQ(pts.blind_blocks, 1);
    // Block 5 (8000) to block 6 (24000): Δ 16000 > 100 -> nominal 40 for block 5's points...
    EXPECT_NEAR(pts.points[5 * 32 + 16].azimuth_deg, (8000.0 + 20.0) / 100.0, kAzTol_deg);
    // ...and block 6 starts after the blind time 16000 / (36000 * 10 rps) s = 44.444444 ms.
    const int64_t blind_ns = std::llround(16000.0 / 360000.0 * 1e9);
    EXPECT_EQ(pts.points[6 * 32].time_offset_ns, 5 * 111000 + blind_ns);
    EXPECT_EQ(pts.points[11 * 32 + 31].time_offset_ns, 10 * 111000 + blind_ns + 97500);
    EXPECT_EQ(pts.points[5 * 32 + 31].time_offset_ns, 5 * 111000 + 97500);  // before: as usual
    // Exactly 1° is not blind (the rule is Δ > 100).
    for (size_t b = 0; b < 12; ++b) raw.azimuth_cdeg[b] = static_cast<uint16_t>(100 * b);
    convert_msop(raw, m, pts);
    EXPECT_EQ(pts.blind_blocks, 0);
    EXPECT_EQ(pts.points[6 * 32].time_offset_ns, 6 * 111000);
}

TEST(Rs16Msop, RingOrderNominalAndCalibrated) {
    const auto nominal = nominal_vertical_angles();
    for (uint8_t id = 0; id < 16; ++id)  // §3: ring = id below 8, 23 - id above
        EXPECT_EQ(nominal.ring[id], id < 8 ? id : 23 - id) << int{id};
    // A calibrated table with the downward magnitudes reversed: id 0 is -1°, id 7 is -15°.
    std::array<double, 16> deg = nominal.elevation_deg;
    for (size_t i = 0; i < 8; ++i) deg[i] = -(1.0 + 2.0 * static_cast<double>(i));
    Difop d;
    d.vert_angle_raw = vert_angles_to_raw(deg);
    const VerticalAngles cal = vertical_angles(d);
    ASSERT_TRUE(cal.calibrated);
    for (uint8_t id = 0; id < 8; ++id) EXPECT_EQ(cal.ring[id], 7 - id);
    for (uint8_t id = 8; id < 16; ++id) EXPECT_EQ(cal.ring[id], 23 - id);
    // The decoded points carry that ring and the calibrated elevation.
    MsopBuildInput in;
    in.range_m[0][0] = 5.0;
    SensorModel m;
    m.angles = cal;
    MsopPoints pts = decode(in, m);
    EXPECT_EQ(pts.points[0].ring, 7);
    expect_point(pts.points[0], 5.0, -1.0, 0.0);
}

TEST(Rs16Msop, RangeFilter) {
    MsopBuildInput in;
    in.range_m[0][0] = 0.0;    // raw 0: no return
    in.range_m[0][1] = 0.395;  // below 0.4
    in.range_m[0][2] = 0.4;
    in.range_m[0][3] = 200.0;
    in.range_m[0][4] = 200.005;
    const MsopPoints pts = decode(in, SensorModel{});
    EXPECT_FALSE(pts.points[0].valid);
    EXPECT_FALSE(pts.points[1].valid);
    EXPECT_TRUE(pts.points[2].valid);
    EXPECT_TRUE(pts.points[3].valid);
    EXPECT_FALSE(pts.points[4].valid);
    EXPECT_EQ(pts.n_valid, 2);
    // Configurable: RSD's 0.4..230 keeps the last one.
    DecodeParams p;
    p.max_range_m = 230;
    EXPECT_EQ(decode(in, make_sensor_model(p)).n_valid, 3);
}

TEST(Rs16Msop, ResolutionFromDifopAndOverride) {
    MsopBuildInput in;
    in.range_resolution_m = 0.01;
    in.range_m[0][0] = 16.02;  // raw 1602 (MAN p.21 example)
    MsopRaw raw = build_msop(in);
    EXPECT_EQ(raw.distance_raw[0][0], 1602);
    Difop d;
    d.top_frm = {0x06, 0x00, 0x00, 0x00, 0xA0};  // 1 cm rule
    MsopPoints pts;
    convert_msop(raw, make_sensor_model({}, &d), pts);
    EXPECT_DOUBLE_EQ(pts.points[0].range_m, 16.02);
    DecodeParams p;
    p.resolution = RangeResolution::k5mm;  // override wins over the DIFOP
    convert_msop(raw, make_sensor_model(p, &d), pts);
    EXPECT_DOUBLE_EQ(pts.points[0].range_m, 8.01);
    convert_msop(raw, make_sensor_model({}), pts);  // no DIFOP: 5 mm default
    EXPECT_DOUBLE_EQ(pts.points[0].range_m, 8.01);
}

TEST(Rs16Msop, RawRoundTripIsByteExact) {
    auto in = single_input(777, 40, 0.005);
    in.temperature_c = -12.5;
    MsopRaw raw = build_msop(in);
    raw.model_byte = 0x23;
    raw.tail_reserved = {1, 2, 3, 4};
    std::array<uint8_t, kPacketBytes> a{}, b{};
    encode_msop(raw, a);
    MsopRaw back;
    ASSERT_EQ(decode_msop(a, back), DecodeStatus::kOk);
    encode_msop(back, b);
    EXPECT_EQ(a, b);
    EXPECT_EQ(back.model_byte, 0x23);
    EXPECT_DOUBLE_EQ(temperature_c(back.temp_lo, back.temp_hi), -12.5);
}

TEST(Rs16Msop, Temperature) {
    // §1.1.2 by hand: b39 = 0x03, b38 = 0x48 -> (3 << 5 | 9) * 0.0625 = 6.5625 °C.
    EXPECT_DOUBLE_EQ(temperature_c(0x48, 0x03), 6.5625);
    EXPECT_DOUBLE_EQ(temperature_c(0x48, 0x83), -6.5625);
    for (double c : {0.0, 31.25, 85.0, -40.0}) {
        uint8_t lo = 0, hi = 0;
        store_temperature(c, lo, hi);
        EXPECT_DOUBLE_EQ(temperature_c(lo, hi), c);
    }
}

TEST(Rs16Msop, RejectsBadPackets) {
    std::array<uint8_t, kPacketBytes> w{};
    encode_msop(build_msop(MsopBuildInput{}), w);
    MsopRaw raw;
    ASSERT_EQ(decode_msop(w, raw), DecodeStatus::kOk);
    EXPECT_EQ(decode_msop(std::span<const uint8_t>(w).first(1247), raw), DecodeStatus::kBadSize);
    auto bad = w;
    bad[3] ^= 1;
    EXPECT_EQ(decode_msop(bad, raw), DecodeStatus::kBadMagic);
    bad = w;
    bad[1247] = 0xFE;
    EXPECT_EQ(decode_msop(bad, raw), DecodeStatus::kBadTail);
    bad = w;
    bad[42 + 100 * 7 + 1] = 0xEF;
    EXPECT_EQ(decode_msop(bad, raw), DecodeStatus::kBadBlockFlag);
    bad = w;
    bad[42 + 100 * 3 + 2] = 0x8C;  // 0x8CA0 = 36000
    bad[42 + 100 * 3 + 3] = 0xA0;
    EXPECT_EQ(decode_msop(bad, raw), DecodeStatus::kBadAzimuth);
}

TEST(Rs16Msop, AzimuthThatDoesNotFollowItsBlockIsRefused) {
    // Through the wrap at 1200 rpm (80 a block), and a dual-return packet (pairs of equal
    // azimuths): whole. A damaged high azimuth byte in any block, or a block whose azimuth goes
    // back from the one before (what would split a scan): refused. A low byte moving a block by
    // less than its step leaves the order and is not caught (its points turn by < 3°).
    for (const auto& [mode, step] :
         {std::pair{ReturnMode::kStrongest, 80.0}, std::pair{ReturnMode::kDual, 40.0}}) {
        MsopBuildInput in;
        in.mode = mode;
        in.start_azimuth_cdeg = 35700.0;
        in.block_step_cdeg = step;
        std::array<uint8_t, kPacketBytes> w{};
        encode_msop(build_msop(in), w);
        MsopRaw raw;
        ASSERT_EQ(decode_msop(w, raw), DecodeStatus::kOk);
        for (std::size_t blk = 0; blk < kBlocks; ++blk) {
            auto bad = w;
            bad[42 + 100 * blk + 2] ^= 0x40;
            EXPECT_EQ(decode_msop(bad, raw), DecodeStatus::kBadAzimuth) << "block " << blk;
            if (blk == 0) continue;
            bad = w;
            const std::size_t at = 42 + 100 * blk + 2, before = at - 100;
            const unsigned back = (256U * bad[before] + bad[before + 1] + 35999U) % 36000U;
            bad[at] = static_cast<uint8_t>(back >> 8);
            bad[at + 1] = static_cast<uint8_t>(back & 0xFF);
            EXPECT_EQ(decode_msop(bad, raw), DecodeStatus::kBadAzimuth) << "block " << blk;
        }
    }
}

TEST(Rs16Msop, InvalidHeaderTimeStillDecodes) {
    MsopRaw raw = build_msop(MsopBuildInput{});
    raw.header_time.month = 13;
    MsopPoints pts;
    convert_msop(raw, SensorModel{}, pts);
    EXPECT_FALSE(pts.header_utc_ns.has_value());
}

}  // namespace
}  // namespace tumble::rs16
