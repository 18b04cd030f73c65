// VN-100 binary packets (docs/protocols/vn100.md §2.3, §2.4): CRC vectors, the manual's example
// packet, the size table, header rejection, encoder/decoder round trips and the real field capture.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "vn100/crc16.hpp"
#include "vn100/vn_binary.hpp"

namespace tumble::vn100 {
namespace {

std::vector<uint8_t> read_data(const std::string& rel) {
    std::ifstream f(std::string(TUMBLE_TEST_DATA) + "/" + rel, std::ios::binary);
    EXPECT_TRUE(f) << rel;
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// The manual's YPR example (docs/protocols/vn100.md §2.4).
const std::vector<uint8_t> kManualYpr = {0xFA,
                                         0x01,
                                         0x08,
                                         0x00,
                                         0x93,
                                         0x50,
                                         0x2E,
                                         0x42,
                                         0x83,
                                         0x3E,
                                         0xF1,
                                         0x3F,
                                         0x48,
                                         0xB5,
                                         0x04,
                                         0xBB,
                                         0x92,
                                         0x88};

std::span<const uint8_t> str_bytes(const char* s) {
    return {reinterpret_cast<const uint8_t*>(s), std::strlen(s)};
}

TEST(Vn100Crc, CheckValues) {
    EXPECT_EQ(crc16(str_bytes("123456789")), 0x31C3);  // CRC-16/XMODEM check value
    EXPECT_EQ(crc16({}), 0x0000);
    // Piecewise continuation equals one pass.
    const auto all = str_bytes("123456789");
    EXPECT_EQ(crc16(all.subspan(4), crc16(all.first(4))), 0x31C3);
    EXPECT_EQ(xor8(str_bytes("VNRRG,5")), 0x46);  // docs/protocols/vn100.md §2.2 "$VNRRG,5*46"
}

TEST(Vn100Crc, ManualPacket) {
    const std::span<const uint8_t> p(kManualYpr);
    EXPECT_EQ(crc16(p.subspan(1, p.size() - 3)), 0x9288);
    EXPECT_EQ(crc16(p.subspan(1)), 0x0000);  // over group..CRC: zero for a valid packet
}

TEST(Vn100Binary, ManualPacketDecodes) {
    Packet p;
    ASSERT_EQ(decode_packet(kManualYpr, p), DecodeStatus::kOk);
    EXPECT_EQ(p.sel.groups, 0x01);
    EXPECT_EQ(p.sel.fields[kCommon], common::kYawPitchRoll);
    // Exact float32 values of the little-endian words 0x422E5093, 0x3FF13E83, 0xBB04B548.
    EXPECT_EQ(std::bit_cast<uint32_t>(p.common.yaw_pitch_roll_deg[0]), 0x422E5093u);
    EXPECT_EQ(std::bit_cast<uint32_t>(p.common.yaw_pitch_roll_deg[1]), 0x3FF13E83u);
    EXPECT_EQ(std::bit_cast<uint32_t>(p.common.yaw_pitch_roll_deg[2]), 0xBB04B548u);
    EXPECT_NEAR(p.common.yaw_pitch_roll_deg[0], 43.5787, 1e-4);
    uint8_t out[64];
    ASSERT_EQ(encode_packet(p, out), kManualYpr.size());
    EXPECT_TRUE(std::equal(kManualYpr.begin(), kManualYpr.end(), out));
}

TEST(Vn100Binary, SizeTableSpotChecks) {
    // docs/protocols/vn100.md §2.3 table.
    EXPECT_EQ(field_size(kCommon, 0), 8u);     // TimeStartup
    EXPECT_EQ(field_size(kCommon, 9), 24u);    // Imu
    EXPECT_EQ(field_size(kCommon, 10), 20u);   // MagPres
    EXPECT_EQ(field_size(kCommon, 11), 28u);   // DeltaTheta
    EXPECT_EQ(field_size(kCommon, 13), 4u);    // SyncInCnt
    EXPECT_EQ(field_size(kImu, 6), 16u);       // DeltaTheta
    EXPECT_EQ(field_size(kImu, 11), 2u);       // SensSat
    EXPECT_EQ(field_size(kImu, 12), 40u);      // Raw
    EXPECT_EQ(field_size(kAttitude, 3), 36u);  // DCM
    EXPECT_EQ(field_size(kAttitude, 9), 0u);   // not on a VN-100
    EXPECT_EQ(field_size(kCommon, 15), 0u);
    // The capture's header FA 14 3E 00 3A 00 gives 124 bytes (docs/protocols/vn100.md §2.3).
    Selection s;
    s.add(kImu, 0x003E);
    s.add(kAttitude, 0x003A);
    EXPECT_EQ(packet_size(s), 124u);
}

TEST(Vn100Binary, HeaderRejections) {
    Header h;
    const auto parse = [&](std::vector<uint8_t> b) { return parse_header(b, 600, h); };
    EXPECT_EQ(parse({}), HeaderStatus::kNeedMore);
    EXPECT_EQ(parse({0xFA}), HeaderStatus::kNeedMore);
    EXPECT_EQ(parse({0xFA, 0x14, 0x3E, 0x00}), HeaderStatus::kNeedMore);
    EXPECT_EQ(parse({0x24, 0x14}), HeaderStatus::kBadSync);
    EXPECT_EQ(parse({0xFA, 0x00}), HeaderStatus::kNoGroups);
    EXPECT_EQ(parse({0xFA, 0x01, 0x00, 0x00}), HeaderStatus::kNoGroups);  // empty field word
    EXPECT_EQ(parse({0xFA, 0x81, 0x01, 0x00}), HeaderStatus::kExtension);
    EXPECT_EQ(parse({0xFA, 0x01, 0x01, 0x80}), HeaderStatus::kExtension);
    EXPECT_EQ(parse({0xFA, 0x10, 0x00, 0x02}), HeaderStatus::kUnknownField);  // attitude bit 9
    // Common + IMU + INS, every known field: 2 + 6 + 198 + 152 + 262 + 2 = 622 > 600.
    EXPECT_EQ(parse({0xFA, 0x25, 0xFF, 0x7F, 0xFF, 0x1F, 0xFF, 0x1F}), HeaderStatus::kTooLong);
    EXPECT_EQ(
        parse_header(std::vector<uint8_t>{0xFA, 0x25, 0xFF, 0x7F, 0xFF, 0x1F, 0xFF, 0x1F}, 622, h),
        HeaderStatus::kOk);
    EXPECT_EQ(h.packet_bytes, 622u);
    EXPECT_EQ(parse({0xFA, 0x14, 0x3E, 0x00, 0x3A, 0x00}), HeaderStatus::kOk);
    EXPECT_EQ(h.header_bytes, 6u);
    EXPECT_EQ(h.payload_bytes, 116u);
}

// A CRC-valid packet of another product (Time group) frames but does not decode.
TEST(Vn100Binary, OtherGroupsAreUnsupported) {
    std::vector<uint8_t> b = {0xFA, 0x02, 0x01, 0x00, 1, 2, 3, 4, 5, 6, 7, 8};
    const uint16_t crc = crc16(std::span<const uint8_t>(b).subspan(1));
    b.push_back(static_cast<uint8_t>(crc >> 8));
    b.push_back(static_cast<uint8_t>(crc));
    Packet p;
    EXPECT_EQ(decode_packet(b, p), DecodeStatus::kUnsupported);
    b.back() ^= 1;
    EXPECT_EQ(decode_packet(b, p), DecodeStatus::kBadCrc);
    EXPECT_EQ(decode_packet(std::span<const uint8_t>(b).first(10), p), DecodeStatus::kTruncated);
    std::vector<uint8_t> longer = kManualYpr;
    longer.push_back(0);
    EXPECT_EQ(decode_packet(longer, p), DecodeStatus::kBadHeader);
    longer[0] = 0xFB;
    EXPECT_EQ(decode_packet(longer, p), DecodeStatus::kBadSync);
}

// Fill every selected value with random bits (finite floats, so == compares them).
void randomise(Packet& p, std::mt19937& rng) {
    std::uniform_real_distribution<float> f(-1000.f, 1000.f);
    for (const auto& part : field_parts()) {
        void* v = part.at(p);
        for (size_t i = 0; i < part.count; ++i) {
            switch (part.kind) {
                case PartKind::kU8:
                    static_cast<uint8_t*>(v)[i] = static_cast<uint8_t>(rng());
                    break;
                case PartKind::kU16:
                    static_cast<uint16_t*>(v)[i] = static_cast<uint16_t>(rng());
                    break;
                case PartKind::kU32:
                    static_cast<uint32_t*>(v)[i] = static_cast<uint32_t>(rng());
                    break;
                case PartKind::kU64:
                    static_cast<uint64_t*>(v)[i] = (uint64_t{rng()} << 32) | rng();
                    break;
                case PartKind::kF32: static_cast<float*>(v)[i] = f(rng); break;
            }
        }
    }
}

// Values of unselected fields must come back zero; clear them before comparing.
Packet only_selected(const Packet& in) {
    Packet out;
    out.sel = in.sel;
    for (const auto& part : field_parts()) {
        if (!in.sel.has(part.group, part.field)) continue;
        std::memcpy(part.at(out), part.at(const_cast<Packet&>(in)), part_bytes(part));
    }
    return out;
}

void expect_round_trip(const Packet& p) {
    uint8_t buf[kDefaultMaxPacketBytes];
    const size_t n = encode_packet(p, buf);
    ASSERT_GT(n, 0u);
    ASSERT_EQ(n, packet_size(p.sel));
    Packet q;
    ASSERT_EQ(decode_packet({buf, n}, q), DecodeStatus::kOk);
    EXPECT_EQ(q, only_selected(p));
}

TEST(Vn100Binary, RoundTripEveryFieldAlone) {
    std::mt19937 rng(20240601);
    int fields = 0;
    for (int g = 0; g < kNumGroups; ++g) {
        for (int b = 0; b < 16; ++b) {
            const uint16_t f = static_cast<uint16_t>(1u << b);
            if (!(kVn100Fields[static_cast<size_t>(g)] & f)) continue;
            Packet p;
            p.sel.add(g, f);
            randomise(p, rng);
            SCOPED_TRACE("group " + std::to_string(g + 1) + " bit " + std::to_string(b));
            expect_round_trip(p);
            ++fields;
        }
    }
    EXPECT_EQ(fields, 11 + 13 + 9);  // every VN-100 field of groups 1, 3, 5
}

TEST(Vn100Binary, RoundTripAllFieldsAndRandomSelections) {
    std::mt19937 rng(7);
    Packet all;
    for (int g = 0; g < kNumGroups; ++g)
        if (const uint16_t f = kVn100Fields[static_cast<size_t>(g)]) all.sel.add(g, f);
    randomise(all, rng);
    EXPECT_EQ(packet_size(all.sel), 2u + 6 + 146 + 152 + 126 + 2);
    expect_round_trip(all);
    for (int k = 0; k < 300; ++k) {
        Packet p;
        for (int g : {int{kCommon}, int{kImu}, int{kAttitude}}) {
            const auto f = static_cast<uint16_t>(rng() & kVn100Fields[static_cast<size_t>(g)]);
            if (f) p.sel.add(g, f);
        }
        if (!p.sel.groups) continue;
        randomise(p, rng);
        expect_round_trip(p);
    }
}

TEST(Vn100Binary, EncoderRefusesWhatItCannotSend) {
    uint8_t buf[600];
    Packet p;
    EXPECT_EQ(encode_packet(p, buf), 0u);  // nothing selected
    p.sel.add(kTime, 1);
    EXPECT_EQ(encode_packet(p, buf), 0u);  // not a VN-100 group
    p = Packet{};
    p.sel.add(kImu, imu::kRaw);
    EXPECT_EQ(encode_packet(p, std::span<uint8_t>(buf, 10)), 0u);  // does not fit
}

TEST(Vn100Binary, NanPayloadSurvivesBitExact) {
    Packet p;
    p.sel.add(kImu, imu::kAccel);
    p.imu.accel_mps2[1] = std::bit_cast<float>(0x7FC01234u);
    uint8_t buf[64], buf2[64];
    const size_t n = encode_packet(p, buf);
    Packet q;
    ASSERT_EQ(decode_packet({buf, n}, q), DecodeStatus::kOk);
    EXPECT_EQ(std::bit_cast<uint32_t>(q.imu.accel_mps2[1]), 0x7FC01234u);
    ASSERT_EQ(encode_packet(q, buf2), n);
    EXPECT_EQ(std::memcmp(buf, buf2, n), 0);
}

TEST(Vn100Binary, SensSatAndVpeStatusBits) {
    // Gyro Y (bit 7), accel Z (bit 5), mag X (bit 0), pressure (bit 9).
    const SensSat s =
        decode_sens_sat(static_cast<uint16_t>((1u << 7) | (1u << 5) | 1u | (1u << 9)));
    EXPECT_FALSE(s.gyro[0]);
    EXPECT_TRUE(s.gyro[1]);
    EXPECT_FALSE(s.gyro[2]);
    EXPECT_FALSE(s.accel[0]);
    EXPECT_FALSE(s.accel[1]);
    EXPECT_TRUE(s.accel[2]);
    EXPECT_TRUE(s.mag[0]);
    EXPECT_TRUE(s.pressure);
    // AttitudeQuality 2, GyroSaturation, MagDisturbance 3, AccDisturbance 1, KnownAccel.
    const VpeStatus v = decode_vpe_status(
        static_cast<uint16_t>(2u | (1u << 2) | (3u << 4) | (1u << 7) | (1u << 12)));
    EXPECT_EQ(v.attitude_quality, 2);
    EXPECT_TRUE(v.gyro_saturation);
    EXPECT_FALSE(v.gyro_saturation_recovery);
    EXPECT_EQ(v.mag_disturbance, 3);
    EXPECT_FALSE(v.mag_saturation);
    EXPECT_EQ(v.acc_disturbance, 1);
    EXPECT_FALSE(v.acc_saturation);
    EXPECT_FALSE(v.known_mag_disturbance);
    EXPECT_TRUE(v.known_accel_disturbance);
}

// The rig's packet ($VNWRG,75,1,8,05,0021,0E0C, docs/protocols/vn100.md §2.2): the sample takes the
// IMU group's rate and accel over the common ones and splits SensSat per axis.
TEST(Vn100Binary, SamplePrefersImuGroup) {
    Packet p;
    p.sel.add(kCommon, common::kTimeStartup | common::kAngularRate);
    p.sel.add(kImu, 0x0E0C);
    p.common.time_startup_ns = 123456789012ull;
    p.common.angular_rate_radps[0] = 1.f;
    p.imu.angular_rate_radps[0] = 2.f;
    p.imu.angular_rate_radps[2] = -35.f;
    p.imu.accel_mps2[2] = -9.81f;
    p.imu.sens_sat = static_cast<uint16_t>((1u << 8) | (1u << 3));  // gyro Z, accel X
    uint8_t buf[128];
    const size_t n = encode_packet(p, buf);
    Packet q;
    ASSERT_EQ(decode_packet({buf, n}, q), DecodeStatus::kOk);
    const ImuSample s = to_sample(q);
    EXPECT_TRUE(s.has_angular_rate && s.has_accel && s.has_time_startup && s.has_sens_sat);
    EXPECT_EQ(s.angular_rate_radps[0], 2.f);
    EXPECT_EQ(s.angular_rate_radps[2], -35.f);
    EXPECT_EQ(s.accel_mps2[2], -9.81f);
    EXPECT_EQ(s.time_startup_ns, 123456789012ull);
    EXPECT_EQ(s.gyro_sat[0], false);
    EXPECT_EQ(s.gyro_sat[2], true);
    EXPECT_EQ(s.accel_sat[0], true);
    EXPECT_EQ(s.accel_sat[1], false);

    // Common-only packet: the common rate, no SensSat.
    Packet c;
    c.sel.add(kCommon, common::kAngularRate);
    c.common.angular_rate_radps[1] = 0.5f;
    const ImuSample sc = to_sample(c);
    EXPECT_TRUE(sc.has_angular_rate);
    EXPECT_FALSE(sc.has_accel || sc.has_sens_sat || sc.has_time_startup);
    EXPECT_EQ(sc.angular_rate_radps[1], 0.5f);
}

double norm3(const float* v) {
    const auto x = static_cast<double>(v[0]), y = static_cast<double>(v[1]),
               z = static_cast<double>(v[2]);
    return std::sqrt(x * x + y * y + z * z);
}

// The real packets (docs/protocols/vn100.md §3.3): every one decodes, re-encodes to the same bytes,
// and the values are physical for a logger lying still indoors.
TEST(Vn100Binary, RealCapturePhysicalSanity) {
    const auto d = read_data("imu/vn100-field-log/F00294_vn100_packets_only.bin");
    ASSERT_EQ(d.size(), 99u * 124u);
    for (size_t off = 0; off < d.size(); off += 124) {
        const std::span<const uint8_t> pk(d.data() + off, 124);
        Packet p;
        ASSERT_EQ(decode_packet(pk, p), DecodeStatus::kOk) << off;
        uint8_t buf[124];
        ASSERT_EQ(encode_packet(p, buf), 124u);
        EXPECT_EQ(std::memcmp(buf, pk.data(), 124), 0) << off;

        const double g = norm3(p.imu.uncomp_accel_mps2);
        // Static logger: |a| within 0.1 m/s² of standard gravity (observed 9.74..9.77).
        EXPECT_NEAR(g, 9.80665, 0.1) << off;
        // Indoors at about 19.6 °C and 102.1 kPa (docs/protocols/vn100.md §3.3); observed spread <
        // 0.3 °C and 0.04 kPa.
        EXPECT_NEAR(p.imu.temp_degc, 19.6, 0.5) << off;
        EXPECT_NEAR(p.imu.pres_kpa, 102.1, 0.1) << off;
        // The DCM is a rotation: unit rows (float32 rounding, 1e-5).
        for (int r = 0; r < 3; ++r) {
            EXPECT_NEAR(norm3(p.attitude.dcm + 3 * r), 1.0, 1e-5) << off;
        }
        // NED acceleration of a still body: about -g on the down axis.
        EXPECT_NEAR(p.attitude.accel_ned_mps2[2], -9.8, 0.15) << off;
        EXPECT_EQ(p.imu.imu_status, 0);  // not selected: stays zero
    }
}

}  // namespace
}  // namespace tumble::vn100
