// Xbus encoders against the verified frames of docs/protocols/xbus.md §1.2 (byte-exact), and
// encoder → framer → decoder round trips for every message type, data id and precision (fixed
// seeds).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::xbus {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes hex(const std::string& s) {
    Bytes b;
    for (size_t i = 0; i < s.size();) {
        if (s[i] == ' ') {
            ++i;
            continue;
        }
        b.push_back(static_cast<uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
        i += 2;
    }
    return b;
}

template <typename F>
Bytes make(F&& encode) {
    std::array<uint8_t, 4096> buf{};
    const size_t n = encode(std::span<uint8_t>(buf));
    return Bytes(buf.begin(), buf.begin() + static_cast<long>(n));
}

// The single frame in `bytes`, through the real lexer.
struct Parsed {
    Bytes payload;
    uint8_t mid = 0, bid = 0;
};
Parsed parse_one(const Bytes& bytes) {
    Framer f;
    FrameView v;
    f.feed(bytes);
    Parsed p;
    EXPECT_TRUE(f.next(v));
    p.payload.assign(v.payload.begin(), v.payload.end());
    p.mid = v.mid;
    p.bid = v.bid;
    FrameView extra;
    EXPECT_FALSE(f.next(extra));
    EXPECT_EQ(f.counters().resync_bytes, 0u);
    return p;
}

TEST(XbusMessages, VerifiedFramesByteExact) {
    EXPECT_EQ(make(encode_go_to_config), hex("FA FF 30 00 D1"));
    EXPECT_EQ(make(encode_go_to_config_ack), hex("FA FF 31 00 D0"));
    EXPECT_EQ(make(encode_go_to_measurement), hex("FA FF 10 00 F1"));
    EXPECT_EQ(make(encode_reset), hex("FA FF 40 00 C1"));
    EXPECT_EQ(make(encode_wake_up_ack), hex("FA FF 3F 00 C2"));
    EXPECT_EQ(make(encode_req_did), hex("FA FF 00 00 01"));
    EXPECT_EQ(make(encode_req_baudrate), hex("FA FF 18 00 E9"));
    EXPECT_EQ(make([](auto o) { return encode_set_baudrate(115200, o); }),
              hex("FA FF 18 01 02 E6"));
    EXPECT_EQ(make([](auto o) { return encode_set_baudrate(921600, o); }),
              hex("FA FF 18 01 80 68"));
    EXPECT_EQ(make(encode_set_baudrate_ack), hex("FA FF 19 00 E8"));
    EXPECT_EQ(make([](auto o) { return encode_frame(mid::kRestoreFactoryDef, {}, o); }),
              hex("FA FF 0E 00 F3"));
}

TEST(XbusMessages, VerifiedSetOutputConfigurationFrames) {
    OutputConfiguration a;  // MTi-300 style, 100 Hz ([XSP] yaml)
    for (auto [id, hz] : {std::pair{0x1020, 0xFFFF},
                          {0x1060, 0xFFFF},
                          {0x1010, 0xFFFF},
                          {0x2010, 100},
                          {0x4020, 100},
                          {0x8020, 100},
                          {0xC020, 100},
                          {0x0810, 100},
                          {0xE020, 0xFFFF}})
        ASSERT_TRUE(a.add(static_cast<uint16_t>(id), static_cast<uint16_t>(hz)));
    EXPECT_EQ(make([&](auto o) { return encode_set_output_configuration(a, o); }),
              hex("FA FF C0 24 10 20 FF FF 10 60 FF FF 10 10 FF FF 20 10 00 64 40 20 00 64 80 "
                  "20 00 64 C0 20 00 64 08 10 00 64 E0 20 FF FF 49"));
    OutputConfiguration b;  // the rig's 400 Hz worked example
    for (auto [id, hz] : {std::pair{0x1020, 0xFFFF},
                          {0x1060, 0xFFFF},
                          {0xE020, 0xFFFF},
                          {0x8020, 400},
                          {0x4020, 400},
                          {0x8030, 400},
                          {0x4010, 400},
                          {0x2010, 100}})
        ASSERT_TRUE(b.add(static_cast<uint16_t>(id), static_cast<uint16_t>(hz)));
    const Bytes fb = make([&](auto o) { return encode_set_output_configuration(b, o); });
    EXPECT_EQ(fb,
              hex("FA FF C0 20 10 20 FF FF 10 60 FF FF E0 20 FF FF 80 20 01 90 40 20 01 90 "
                  "80 30 01 90 40 10 01 90 20 10 00 64 AF"));
    // And back.
    const Parsed p = parse_one(fb);
    EXPECT_EQ(message_name(p.mid, p.payload.size()), "SetOutputConfiguration");
    OutputConfiguration back;
    ASSERT_TRUE(decode_output_configuration(p.payload, back));
    ASSERT_EQ(back.count, b.count);
    for (size_t i = 0; i < b.count; ++i) EXPECT_EQ(back.entries[i], b.entries[i]);
}

