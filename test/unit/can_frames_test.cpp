// common/can: the SAAVE CAN frames. The test parses docs/can.dbc itself (a minimal reader of
// BO_, SG_ and the GenMsgCycleTime BA_ lines) and checks that the encoder's layout tables and
// the bits it really writes match what the DBC says for every signal, so the two cannot drift.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "can/saave_frames.hpp"

namespace {

namespace can = tumble::can;

struct DbcSignal {
    std::string name;
    int start = 0;
    int length = 0;
    char order = '?';  // '1' Intel, '0' Motorola
    char sign = '?';   // '+' unsigned, '-' signed
    double scale = 0, offset = 0, min = 0, max = 0;
    std::string unit;
};

struct DbcFrame {
    uint32_t id = 0;
    std::string name;
    int dlc = 0;
    int cycle_ms = -1;
    std::vector<DbcSignal> signals;
};

std::map<uint32_t, DbcFrame> parse_dbc(const std::string& path) {
    std::ifstream in(path);
    EXPECT_TRUE(in.good()) << path;
    const std::regex bo(R"(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+\w+\s*$)");
    const std::regex sg(
        R"(^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]\s*\"([^\"]*)\".*$)");
    const std::regex ba(R"(^BA_\s+\"GenMsgCycleTime\"\s+BO_\s+(\d+)\s+(\d+)\s*;\s*$)");
    std::map<uint32_t, DbcFrame> frames;
    DbcFrame* current = nullptr;
    std::string line;
    std::smatch m;
    while (std::getline(in, line)) {
        if (std::regex_match(line, m, bo)) {
            const auto id = static_cast<uint32_t>(std::stoul(m[1]));
            frames[id] = DbcFrame{id, m[2], std::stoi(m[3]), -1, {}};
            current = &frames[id];
        } else if (std::regex_match(line, m, sg)) {
            EXPECT_NE(current, nullptr) << "SG_ before any BO_: " << line;
            if (current == nullptr) continue;
            current->signals.push_back({m[1],
                                        std::stoi(m[2]),
                                        std::stoi(m[3]),
                                        m[4].str()[0],
                                        m[5].str()[0],
                                        std::stod(m[6]),
                                        std::stod(m[7]),
                                        std::stod(m[8]),
                                        std::stod(m[9]),
                                        m[10]});
        } else if (std::regex_match(line, m, ba)) {
            frames.at(static_cast<uint32_t>(std::stoul(m[1]))).cycle_ms = std::stoi(m[2]);
        } else {
            // Any other SG_ line would be a signal this reader failed to understand.
            EXPECT_NE(line.rfind(" SG_", 0), 0u) << "unparsed: " << line;
            if (line.empty() || line[0] != ' ') current = nullptr;
        }
    }
    return frames;
}

const std::map<uint32_t, DbcFrame>& dbc() {
    static const auto frames = parse_dbc(TUMBLE_TEST_DATA "/../../docs/can.dbc");
    return frames;
}

// The test's own Intel-order bit reader (byte by byte, not the library's 64-bit word).
double dbc_value(const DbcSignal& s, const can::Frame& f) {
    uint64_t raw = 0;
    for (int i = 0; i < s.length; ++i) {
        const int bit = s.start + i;
        raw |= uint64_t{(f.data[static_cast<std::size_t>(bit / 8)] >> (bit % 8)) & 1u} << i;
    }
    int64_t v = static_cast<int64_t>(raw);
    if (s.sign == '-' && ((raw >> (s.length - 1)) & 1u) != 0) {
        v -= int64_t{1} << s.length;
    }
    return static_cast<double>(v) * s.scale + s.offset;
}

TEST(CanDbc, LayoutTablesMatchTheDbcFile) {
    const auto& frames = dbc();
    ASSERT_EQ(frames.size(), can::frame_layouts().size());
    for (const can::FrameLayout& fl : can::frame_layouts()) {
        SCOPED_TRACE(fl.name);
        ASSERT_EQ(frames.count(fl.id), 1u);
        const DbcFrame& df = frames.at(fl.id);
        EXPECT_EQ(df.name, fl.name);
        EXPECT_EQ(df.dlc, fl.dlc);
        EXPECT_EQ(df.cycle_ms, static_cast<int>(fl.cycle_ms));
        EXPECT_LE(fl.id, 0x7FFu);  // standard 11-bit id
        ASSERT_EQ(df.signals.size(), fl.signals.size());
        std::vector<int> owner(64, -1);
        for (std::size_t i = 0; i < fl.signals.size(); ++i) {
            const can::SignalLayout& s = fl.signals[i];
            const DbcSignal& d = df.signals[i];
            SCOPED_TRACE(s.name);
            EXPECT_EQ(d.name, s.name);
            EXPECT_EQ(d.start, s.start_bit);
            EXPECT_EQ(d.length, s.length_bits);
            EXPECT_EQ(d.order, '1');  // the encoder writes Intel order only
            EXPECT_EQ(d.sign, s.is_signed ? '-' : '+');
            EXPECT_DOUBLE_EQ(d.scale, s.scale);
            EXPECT_DOUBLE_EQ(d.offset, s.offset);
            EXPECT_DOUBLE_EQ(d.min, s.min);
            EXPECT_DOUBLE_EQ(d.max, s.max);
            EXPECT_EQ(d.unit, s.unit);
            // Inside the payload, no two signals share a bit.
            ASSERT_LE(d.start + d.length, df.dlc * 8);
            for (int b = d.start; b < d.start + d.length; ++b) {
                EXPECT_EQ(owner[static_cast<std::size_t>(b)], -1) << "bit " << b;
                owner[static_cast<std::size_t>(b)] = static_cast<int>(i);
            }
            // The stated range is representable in the raw bits.
            const double raw_max =
                d.sign == '-' ? std::ldexp(1.0, d.length - 1) - 1 : std::ldexp(1.0, d.length) - 1;
            const double raw_min = d.sign == '-' ? -std::ldexp(1.0, d.length - 1) : 0.0;
            EXPECT_LE(d.max, raw_max * d.scale + d.offset + 1e-9);
            EXPECT_GE(d.min, raw_min * d.scale + d.offset - 1e-9);
        }
    }
}

TEST(CanDbc, RateCoversTheTumblingRange) {
    // The paper's rig reached 19 rad/s (docs/design.md); the VN-100 reads to 34.9 rad/s.
    const DbcSignal& omega = dbc().at(can::kSaaveRateId).signals.at(0);
    EXPECT_GE(omega.max, 34.9);
    EXPECT_LE(omega.min, -34.9);
}

// Encodes random messages and reads every signal back with the DBC's own layout.
TEST(CanDbc, EncodedBitsDecodeWithTheDbcLayout) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> omega(-40.0, 40.0);
    std::uniform_real_distribution<double> sigma(0.0, 5.0);
    std::uniform_int_distribution<int> bit(0, 1);
    std::uniform_int_distribution<int> src(0, 2);
    std::uniform_int_distribution<int> u8(0, 255);
    std::uniform_int_distribution<int> u16(0, 65535);
    for (int trial = 0; trial < 200; ++trial) {
        can::SaaveStatus st;
        can::SaaveRate rate;
        can::SaaveSigma sig;
        for (std::size_t a = 0; a < 3; ++a) {
            st.saturated[a] = bit(rng) != 0;
            st.source[a] = static_cast<can::AxisSource>(src(rng));
            rate.omega_radps[a] = omega(rng);
            rate.valid[a] = bit(rng) != 0;
            sig.sigma_radps[a] = sigma(rng);
        }
        st.healthy = bit(rng) != 0;
        st.accel_clipped = bit(rng) != 0;
        st.counter = rate.counter = sig.counter = static_cast<uint8_t>(trial & 0x0F);
        st.reject_reason = static_cast<uint8_t>(u8(rng));
        st.packet_counter = static_cast<uint16_t>(u16(rng));
        st.age_us = static_cast<uint16_t>(u16(rng));

        const char* xyz[] = {"X", "Y", "Z"};
        std::map<std::string, double> want_status, want_rate, want_sigma;
        for (std::size_t a = 0; a < 3; ++a) {
            want_status[std::string("Sat_") + xyz[a]] = st.saturated[a];
            want_status[std::string("Source_") + xyz[a]] = static_cast<double>(st.source[a]);
            want_rate[std::string("Omega_") + xyz[a]] = rate.omega_radps[a];
            want_rate[std::string("Valid_") + xyz[a]] = rate.valid[a];
            want_sigma[std::string("Sigma_") + xyz[a]] = sig.sigma_radps[a];
        }
        want_status["Healthy"] = st.healthy;
        want_status["Counter"] = st.counter;
        want_status["AccelClipped"] = st.accel_clipped;
        want_status["RejectReason"] = st.reject_reason;
        want_status["PacketCounter"] = st.packet_counter;
        want_status["Age"] = st.age_us;
        want_rate["Counter"] = want_sigma["Counter"] = rate.counter;

        const std::pair<can::Frame, std::map<std::string, double>*> cases[] = {
            {can::encode(st).frame, &want_status},
            {can::encode(rate).frame, &want_rate},
            {can::encode(sig).frame, &want_sigma}};
        for (const auto& [frame, want] : cases) {
            const DbcFrame& df = dbc().at(frame.id);
            EXPECT_EQ(frame.dlc, df.dlc);
            ASSERT_EQ(df.signals.size(), want->size()) << df.name;
            for (const DbcSignal& s : df.signals) {
                ASSERT_EQ(want->count(s.name), 1u) << df.name << " " << s.name;
                // Half a step: the encoder rounds to the nearest raw value.
                EXPECT_NEAR(dbc_value(s, frame), want->at(s.name), 0.5 * s.scale + 1e-12)
                    << df.name << " " << s.name;
            }
        }
    }
}

