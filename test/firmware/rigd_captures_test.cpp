// The real IMU captures of test/data/imu streamed through ptys into rigd: the raw Xbus
// output of an MTi-G-710 (float32 and fixed-point 12.20) and the VN-100 field log, as
// recorded (the fake never answers configuration, so the stream is the recording byte for
// byte). Each frame ends up in rigd's log decoded as rigdecode decodes it (the same common/
// decoders), and for the float32 capture as the publisher's own decoder printed it
// (output.golden). Then the MTi-G-710 answering configuration: rigd refuses its device id by
// default (mti30.require_mti10_id) and drives it when the key is off.
#include <cmath>
#include <set>

#include "emulate/replay_source.hpp"
#include "lcm/channels.hpp"
#include "lcm/imu_integrity.hpp"
#include "rig/health_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rigd_fakes.hpp"

namespace {

using namespace rigd_test;

const std::string kData = TUMBLE_TEST_DATA "/imu/";

// Streams `pieces` through the fake once rigd has opened the port, `gap_ns` apart.
void play(ImuFake& fake, const std::vector<emulate::TimedBytes>& pieces, int64_t gap_ns) {
    const int64_t end = now_ns() + 3 * kSec;
    while (!fake.host_seen() && now_ns() < end) {
        fake.poll_host();
        sleep_ns(kMs);
    }
    ASSERT_TRUE(fake.host_seen()) << "rigd never opened " << fake.path();
    for (const auto& p : pieces) {
        fake.poll_host();
        fake.recorded_bytes(p.bytes, now_ns());
        sleep_ns(gap_ns);
    }
    sleep_ns(300 * kMs);
}

std::vector<rig::imu_sample_t> run_raw(ImuKind kind,
                                       const std::string& file,
                                       double rate_hz,
                                       rig::health_t* last_health = nullptr) {
    TestRig tr;
    const Bytes data = read_file(file);
    EXPECT_FALSE(data.empty()) << file;
    const bool xs = kind == ImuKind::kXsens;
    ImuFake fake(xs ? tr.mti_link : tr.vn_link, {.kind = kind, .raw_mode = true});
    auto cfg = tr.config(false, xs, !xs);
    if (!xs) cfg.vn100.rate_hz = rate_hz;  // the field log is 10 Hz
    DaemonThread d;
    d.start(cfg);
    // Ten times the recorded pace: the pieces are whole frames, the pace does not matter.
    play(fake,
         emulate::split_raw_stream(
             data, xs ? emulate::RawStream::kXbus : emulate::RawStream::kVn100, rate_hz),
         static_cast<int64_t>(1e8 / rate_hz));
    d.stop();
    const auto log = read_log_dir(tr.log_dir);
    if (last_health) {
        const auto hs = decode_events<rig::health_t>(log, channels::kHealth);
        if (!hs.empty()) *last_health = hs.back();
    }
    return decode_events<rig::imu_sample_t>(log, xs ? channels::kImuMti30 : channels::kImuVn100);
}

// The MTData2 frames of a raw Xbus file and their decoded samples, as rigdecode makes them.
struct XbusRef {
    std::vector<Bytes> frames;
    std::vector<xbus::ImuSample> samples;
};
XbusRef xbus_reference(const Bytes& data) {
    XbusRef r;
    xbus::Framer f;
    f.feed(data);
    xbus::FrameView v;
    xbus::MtData2 m{};
    while (f.next(v)) {
        if (v.mid != xbus::mid::kMtData2) continue;
        if (xbus::decode_mtdata2(v.payload, m) != xbus::Mtdata2Status::kOk) continue;
        r.frames.emplace_back(v.frame.begin(), v.frame.end());
        r.samples.push_back(xbus::to_imu_sample(m));
    }
    return r;
}

// Each logged message checks whole against its own frame (lcm/imu_integrity.hpp); a byte of the
// frame flipped breaks the frame, a field changed no longer matches it.
void expect_integrity(const std::vector<rig::imu_sample_t>& log) {
    for (size_t i = 0; i < log.size(); ++i) {
        rig::imu_sample_t m = log[i];
        EXPECT_EQ(lcmmsg::check_imu_raw(m), lcmmsg::RawVerdict::kWhole) << i;
        m.raw[m.raw.size() / 2] ^= 0x10;
        EXPECT_EQ(lcmmsg::check_imu_raw(m), lcmmsg::RawVerdict::kBadFrame) << i;
        m = log[i];
        m.gyro_radps[i % 3] = std::nextafter(m.gyro_radps[i % 3], 1e9);
        EXPECT_EQ(lcmmsg::check_imu_raw(m), lcmmsg::RawVerdict::kMismatch) << i;
        m = log[i];
        m.accel_clip[i % 3] = !m.accel_clip[i % 3];
        EXPECT_EQ(lcmmsg::check_imu_raw(m), lcmmsg::RawVerdict::kMismatch) << i;
    }
}

void expect_xbus_decoded(const std::vector<rig::imu_sample_t>& log, const XbusRef& ref) {
    ASSERT_EQ(log.size(), ref.frames.size());
    expect_integrity(log);
    for (size_t i = 0; i < log.size(); ++i) {
        const auto& m = log[i];
        const auto& s = ref.samples[i];
        ASSERT_EQ(Bytes(m.raw.begin(), m.raw.end()), ref.frames[i]) << i;
        EXPECT_EQ(m.device, int8_t{rig::imu_sample_t::DEVICE_MTI30});
        EXPECT_EQ(m.packet_counter, s.packet_counter) << i;
        EXPECT_EQ(m.status, static_cast<int32_t>(s.status_word)) << i;
        EXPECT_EQ(m.device_time_ns, int64_t{s.sample_time_fine} * 100'000) << i;
        for (size_t k = 0; k < 3; ++k) {
            // Same decoder, same doubles: exact.
            EXPECT_EQ(m.gyro_radps[k], s.rate_of_turn_radps[k]) << i;
            EXPECT_EQ(m.accel_mps2[k], s.acceleration_mps2[k]) << i;
            EXPECT_EQ(m.gyro_clip[k], s.gyro_clip[k]) << i;
            EXPECT_EQ(m.accel_clip[k], s.accel_clip[k]) << i;
        }
    }
}

// output.golden: blocks of "Name:" then indented values ("  43398", "  X:-0.017").
struct GoldenSample {
    long packet_counter = -1;
    double acc[3]{}, gyro[3]{};
};
std::vector<GoldenSample> read_golden(const std::string& file) {
    std::ifstream in(file);
    std::vector<GoldenSample> out;
    std::string line, section;
    int axis = 0;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        if (line[0] != ' ') {
            section = line;
            axis = 0;
            if (section.rfind("PacketCounter", 0) == 0) out.emplace_back();
            continue;
        }
        if (out.empty()) continue;
        const auto colon = line.find(':');
        const double v =
            std::strtod(line.c_str() + (colon == std::string::npos ? 0 : colon + 1), nullptr);
        if (section.rfind("PacketCounter", 0) == 0)
            out.back().packet_counter = std::lround(v);
        else if (section.rfind("Acceleration", 0) == 0 && axis < 3)
            out.back().acc[axis++] = v;
        else if (section.rfind("RateOfTurn", 0) == 0 && axis < 3)
            out.back().gyro[axis++] = v;
    }
    return out;
}

TEST(RigdCaptures, XsensFloat32CaptureLoggedAsDecoded) {
    const std::string file = kData + "xsens-mtig710-float32/output.bin";
    const auto log = run_raw(ImuKind::kXsens, file, 100.0);
    const auto ref = xbus_reference(read_file(file));
    ASSERT_EQ(ref.frames.size(), 100u) << "test/data/imu/PROVENANCE.md: 100 MTData2 messages";
    expect_xbus_decoded(log, ref);
    // The publisher's decoder printed float32 values widened to double: the log holds the
    // same floats widened the same way (1e-12 only absorbs the decimal printing).
    const auto golden = read_golden(kData + "xsens-mtig710-float32/output.golden");
    ASSERT_EQ(golden.size(), log.size());
    for (size_t i = 0; i < log.size(); ++i) {
        EXPECT_EQ(log[i].packet_counter, golden[i].packet_counter) << i;
        for (size_t k = 0; k < 3; ++k) {
            EXPECT_NEAR(log[i].accel_mps2[k], golden[i].acc[k], 1e-12) << i;
            EXPECT_NEAR(log[i].gyro_radps[k], golden[i].gyro[k], 1e-12) << i;
        }
    }
}

TEST(RigdCaptures, XsensFixedPointCaptureLoggedAsDecoded) {
    const std::string file = kData + "xsens-mtig710-fp1220/output.bin";
    const auto log = run_raw(ImuKind::kXsens, file, 100.0);
    const auto ref = xbus_reference(read_file(file));
    ASSERT_EQ(ref.frames.size(), 100u);
    expect_xbus_decoded(log, ref);
}

// The VN-100 packets, alone and inside the logger's SD file (its text records and NMEA
// between packets are real garbage to the lexer): all 99 CRC-valid packets, decoded.
void expect_vn_capture(const std::string& file, bool with_garbage) {
    rig::health_t health{};
    const auto log = run_raw(ImuKind::kVn100, file, 10.0, &health);
    std::vector<Bytes> frames;
    std::vector<vn100::ImuSample> samples;
    vn100::Framer f;
    vn100::Packet p{};
    tumble::feed_all(f, read_file(file), [&](const vn100::Frame& fr) {
        if (fr.kind != vn100::FrameKind::kBinary) return;
        if (vn100::decode_packet(fr.bytes, p) != vn100::DecodeStatus::kOk) return;
        frames.emplace_back(fr.bytes.begin(), fr.bytes.end());
        samples.push_back(vn100::to_sample(p));
    });
    ASSERT_EQ(frames.size(), 99u) << "test/data/imu/PROVENANCE.md: 99 CRC-valid packets";
    ASSERT_EQ(log.size(), frames.size());
    expect_integrity(log);
    for (size_t i = 0; i < log.size(); ++i) {
        ASSERT_EQ(Bytes(log[i].raw.begin(), log[i].raw.end()), frames[i]) << i;
        EXPECT_EQ(log[i].device, int8_t{rig::imu_sample_t::DEVICE_VN100});
        for (size_t k = 0; k < 3; ++k) {
            EXPECT_EQ(log[i].gyro_radps[k], static_cast<double>(samples[i].angular_rate_radps[k]));
            EXPECT_EQ(log[i].accel_mps2[k], static_cast<double>(samples[i].accel_mps2[k]));
        }
        EXPECT_EQ(log[i].status, samples[i].sens_sat);
    }
    const auto* h = find_device(health, "vn100");
    ASSERT_NE(h, nullptr);
    // health frames counts every frame the lexer found: the NMEA sentences of the logger's
    // GPS carry valid checksums and are frames too (ASCII), hence >= for the field log.
    if (!with_garbage) {
        EXPECT_EQ(h->frames, 99);
    } else {
        EXPECT_GE(h->frames, 99);
        EXPECT_GT(h->resync_bytes, 1000) << "the logger's text was skipped and counted";
    }
}

TEST(RigdCaptures, Vn100PacketsLoggedAsDecoded) {
    expect_vn_capture(kData + "vn100-field-log/F00294_vn100_packets_only.bin", false);
}

TEST(RigdCaptures, Vn100FieldLogWithLoggerTextLosesNoPacket) {
    expect_vn_capture(kData + "vn100-field-log/F00294", true);
}

// The capture's device answering configuration with an MTi-G-710 id (07700xxx is an
// assumption of the 700 series' family code; any non-10-series id behaves the same).
// The mti30 states health reported during the run.
std::set<std::string> run_foreign_id(bool require_mti10, size_t* frames_logged) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    ImuFakeParams p{.kind = ImuKind::kXsens};
    p.xsens.device_id = 0x07700123;
    ImuFake fake(tr.mti_link, p);
    auto cfg = tr.config(false, true, false);
    cfg.mti30.require_mti10_id = require_mti10;
    DaemonThread d;
    d.start(cfg);
    const Bytes data = read_file(kData + "xsens-mtig710-float32/output.bin");
    const auto pieces = emulate::split_raw_stream(data, emulate::RawStream::kXbus, 100.0);
    const int64_t end = now_ns() + 2500 * kMs;
    size_t i = 0;
    while (now_ns() < end) {
        fake.poll_host();
        fake.recorded_bytes(pieces[i++ % pieces.size()].bytes, now_ns());
        sleep_ns(10 * kMs);
    }
    d.stop();
    tap.stop();
    *frames_logged = fake.sent().size();
    std::set<std::string> states;
    for (const auto& h : tap.decoded<rig::health_t>(channels::kHealth))
        if (const auto* dv = find_device(h, "mti30")) states.insert(dv->state_name);
    return states;
}

TEST(RigdCaptures, ForeignXsensIdRefusedByDefaultDrivenWithTheKeyOff) {
    size_t frames = 0;
    const auto refused = run_foreign_id(true, &frames);
    EXPECT_TRUE(refused.count("wrong-device"));
    EXPECT_FALSE(refused.count("streaming"));
    const auto driven = run_foreign_id(false, &frames);
    EXPECT_TRUE(driven.count("streaming"));
    EXPECT_FALSE(driven.count("wrong-device"));
    EXPECT_GT(frames, 100u);
}

}  // namespace
