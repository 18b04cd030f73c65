// The Xbus codec against the real MTi-G-710 captures and the values their publisher's own
// decoder printed (test/data/imu/PROVENANCE.md). Library level; rigdecode has its own test.
#include "xbus_golden.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::xbus {
namespace {

using golden::Block;
using golden::field_for_block;
using golden::norm;

struct Decoded {
    std::vector<std::vector<uint8_t>> frames;
    FramerCounters counters;
};

Decoded lex(const std::vector<uint8_t>& bytes, size_t chunk) {
    Decoded d;
    Framer f;
    FrameView v;
    for (size_t i = 0; i < bytes.size(); i += chunk) {
        f.feed(std::span(bytes).subspan(i, std::min(chunk, bytes.size() - i)));
        while (f.next(v)) d.frames.emplace_back(v.frame.begin(), v.frame.end());
    }
    f.finish();
    while (f.next(v)) d.frames.emplace_back(v.frame.begin(), v.frame.end());
    d.counters = f.counters();
    return d;
}

int64_t pvt_value(const GnssPvt& g, size_t k) {
    const int64_t v[] = {g.itow_ms,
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
    return v[k];
}

Precision precision_of(const std::string& qualifiers) {
    if (qualifiers.find("FP1220") != std::string::npos) return Precision::kFp1220;
    if (qualifiers.find("FP1632") != std::string::npos) return Precision::kFp1632;
    if (qualifiers.find("Float64") != std::string::npos) return Precision::kFloat64;
    return Precision::kFloat32;
}

void expect_block(const MtData2& m, const Block& b, double tol, const std::string& where) {
    SCOPED_TRACE(where + " " + b.name);
    const FieldInfo* fi = field_for_block(b.name);
    ASSERT_NE(fi, nullptr) << "golden field unknown to the decoder";
    ASSERT_TRUE(m.has(fi->field));
    switch (fi->field) {
        case Field::kPacketCounter: EXPECT_EQ(m.packet_counter, std::stoul(b.values.at(0))); return;
        case Field::kSampleTimeFine:
            EXPECT_EQ(m.sample_time_fine, std::stoul(b.values.at(0)));
            return;
        case Field::kUtcTime: {
            std::array<char, kUtcIsoBytes> buf{};
            EXPECT_EQ(format_utc_iso(m.utc, buf), b.values.at(0));
            return;
        }
        case Field::kStatusWord:
            EXPECT_EQ(m.status_word, golden::parse_binary(b.values.at(0)));
            return;
        case Field::kStatusByte:
            EXPECT_EQ(m.status_byte, golden::parse_binary(b.values.at(0)));
            return;
        case Field::kGnssPvt:
            ASSERT_EQ(b.kv.size(), golden::pvt_keys().size());
            for (size_t k = 0; k < b.kv.size(); ++k) {
                EXPECT_EQ(b.kv[k].first, golden::pvt_keys()[k]);
                EXPECT_EQ(pvt_value(m.gnss_pvt, k), std::stoll(b.kv[k].second)) << b.kv[k].first;
            }
            return;
        default: break;
    }
    ASSERT_GT(fi->reals, 0);
    const RealField& rf = m.r(fi->field);
    EXPECT_EQ(rf.precision, precision_of(b.qualifiers));
    if (b.qualifiers.find("EastNorthUp") != std::string::npos) {
        EXPECT_EQ(rf.frame, CoordFrame::kEnu);
    }
    std::vector<std::string> want;
    for (const auto& kv : b.kv) want.push_back(kv.second);
    for (const auto& v : b.values) want.push_back(v);
    ASSERT_EQ(want.size(), fi->reals);
    for (size_t k = 0; k < want.size(); ++k)
        EXPECT_NEAR(rf.v[k], std::stod(want[k]), tol) << "value " << k;
}

struct CaptureCase {
    const char* dir;
    // float32: the golden prints the float widened to double, so equality is exact (0).
    // fp12.20: the format's resolution 2^-20 is what the brief allows; the golden's values
    // are k·2^-20 exactly, so in practice they match exactly too.
    double tol;
};
const CaptureCase kCaptures[] = {{"xsens-mtig710-float32", 0.0},
                                 {"xsens-mtig710-fp1220", 1.0 / 1048576.0}};

class XbusGolden : public ::testing::TestWithParam<CaptureCase> {};

TEST_P(XbusGolden, EveryFrameMatchesMessagesGolden) {
    const std::string dir = golden::data_dir() + GetParam().dir;
    const auto bytes = golden::read_bytes(dir + "/output.bin");
    const auto lines = golden::read_lines(dir + "/messages.golden");
    ASSERT_FALSE(bytes.empty());
    ASSERT_EQ(lines.size(), 100u);
    // Whole file at once, and in odd-sized reads as a serial port delivers them.
    for (size_t chunk : {bytes.size(), size_t{1}, size_t{7}, size_t{64}, size_t{333}}) {
        SCOPED_TRACE("chunk " + std::to_string(chunk));
        const Decoded d = lex(bytes, chunk);
        ASSERT_EQ(d.frames.size(), lines.size());
        for (size_t i = 0; i < lines.size(); ++i)
            EXPECT_EQ(golden::to_hex(d.frames[i].data(), d.frames[i].size()), lines[i]) << i;
        EXPECT_EQ(d.counters.frames, lines.size());
        EXPECT_EQ(d.counters.checksum_errors, 0u);
        EXPECT_EQ(d.counters.length_errors, 0u);
        EXPECT_EQ(d.counters.resync_bytes, 0u);
        EXPECT_EQ(d.counters.overflow_bytes, 0u);
        EXPECT_EQ(d.counters.bytes_in, bytes.size());
    }
}

TEST_P(XbusGolden, EveryValueMatchesOutputGolden) {
    const std::string dir = golden::data_dir() + GetParam().dir;
    const auto bytes = golden::read_bytes(dir + "/output.bin");
    const auto msgs = golden::read_output_golden(dir + "/output.golden");
    const Decoded d = lex(bytes, bytes.size());
    ASSERT_EQ(msgs.size(), d.frames.size());
    size_t values_checked = 0;
    for (size_t i = 0; i < msgs.size(); ++i) {
        Framer f;
        FrameView v;
        f.feed(d.frames[i]);
        ASSERT_TRUE(f.next(v));
        ASSERT_EQ(v.mid, mid::kMtData2);
        ASSERT_EQ(v.bid, kBidMaster);
        MtData2 m;
        ASSERT_EQ(decode_mtdata2(v.payload, m), Mtdata2Status::kOk) << i;
        EXPECT_EQ(m.unknown_ids, 0u);
        // Same set of fields: as many present bits as golden blocks.
        EXPECT_EQ(static_cast<size_t>(std::popcount(m.present)), msgs[i].size()) << i;
        for (const Block& b : msgs[i]) {
            expect_block(m, b, GetParam().tol, "message " + std::to_string(i));
            values_checked += std::max<size_t>(1, b.kv.size() + b.values.size());
        }
        // The daemon's view of the same message.
        const ImuSample s = to_imu_sample(m);
        EXPECT_EQ(s.has_rate_of_turn, m.has(Field::kRateOfTurn));
        if (s.has_rate_of_turn) {
            EXPECT_EQ(s.rate_of_turn_radps[1], m.r(Field::kRateOfTurn).v[1]);
        }
        EXPECT_EQ(s.packet_counter, m.packet_counter);
        // No clip bits in these captures (docs/protocols/xbus.md §1.5 "Observed").
        for (bool c : s.gyro_clip) EXPECT_FALSE(c);
        for (bool c : s.accel_clip) EXPECT_FALSE(c);
    }
    // Every value line of the golden file was compared.
    size_t value_lines = 0;
    for (const auto& l : golden::read_lines(dir + "/output.golden"))
        value_lines += l.rfind("  ", 0) == 0;
    EXPECT_EQ(values_checked, value_lines);
    EXPECT_GT(value_lines, 2500u);
}

TEST_P(XbusGolden, OutputConfigurationMatchesGolden) {
    const std::string dir = golden::data_dir() + GetParam().dir;
    const auto payload = golden::read_bytes(dir + "/outputconfig.bin");
    const auto want = golden::read_config_golden(dir + "/outputconfig.golden");
    OutputConfiguration cfg;
    ASSERT_TRUE(decode_output_configuration(payload, cfg));
    ASSERT_EQ(cfg.count, want.size());
    ASSERT_EQ(want.size(), 13u);
    for (size_t i = 0; i < cfg.count; ++i) {
        const FieldInfo* fi = find_field(cfg.entries[i].data_id);
        ASSERT_NE(fi, nullptr) << std::hex << cfg.entries[i].data_id;
        EXPECT_EQ(norm(fi->name), norm(want[i].name)) << i;
        EXPECT_EQ(cfg.entries[i].rate_hz, want[i].rate_hz) << i;
    }
    // Re-encoded as a SetOutputConfiguration frame, the payload is the file byte for byte.
    std::array<uint8_t, 256> frame{};
    const size_t n = encode_set_output_configuration(cfg, frame);
    ASSERT_EQ(n, 4 + payload.size() + 1);
    Framer f;
    FrameView v;
    f.feed(std::span(frame.data(), n));
    ASSERT_TRUE(f.next(v));
    EXPECT_EQ(v.mid, mid::kSetOutputConfiguration);
    EXPECT_TRUE(std::equal(v.payload.begin(), v.payload.end(), payload.begin(), payload.end()));
}

// Decode → encode gives the capture's payload back byte for byte: the encoder writes what
// the device writes, in every precision present.
TEST_P(XbusGolden, ReencodingReproducesThePayload) {
    const std::string dir = golden::data_dir() + GetParam().dir;
    const auto bytes = golden::read_bytes(dir + "/output.bin");
    Framer f;
    FrameView v;
    f.feed(bytes);
    size_t n = 0;
    while (f.next(v)) {
        MtData2 m;
        ASSERT_EQ(decode_mtdata2(v.payload, m), Mtdata2Status::kOk);
        // The device's packet order differs from Field order: compare as sets of packets.
        std::array<uint8_t, 512> out{};
        const size_t len = encode_mtdata2(m, out);
        ASSERT_EQ(len, v.payload.size());
        std::multiset<std::string> a, b;
        auto split = [](std::span<const uint8_t> p, std::multiset<std::string>& s) {
            for (size_t i = 0; i + 3 <= p.size(); i += 3u + p[i + 2])
                s.insert(golden::to_hex(&p[i], 3u + p[i + 2]));
        };
        split(v.payload, a);
        split(std::span(out.data(), len), b);
        EXPECT_EQ(a, b) << "frame " << n;
        ++n;
    }
    EXPECT_EQ(n, 100u);
}

INSTANTIATE_TEST_SUITE_P(Captures,
                         XbusGolden,
                         ::testing::ValuesIn(kCaptures),
                         [](const ::testing::TestParamInfo<CaptureCase>& p) {
                             std::string s = p.param.dir;
                             for (char& c : s)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return s;
                         });

}  // namespace
}  // namespace tumble::xbus