TEST(XbusMessages, EmptyMessagesRoundTripWithTheirNames) {
    struct E {
        size_t (*enc)(std::span<uint8_t>);
        uint8_t mid;
        const char* name;
    };
    const E all[] = {
        {encode_go_to_config, 0x30, "GoToConfig"},
        {encode_go_to_config_ack, 0x31, "GoToConfigAck"},
        {encode_go_to_measurement, 0x10, "GoToMeasurement"},
        {encode_go_to_measurement_ack, 0x11, "GoToMeasurementAck"},
        {encode_reset, 0x40, "Reset"},
        {encode_reset_ack, 0x41, "ResetAck"},
        {encode_wake_up, 0x3E, "WakeUp"},
        {encode_wake_up_ack, 0x3F, "WakeUpAck"},
        {encode_req_did, 0x00, "ReqDID"},
        {encode_req_baudrate, 0x18, "ReqBaudrate"},
        {encode_set_baudrate_ack, 0x19, "SetBaudrateAck"},
        {encode_req_output_configuration, 0xC0, "ReqOutputConfiguration"},
    };
    for (const E& e : all) {
        const Bytes f = make(e.enc);
        ASSERT_EQ(f.size(), 5u) << e.name;
        const Parsed p = parse_one(f);
        EXPECT_EQ(p.mid, e.mid) << e.name;
        EXPECT_EQ(p.bid, kBidMaster);
        EXPECT_TRUE(p.payload.empty());
        EXPECT_EQ(message_name(p.mid, 0), e.name);
    }
    EXPECT_EQ(message_name(0x36, 10), "MTData2");
    EXPECT_EQ(message_name(0x18, 1), "SetBaudrate");
    EXPECT_EQ(message_name(0x19, 1), "ReqBaudrateAck");
    EXPECT_EQ(message_name(0xC1, 8), "SetOutputConfigurationAck");
    EXPECT_EQ(message_name(0x42, 1), "Error");
    EXPECT_EQ(message_name(0x99, 0), "Unknown");
}