TEST(CanFrames, KnownBytesAndRoundTrip) {
    can::SaaveRate r;
    r.omega_radps = {-1.0, 19.0, 0.001};
    r.valid = {true, false, true};
    r.counter = 0x1A;  // only the low 4 bits go out
    const can::EncodeResult e = can::encode(r);
    EXPECT_EQ(e.frame.id, 0x121u);
    EXPECT_EQ(e.saturated_signals, 0);
    // -1.0 / 0.002 = -500 = 0xFE0C; 19.0 / 0.002 = 9500 = 0x251C; 0.001 / 0.002 rounds to 1
    // (llround, half away from zero); counter 0xA, valid bits x and z: 0x5A.
    const std::array<uint8_t, 8> want = {0x0C, 0xFE, 0x1C, 0x25, 0x01, 0x00, 0x5A, 0x00};
    EXPECT_EQ(e.frame.data, want);
    can::SaaveRate back;
    ASSERT_EQ(can::decode(e.frame, &back), can::DecodeStatus::kOk);
    EXPECT_DOUBLE_EQ(back.omega_radps[0], -1.0);
    EXPECT_DOUBLE_EQ(back.omega_radps[1], 19.0);
    EXPECT_EQ(back.valid, r.valid);
    EXPECT_EQ(back.counter, 0x0A);
}

