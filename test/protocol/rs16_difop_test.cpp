// DIFOP and UCWP (docs/protocols/rs16.md §3, §1.3, §4): field round trips, the calibration-angle
// rules, the TOP_FRM resolution rule, and a UCWP that keeps the DIFOP's network bytes.
#include <gtest/gtest.h>

#include <array>

#include "rs16/difop.hpp"
#include "rs16/points.hpp"
#include "rs16/ucwp.hpp"
#include "util/bytes.hpp"

namespace tumble::rs16 {
namespace {

// The spec's sample-unit table (rs_lidar_16/angle.csv), by laser id.
constexpr std::array<double, 16> kSampleDeg = {-14.9994,
                                               -12.9766,
                                               -10.9894,
                                               -8.9750,
                                               -6.9734,
                                               -4.9900,
                                               -2.9946,
                                               -0.9918,
                                               14.9860,
                                               12.9630,
                                               10.9756,
                                               8.9960,
                                               6.9945,
                                               5.0113,
                                               2.9803,
                                               1.0133};

Difop sample_difop() {
    Difop d;
    d.mot_spd_rpm = 1200;
    EthConfig e;
    e.lidar_ip = {192, 168, 1, 105};
    e.dest_ip = {192, 168, 1, 102};
    e.mac = {0x40, 0x2C, 0x76, 0x08, 0x4A, 0xCC};
    e.ports = {6688, 6688, 8899, 8899};
    d.eth_raw = build_eth(e);
    d.fov_start_cdeg = 24000;
    d.fov_end_cdeg = 8000;
    d.motor_phase_deg = 123;
    d.top_frm = {0x06, 0x23, 0x06, 0x06, 0xA0};  // T6R23V6_T6_A (MAN B.5)
    d.bot_frm = {0x08, 0x02, 0x09, 0x01, 0xF0};
    d.serial = {0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC};
    d.return_mode_byte = 0x00;
    d.utc_time = *utc_ns_to_ymd(1709294400LL * 1000000000LL);
    d.cur_rpm = 1199;
    d.vert_angle_raw = vert_angles_to_raw(kSampleDeg);
    return d;
}

std::array<uint8_t, kPacketBytes> wire(const Difop& d) {
    std::array<uint8_t, kPacketBytes> w{};
    encode_difop(d, w);
    return w;
}

TEST(Rs16Difop, RoundTripAndOffsets) {
    const Difop d = sample_difop();
    const auto w = wire(d);
    // Offsets straight from the §4.1 table.
    EXPECT_EQ(load_be16(&w[8]), 1200);
    EXPECT_EQ(w[10], 192);
    EXPECT_EQ(w[13], 105);               // C0 A8 01 69
    EXPECT_EQ(load_be16(&w[24]), 6688);  // 1A 20
    EXPECT_EQ(w[24], 0x1A);
    EXPECT_EQ(load_be16(&w[28]), 8899);  // 22 C3
    EXPECT_EQ(w[32], 0x5D);              // 5D C0 1F 40 (MAN B.3)
    EXPECT_EQ(w[33], 0xC0);
    EXPECT_EQ(w[34], 0x1F);
    EXPECT_EQ(w[35], 0x40);
    EXPECT_EQ(w[300], 0x00);
    EXPECT_EQ(load_be16(&w[373]), 1199);
    EXPECT_EQ(load_be24(&w[1165]), 149994u);
    EXPECT_EQ(w[1246], 0x0F);
    EXPECT_EQ(w[1247], 0xF0);
    Difop back;
    ASSERT_EQ(decode_difop(w, back), DecodeStatus::kOk);
    EXPECT_EQ(wire(back), w);
    const EthConfig e = eth(back);
    EXPECT_EQ(e.lidar_ip, (std::array<uint8_t, 4>{192, 168, 1, 105}));
    EXPECT_EQ(e.ports[2], 8899);
    EXPECT_EQ(back.serial, d.serial);
    EXPECT_EQ(return_mode(back), ReturnMode::kDual);
}

TEST(Rs16Difop, RejectsBadPackets) {
    auto w = wire(sample_difop());
    Difop d;
    w[1247] = 0xF1;
    EXPECT_EQ(decode_difop(w, d), DecodeStatus::kBadTail);
    w[1247] = 0xF0;
    w[0] = 0xA4;
    EXPECT_EQ(decode_difop(w, d), DecodeStatus::kBadMagic);
    EXPECT_EQ(decode_difop(std::span<const uint8_t>(w).first(100), d), DecodeStatus::kBadSize);
}

TEST(Rs16Difop, FlashedAnglesAreUsedWithImpliedSign) {
    Difop back;
    ASSERT_EQ(decode_difop(wire(sample_difop()), back), DecodeStatus::kOk);
    ASSERT_TRUE(vertical_angles_flashed(back));
    const VerticalAngles v = vertical_angles(back);
    EXPECT_TRUE(v.calibrated);
    for (size_t i = 0; i < 16; ++i) EXPECT_NEAR(v.elevation_deg[i], kSampleDeg[i], 1e-12);
    // The sample table keeps the nominal ring order.
    for (uint8_t id = 0; id < 16; ++id) EXPECT_EQ(v.ring[id], id < 8 ? id : 23 - id);
    // MAN B.7: 00 27 10 = 10000 = 1.0000° (positive for an upward id).
    auto w = wire(back);
    w[1165 + 3 * 15] = 0x00;
    w[1165 + 3 * 15 + 1] = 0x27;
    w[1165 + 3 * 15 + 2] = 0x10;
    ASSERT_EQ(decode_difop(w, back), DecodeStatus::kOk);
    EXPECT_DOUBLE_EQ(vertical_angles(back).elevation_deg[15], 1.0);
}

TEST(Rs16Difop, NeverFlashedFallsBackToNominal) {
    const auto nominal = nominal_vertical_angles();
    for (uint32_t fill : {0x000000u, 0xFFFFFFu, 0x00FF00u}) {
        Difop d = sample_difop();
        d.vert_angle_raw[0] = fill;
        d.vert_angle_raw[1] = (fill & 0xFF) << 16;  // byte 1168 also 0x00 or 0xFF
        Difop back;
        ASSERT_EQ(decode_difop(wire(d), back), DecodeStatus::kOk);
        EXPECT_FALSE(vertical_angles_flashed(back)) << fill;
        const VerticalAngles v = vertical_angles(back);
        EXPECT_FALSE(v.calibrated);
        EXPECT_EQ(v.elevation_deg, nominal.elevation_deg);
    }
    Difop all_ff = sample_difop();
    all_ff.vert_angle_raw.fill(0xFFFFFF);
    EXPECT_FALSE(vertical_angles_flashed(all_ff));
    // One byte of 1165..1168 that is neither 00 nor FF is enough to count as flashed.
    Difop d = sample_difop();
    d.vert_angle_raw[0] = 0x000001;
    EXPECT_TRUE(vertical_angles_flashed(d));
}

TEST(Rs16Difop, TopFrmResolutionRule) {
    struct Case {
        std::array<uint8_t, 3> b41_43;
        double res_m;
    };
    const Case cases[] = {{{0x00, 0x00, 0x00}, 0.01},
                          {{0xFF, 0xFF, 0xFF}, 0.01},
                          {{0x55, 0xAA, 0x5A}, 0.01},
                          {{0xE9, 0x01, 0x00}, 0.01},
                          {{0x23, 0x06, 0x06}, 0.005},
                          {{0xE9, 0x01, 0x01}, 0.005},
                          {{0x00, 0x00, 0x01}, 0.005}};
    for (const auto& c : cases) {
        Difop d = sample_difop();
        d.top_frm = {0x99, c.b41_43[0], c.b41_43[1], c.b41_43[2], 0x77};  // 40 and 44 ignored
        Difop back;
        ASSERT_EQ(decode_difop(wire(d), back), DecodeStatus::kOk);
        EXPECT_DOUBLE_EQ(range_resolution_m(back), c.res_m)
            << int{c.b41_43[0]} << " " << int{c.b41_43[1]} << " " << int{c.b41_43[2]};
        EXPECT_DOUBLE_EQ(make_sensor_model({}, &back).range_resolution_m, c.res_m);
    }
}

TEST(Rs16Difop, RpmZeroIsSixHundredAndReturnModeGate) {
    Difop d = sample_difop();
    d.mot_spd_rpm = 0;
    EXPECT_DOUBLE_EQ(difop_rpm(d), 600.0);
    EXPECT_DOUBLE_EQ(make_sensor_model({}, &d).rpm, 600.0);
    d.return_mode_byte = 2;
    EXPECT_EQ(return_mode(d), ReturnMode::kLast);
    d.return_mode_byte = 0;
    EXPECT_EQ(return_mode(d), ReturnMode::kDual);
    d.bot_frm = {0x08, 0x02, 0x08, 0, 0};  // below 08.02.09: byte 300 not trusted (ROS)
    EXPECT_EQ(return_mode(d), ReturnMode::kStrongest);
    DecodeParams p;
    p.return_mode = ReturnMode::kDual;
    EXPECT_EQ(make_sensor_model(p, &d).mode, ReturnMode::kDual);
}

TEST(Rs16Ucwp, KeepsDifopNetworkBytesExactly) {
    Difop back;
    ASSERT_EQ(decode_difop(wire(sample_difop()), back), DecodeStatus::kOk);
    const auto dw = wire(back);
    const int64_t t_ns = 1709294400LL * 1000000000LL + 123456000;
    const auto u = ucwp_from_difop(back, 600, t_ns);
    ASSERT_TRUE(u.has_value());
    std::array<uint8_t, kPacketBytes> w{};
    encode_ucwp(*u, w);
    EXPECT_TRUE(std::equal(kUcwpMagic.begin(), kUcwpMagic.end(), w.begin()));
    EXPECT_EQ(load_be16(&w[8]), 600);  // 02 58
    // ETH (22 bytes) and FOV (4) byte for byte from the DIFOP, phase too.
    EXPECT_TRUE(std::equal(dw.begin() + 10, dw.begin() + 36, w.begin() + 10));
    EXPECT_EQ(load_be16(&w[46]), load_be16(&dw[38]));
    EXPECT_EQ(load_be16(&w[46]), 123);
    EXPECT_EQ(*ymd_to_utc_ns(load_ymd(&w[36])), t_ns);
    for (size_t i = 48; i < kPacketBytes; ++i) ASSERT_EQ(w[i], 0) << i;
    Ucwp again;
    ASSERT_EQ(decode_ucwp(w, again), DecodeStatus::kOk);
    EXPECT_EQ(again.rpm, 600);
    EXPECT_EQ(again.eth_raw, back.eth_raw);
    EXPECT_EQ(again.fov_start_cdeg, 24000);
    ASSERT_TRUE(again.time.has_value());
    EXPECT_EQ(*ymd_to_utc_ns(*again.time), t_ns);
}

TEST(Rs16Ucwp, OnlyLegalRpmAndOptionalTime) {
    const Difop d = sample_difop();
    for (int rpm : {300, 600, 1200})
        EXPECT_TRUE(ucwp_from_difop(d, static_cast<uint16_t>(rpm)).has_value());
    for (int rpm : {0, 299, 900, 1201, 3600})
        EXPECT_FALSE(ucwp_from_difop(d, static_cast<uint16_t>(rpm)).has_value());
    EXPECT_FALSE(ucwp_from_difop(d, 600, int64_t{0}).has_value());  // 1970 is not encodable
    const auto u = ucwp_from_difop(d, 300);
    std::array<uint8_t, kPacketBytes> w{};
    encode_ucwp(*u, w);
    for (size_t i = 36; i < 46; ++i) EXPECT_EQ(w[i], 0);
    Ucwp back;
    ASSERT_EQ(decode_ucwp(w, back), DecodeStatus::kOk);
    EXPECT_FALSE(back.time.has_value());
    w[1] = 0x01;
    EXPECT_EQ(decode_ucwp(w, back), DecodeStatus::kBadMagic);
}

}  // namespace
}  // namespace tumble::rs16