TEST(XbusMessages, BaudCodesRoundTrip) {
    // docs/protocols/xbus.md §1.1: every rate encodes, and its code decodes to it.
    const uint32_t rates[] = {4000000,
                              3686400,
                              2000000,
                              921600,
                              460800,
                              230400,
                              115200,
                              76800,
                              57600,
                              38400,
                              28800,
                              19200,
                              14400,
                              9600,
                              4800};
    for (uint32_t bps : rates) {
        const Bytes set = make([bps](auto o) { return encode_set_baudrate(bps, o); });
        const Parsed p = parse_one(set);
        uint32_t back = 0;
        ASSERT_TRUE(decode_baudrate(p.payload, back)) << bps;
        EXPECT_EQ(back, bps);
        const Parsed ack =
            parse_one(make([bps](auto o) { return encode_req_baudrate_ack(bps, o); }));
        EXPECT_EQ(ack.mid, mid::kSetBaudrateAck);
        ASSERT_TRUE(decode_baudrate(ack.payload, back));
        EXPECT_EQ(back, bps);
    }
    EXPECT_EQ(baud_bps(0x0A), 921600u);  // the non-legacy code decodes too
    EXPECT_EQ(baud_code(115200), 0x02);
    EXPECT_FALSE(baud_code(12345).has_value());
    EXPECT_FALSE(baud_bps(0x7F).has_value());
    EXPECT_EQ(make([](auto o) { return encode_set_baudrate(12345, o); }).size(), 0u);
    uint32_t bps = 0;
    EXPECT_FALSE(decode_baudrate(hex("7F"), bps));
    EXPECT_FALSE(decode_baudrate({}, bps));
}

TEST(XbusMessages, DeviceIdRoundTrip) {
    for (size_t width : {size_t{4}, size_t{8}}) {
        const uint64_t id = width == 4 ? 0x03680123u : 0x0123456789ABCDEFull;
        const Parsed p = parse_one(make([&](auto o) { return encode_device_id(id, width, o); }));
        EXPECT_EQ(p.mid, mid::kDeviceId);
        EXPECT_EQ(message_name(p.mid, p.payload.size()), "DeviceID");
        uint64_t back = 0;
        ASSERT_TRUE(decode_device_id(p.payload, back));
        EXPECT_EQ(back, id);
    }
    EXPECT_EQ(make([](auto o) { return encode_device_id(0x1'0000'0000ull, 4, o); }).size(), 0u);
    uint64_t id = 0;
    EXPECT_FALSE(decode_device_id(hex("01 02 03"), id));
}

TEST(XbusMessages, ErrorRoundTrip) {
    const Bytes extra = hex("01 02 03 04 05");  // code 0x28 has 5 extra bytes (xbus.md §1.3)
    const Parsed p =
        parse_one(make([&](auto o) { return encode_error(error_code::kDeviceError, extra, o); }));
    EXPECT_EQ(p.mid, mid::kError);
    ErrorMessage e;
    ASSERT_TRUE(decode_error(p.payload, e));
    EXPECT_EQ(e.code, 40);
    EXPECT_EQ(Bytes(e.extra.begin(), e.extra.end()), extra);
    EXPECT_EQ(error_name(e.code), "DeviceError");
    const Parsed q = parse_one(make([](auto o) { return encode_error(4, {}, o); }));
    ASSERT_TRUE(decode_error(q.payload, e));
    EXPECT_EQ(e.code, 4);
    EXPECT_TRUE(e.extra.empty());
    EXPECT_FALSE(decode_error({}, e));
}

TEST(XbusMessages, OutputConfigurationRoundTripAndLimits) {
    std::mt19937 rng(7);
    OutputConfiguration cfg;
    for (size_t i = 0; i < kMaxOutputConfigEntries; ++i)
        ASSERT_TRUE(cfg.add(static_cast<uint16_t>(rng()), static_cast<uint16_t>(rng())));
    EXPECT_FALSE(cfg.add(1, 1));  // N ≤ 32
    for (auto enc : {encode_set_output_configuration, encode_set_output_configuration_ack}) {
        const Parsed p = parse_one(make([&](auto o) { return enc(cfg, o); }));
        OutputConfiguration back;
        ASSERT_TRUE(decode_output_configuration(p.payload, back));
        ASSERT_EQ(back.count, cfg.count);
        for (size_t i = 0; i < cfg.count; ++i) EXPECT_EQ(back.entries[i], cfg.entries[i]);
    }
    OutputConfiguration bad;
    EXPECT_FALSE(decode_output_configuration(hex("10 20 FF"), bad));   // not a multiple of 4
    EXPECT_FALSE(decode_output_configuration(Bytes(4 * 33, 0), bad));  // 33 entries
}