TEST(CanFrames, SaturatesOutOfRangeAndNan) {
    can::SaaveRate r;
    r.omega_radps = {100.0, -100.0, std::nan("")};
    const can::EncodeResult e = can::encode(r);
    EXPECT_EQ(e.saturated_signals, 3);
    can::SaaveRate back;
    ASSERT_EQ(can::decode(e.frame, &back), can::DecodeStatus::kOk);
    EXPECT_DOUBLE_EQ(back.omega_radps[0], 65.534);
    EXPECT_DOUBLE_EQ(back.omega_radps[1], -65.534);
    EXPECT_DOUBLE_EQ(back.omega_radps[2], 0.0);
    can::SaaveSigma s;
    s.sigma_radps = {10.0, 0.00524, -1.0};
    can::SaaveSigma sback;
    const can::EncodeResult es = can::encode(s);
    EXPECT_EQ(es.saturated_signals, 2);
    ASSERT_EQ(can::decode(es.frame, &sback), can::DecodeStatus::kOk);
    EXPECT_NEAR(sback.sigma_radps[0], 6.5535, 1e-12);
    EXPECT_NEAR(sback.sigma_radps[1], 0.0052, 1e-12);
    EXPECT_DOUBLE_EQ(sback.sigma_radps[2], 0.0);
}

TEST(CanFrames, DecodeRejectsWrongIdDlcAndValues) {
    can::SaaveStatus st;
    st.source = {can::AxisSource::kGyro, can::AxisSource::kEstimate, can::AxisSource::kPrior};
    can::Frame f = can::encode(st).frame;
    can::SaaveStatus out;
    ASSERT_EQ(can::decode(f, &out), can::DecodeStatus::kOk);
    EXPECT_EQ(out.source, st.source);
    can::SaaveRate wrong;
    EXPECT_EQ(can::decode(f, &wrong), can::DecodeStatus::kWrongId);
    can::Frame shortf = f;
    shortf.dlc = 6;
    EXPECT_EQ(can::decode(shortf, &out), can::DecodeStatus::kWrongDlc);
    f.data[1] |= 0x03;  // Source_X = 3: not in the VAL_ table
    EXPECT_EQ(can::decode(f, &out), can::DecodeStatus::kBadValue);
}

}  // namespace