TEST(XbusFrames, ExtendedLengthRoundTripsAtTheBoundary) {
    for (size_t n : {size_t{0}, size_t{1}, size_t{254}, size_t{255}, size_t{256}, size_t{2048}}) {
        Bytes payload(n);
        for (size_t i = 0; i < n; ++i) payload[i] = static_cast<uint8_t>(i * 31);
        const Bytes f = make([&](auto o) { return encode_frame(0x77, payload, o, kBidFirst); });
        ASSERT_EQ(f.size(), frame_bytes_for(n));
        EXPECT_EQ(f[3] == 0xFF, n >= 255) << n;
        const Parsed p = parse_one(f);
        EXPECT_EQ(p.mid, 0x77);
        EXPECT_EQ(p.bid, kBidFirst);
        EXPECT_EQ(p.payload, payload);
    }
}

// --- MTData2 --------------------------------------------------------------------------

TEST(Mtdata2, FixedPointVectors) {
    // docs/protocols/xbus.md §1.4: 12.20 is round(x·2^20) as int32 BE; 16.32 sends fraction then
    // integer.
    std::array<uint8_t, 8> b{};
    store_real(b.data(), 1.0, Precision::kFp1220);
    EXPECT_EQ(Bytes(b.begin(), b.begin() + 4), hex("00 10 00 00"));
    store_real(b.data(), -1.0, Precision::kFp1220);
    EXPECT_EQ(Bytes(b.begin(), b.begin() + 4), hex("FF F0 00 00"));
    store_real(b.data(), 5000.0, Precision::kFp1220);  // saturates at the range's top
    EXPECT_EQ(Bytes(b.begin(), b.begin() + 4), hex("7F FF FF FF"));
    store_real(b.data(), 1.5, Precision::kFp1632);
    EXPECT_EQ(Bytes(b.begin(), b.begin() + 6), hex("80 00 00 00 00 01"));
    EXPECT_EQ(load_real(b.data(), Precision::kFp1632), 1.5);
    store_real(b.data(), -1.5, Precision::kFp1632);
    EXPECT_EQ(Bytes(b.begin(), b.begin() + 6), hex("80 00 00 00 FF FE"));
    EXPECT_EQ(load_real(b.data(), Precision::kFp1632), -1.5);
    EXPECT_EQ(load_real(hex("FF F0 00 00").data(), Precision::kFp1220), -1.0);
    EXPECT_EQ(load_real(hex("3F 80 00 00").data(), Precision::kFloat32), 1.0);
    EXPECT_EQ(load_real(hex("BF F0 00 00 00 00 00 00").data(), Precision::kFloat64), -1.0);
}

// Worst-case round-trip error for a value |x| ≤ 2000: float32 rounds to 24 significant bits
// (relative 2^-24), the fixed formats to half their step (2^-21, 2^-33), float64 is exact.
double tolerance(Precision p, double x) {
    switch (p) {
        case Precision::kFloat32: return std::ldexp(std::abs(x), -24);
        case Precision::kFp1220: return std::ldexp(1.0, -21);
        case Precision::kFp1632: return std::ldexp(1.0, -33);
        case Precision::kFloat64: return 0.0;
    }
    return 0.0;
}

MtData2 random_message(std::mt19937& rng, Precision prec, CoordFrame frame) {
    std::uniform_real_distribution<double> real(-2000.0, 2000.0);  // inside fp12.20's range
    MtData2 m;
    for (const FieldInfo& fi : field_table()) {
        m.set(fi.field);
        if (fi.reals == 0) continue;
        RealField& rf = m.r(fi.field);
        rf.precision = prec;
        rf.frame = frame;
        for (size_t k = 0; k < fi.reals; ++k) rf.v[k] = real(rng);
    }
    m.packet_counter = static_cast<uint16_t>(rng());
    m.sample_time_fine = static_cast<uint32_t>(rng());
    m.sample_time_coarse = static_cast<uint32_t>(rng());
    m.baro_pressure_pa = static_cast<uint32_t>(rng());
    m.status_byte = static_cast<uint8_t>(rng());
    m.status_word = static_cast<uint32_t>(rng());
    m.utc = {static_cast<uint32_t>(rng() % 1000000000u), 2024, 5, 17, 23, 59, 58, 0x37};
    m.gnss_pvt.itow_ms = static_cast<uint32_t>(rng());
    m.gnss_pvt.lat_1e7deg = -static_cast<int32_t>(rng() % 900000000u);
    m.gnss_pvt.head_veh_1e5deg = -123;
    m.gnss_pvt.edop = 62;
    m.gnss_pvt.nano_ns = -5;
    return m;
}

TEST(Mtdata2, EveryIdEveryPrecisionRoundTripsThroughAFrame) {
    std::mt19937 rng(20240517);
    for (Precision prec :
         {Precision::kFloat32, Precision::kFp1220, Precision::kFp1632, Precision::kFloat64}) {
        for (CoordFrame frame : {CoordFrame::kEnu, CoordFrame::kNed, CoordFrame::kNwu}) {
            SCOPED_TRACE(std::to_string(static_cast<int>(prec)) + "/" +
                         std::to_string(static_cast<int>(frame)));
            for (int rep = 0; rep < 10; ++rep) {
                const MtData2 m = random_message(rng, prec, frame);
                std::array<uint8_t, 2048> payload{};
                const size_t n = encode_mtdata2(m, payload);
                ASSERT_GT(n, 255u);  // all fields at once: an extended-length frame
                const Parsed p = parse_one(make([&](auto o) {
                    return encode_frame(mid::kMtData2, std::span(payload.data(), n), o);
                }));
                MtData2 d;
                ASSERT_EQ(decode_mtdata2(p.payload, d), Mtdata2Status::kOk);
                EXPECT_EQ(d.present, m.present);
                EXPECT_EQ(d.unknown_ids, 0u);
                EXPECT_EQ(d.packet_counter, m.packet_counter);
                EXPECT_EQ(d.sample_time_fine, m.sample_time_fine);
                EXPECT_EQ(d.sample_time_coarse, m.sample_time_coarse);
                EXPECT_EQ(d.baro_pressure_pa, m.baro_pressure_pa);
                EXPECT_EQ(d.status_byte, m.status_byte);
                EXPECT_EQ(d.status_word, m.status_word);
                EXPECT_EQ(d.utc, m.utc);
                EXPECT_EQ(d.gnss_pvt, m.gnss_pvt);
                for (const FieldInfo& fi : field_table()) {
                    for (size_t k = 0; k < fi.reals; ++k) {
                        const double want = m.r(fi.field).v[k];
                        EXPECT_NEAR(d.r(fi.field).v[k], want, tolerance(prec, want)) << fi.name;
                    }
                    if (fi.reals) {
                        EXPECT_EQ(d.r(fi.field).precision, prec) << fi.name;
                        EXPECT_EQ(d.r(fi.field).frame, frame) << fi.name;
                    }
                }
            }
        }
    }
}

TEST(Mtdata2, SizesPerPrecisionMatchTheSpecTable) {
    // docs/protocols/xbus.md §1.4: RateOfTurn 12/12/18/24 B; DeltaQ 16/16/24/32 B.
    const size_t rot[] = {12, 12, 18, 24}, dq[] = {16, 16, 24, 32};
    for (uint16_t p = 0; p < 4; ++p) {
        std::array<uint8_t, 64> b{};
        const double v3[3] = {1, 2, 3}, v4[4] = {1, 0, 0, 0};
        EXPECT_EQ(put_reals(b, static_cast<uint16_t>(id::kRateOfTurn | p), v3), 3 + rot[p]);
        EXPECT_EQ(put_reals(b, static_cast<uint16_t>(id::kDeltaQ | p), v4), 3 + dq[p]);
    }
}

TEST(Mtdata2, MalformedPacketsAreStatusNotCrash) {
    MtData2 m;
    size_t at = 99;
    // RateOfTurn float32 with 11 bytes instead of 12.
    Bytes bad = hex("10 20 02 00 07  80 20 0B 00 00 00 00 00 00 00 00 00 00 00");
    EXPECT_EQ(decode_mtdata2(bad, m, &at), Mtdata2Status::kBadSize);
    EXPECT_EQ(at, 5u);
    EXPECT_TRUE(m.has(Field::kPacketCounter));  // what came before is kept
    EXPECT_EQ(m.packet_counter, 7);
    // Size runs past the end of the payload.
    EXPECT_EQ(decode_mtdata2(hex("10 60 04 00 00"), m), Mtdata2Status::kTruncated);
    // A header cut after two bytes.
    EXPECT_EQ(decode_mtdata2(hex("10 20 02 00 07 E0 20"), m), Mtdata2Status::kTruncated);
    // Precision bits on an integer field, and fp16.32 RateOfTurn with float32's size.
    EXPECT_EQ(decode_mtdata2(hex("80 22 0C 00 00 00 00 00 00 00 00 00 00 00 00"), m),
              Mtdata2Status::kBadSize);
    EXPECT_EQ(decode_mtdata2({}, m), Mtdata2Status::kOk);
    EXPECT_EQ(m.present, 0u);
}

TEST(Mtdata2, UnknownIdsAreSkippedBySizeAndCounted) {
    // GnssSatInfo (variable size), PacketCounter with a precision bit (undefined), a frame
    // code 0xC (undefined), then a real PacketCounter.
    const Bytes p =
        hex("70 20 03 AA BB CC  10 21 02 12 34  80 2C 0C 00 00 00 00 00 00 00 00 00 "
            "00 00 00  10 20 02 00 2A");
    MtData2 m;
    ASSERT_EQ(decode_mtdata2(p, m), Mtdata2Status::kOk);
    EXPECT_EQ(m.unknown_ids, 3u);
    EXPECT_TRUE(m.has(Field::kPacketCounter));
    EXPECT_EQ(m.packet_counter, 42);
    EXPECT_FALSE(m.has(Field::kRateOfTurn));
}

TEST(Mtdata2, StatusWordClipBits) {
    // docs/protocols/xbus.md §1.5: accel clip 8..10, gyro clip 11..13, mag clip 14..16,
    // clipping 19.
    for (unsigned axis = 0; axis < 3; ++axis) {
        const StatusFlags a = decode_status_word(1u << (8 + axis));
        const StatusFlags g = decode_status_word(1u << (11 + axis));
        const StatusFlags mg = decode_status_word(1u << (14 + axis));
        for (unsigned k = 0; k < 3; ++k) {
            EXPECT_EQ(a.accel_clip[k], k == axis);
            EXPECT_FALSE(a.gyro_clip[k]);
            EXPECT_EQ(g.gyro_clip[k], k == axis);
            EXPECT_FALSE(g.accel_clip[k]);
            EXPECT_EQ(mg.mag_clip[k], k == axis);
        }
    }
    EXPECT_TRUE(decode_status_word(0x80000u).clipping);
    EXPECT_FALSE(decode_status_word(0x3F00u).clipping);        // bit 19 is sent, not derived
    const StatusFlags real = decode_status_word(0x01800047u);  // OR over the capture
    EXPECT_TRUE(real.self_test);
    EXPECT_TRUE(real.filter_valid);
    EXPECT_TRUE(real.gnss_fix);
    EXPECT_EQ(real.filter_mode, 3);
    EXPECT_FALSE(real.clipping);
}

TEST(Mtdata2, ImuSampleCarriesClipFlagsPerAxis) {
    MtData2 m;
    std::array<uint8_t, 128> buf{};
    size_t n = 0;
    const double w[3] = {10.6, -0.25, 3.0};
    const double a[3] = {0.1, 9.81, -160.0};
    const uint8_t pc[2] = {0x01, 0x02}, stf[4] = {0, 0, 0x27, 0x10};
    const uint8_t sw[4] = {0x00, 0x08, 0x0C, 0x00};  // clipping + gyro X + accel Z
    n += put_packet(std::span(buf).subspan(n), id::kPacketCounter, pc);
    n += put_packet(std::span(buf).subspan(n), id::kSampleTimeFine, stf);
    n += put_packet(std::span(buf).subspan(n), id::kStatusWord, sw);
    n += put_reals(std::span(buf).subspan(n), id::kRateOfTurn, w);
    n += put_reals(std::span(buf).subspan(n), id::kAcceleration | 3, a);
    ASSERT_EQ(n, 5u + 7 + 7 + 15 + 27);
    ASSERT_EQ(decode_mtdata2(std::span(buf.data(), n), m), Mtdata2Status::kOk);
    const ImuSample s = to_imu_sample(m);
    EXPECT_TRUE(s.has_rate_of_turn && s.has_acceleration && s.has_packet_counter &&
                s.has_sample_time_fine && s.has_status_word);
    EXPECT_EQ(s.packet_counter, 0x0102);
    EXPECT_EQ(s.sample_time_fine, 10000u);
    EXPECT_EQ(s.status_word, 0x00080C00u);
    EXPECT_EQ(s.gyro_clip, (std::array<bool, 3>{true, false, false}));
    EXPECT_EQ(s.accel_clip, (std::array<bool, 3>{false, false, true}));
    EXPECT_EQ(s.rate_of_turn_radps[0], static_cast<double>(10.6f));  // float32 on the wire
    EXPECT_EQ(s.acceleration_mps2[2], -160.0);                       // float64 on the wire
    // StatusByte only: bits 0..7, no clip information.
    MtData2 b;
    const uint8_t sb[1] = {0x05};
    n = put_packet(buf, id::kStatusByte, sb);
    ASSERT_EQ(decode_mtdata2(std::span(buf.data(), n), b), Mtdata2Status::kOk);
    const ImuSample t = to_imu_sample(b);
    EXPECT_FALSE(t.has_status_word);
    EXPECT_TRUE(t.has_status_byte);
    EXPECT_EQ(t.status_word, 5u);
    EXPECT_FALSE(t.has_rate_of_turn);
}

TEST(Mtdata2, UtcIsoFormat) {
    std::array<char, kUtcIsoBytes> buf{};
    UtcTime u{121900000, 2019, 1, 20, 13, 47, 24, 0x37};
    EXPECT_EQ(format_utc_iso(u, buf), "2019-01-20T13:47:24.1219Z");
    u.nanosecond = 250000000;
    EXPECT_EQ(format_utc_iso(u, buf), "2019-01-20T13:47:24.25Z");
    u.nanosecond = 0;
    EXPECT_EQ(format_utc_iso(u, buf), "2019-01-20T13:47:24Z");
    u.nanosecond = 1;
    EXPECT_EQ(format_utc_iso(u, buf), "2019-01-20T13:47:24.000000001Z");
}

TEST(Mtdata2, EncoderRefusesSmallBuffers) {
    MtData2 m;
    m.set(Field::kPacketCounter);
    m.set(Field::kRateOfTurn);
    std::array<uint8_t, 8> small{};
    EXPECT_EQ(encode_mtdata2(m, small), 0u);
    std::array<uint8_t, 20> fits{};
    EXPECT_EQ(encode_mtdata2(m, fits), 5u + 15u);
}

}  // namespace
}  // namespace tumble::xbus
