// rigd against the fakes over real transports (ptys, loopback UDP, LCM udpm): every MSOP,
// DIFOP and IMU frame sent is in rigd's own log and on LCM, byte for byte, with receive
// stamps monotonic per device, at 1x and 10x the nominal rates.
#include "lcm/channels.hpp"
#include "rig/calibration_t.hpp"
#include "rig/health_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rigd_fakes.hpp"
#include "rs16/difop.hpp"

namespace {

using namespace rigd_test;

// The payloads of a channel's lidar or IMU messages, in order, and their receive stamps.
struct Stream {
    std::vector<Bytes> payloads;
    std::vector<int64_t> recv_ns;
};

Stream lidar_stream(const std::vector<rig::lidar_packet_t>& msgs) {
    Stream s;
    for (const auto& m : msgs) {
        s.payloads.push_back(m.data);
        s.recv_ns.push_back(m.recv_ns);
    }
    return s;
}
Stream imu_stream(const std::vector<rig::imu_sample_t>& msgs) {
    Stream s;
    for (const auto& m : msgs) {
        s.payloads.emplace_back(m.raw.begin(), m.raw.end());
        s.recv_ns.push_back(m.recv_ns);
    }
    return s;
}

void expect_same(const std::vector<Bytes>& sent, const Stream& got, const char* what) {
    ASSERT_EQ(got.payloads.size(), sent.size()) << what;
    size_t mismatch = 0;
    for (size_t i = 0; i < sent.size(); ++i) mismatch += got.payloads[i] != sent[i];
    EXPECT_EQ(mismatch, 0u) << what << ": frames differ from what was sent";
    for (size_t i = 1; i < got.recv_ns.size(); ++i)
        ASSERT_LE(got.recv_ns[i - 1], got.recv_ns[i])
            << what << ": receive stamps go back at " << i;
}

// LCM udpm is UDP multicast: a subscriber whose socket buffer overflows (the test's tap on a
// loaded 2-core machine, at 10x) loses datagrams that rigd did send. What the tap did get
// must still be the sent frames, in order, byte for byte; the loss is bounded (1 %) and
// printed. rigd's own side is checked exactly (its log, and no LCM publish error).
void expect_subsequence(const std::vector<Bytes>& sent,
                        const Stream& got,
                        const char* what,
                        double max_loss) {
    size_t j = 0;
    for (size_t i = 0; i < got.payloads.size(); ++i) {
        while (j < sent.size() && sent[j] != got.payloads[i]) ++j;
        ASSERT_LT(j, sent.size()) << what << ": message " << i << " was not sent (or out of order)";
        ++j;
    }
    const size_t lost = sent.size() - got.payloads.size();
    if (lost) std::printf("%s: the tap lost %zu of %zu\n", what, lost, sent.size());
    EXPECT_LE(static_cast<double>(lost), max_loss * static_cast<double>(sent.size())) << what;
}

void run_streaming(double scale, double seconds) {
    TestRig tr;
    const auto cfg = tr.config(true, true, true);
    LcmTap tap(tr.lcm_url);
    ImuFake mti(tr.mti_link, {.kind = ImuKind::kXsens});
    ImuFake vn(tr.vn_link, {.kind = ImuKind::kVn100});
    DaemonThread d;
    d.start(cfg);
    ASSERT_TRUE(wait_bound(tr.msop_port)) << "rigd did not bind MSOP";
    ASSERT_TRUE(wait_bound(tr.difop_port));
    LidarFake lidar(tr.msop_port, tr.difop_port);
    RigFake fake({.scale = scale}, &lidar, &mti, &vn);
    fake.start();
    sleep_ns(static_cast<int64_t>(seconds * 1e9));
    fake.stop();
    sleep_ns(200 * kMs);  // the last datagrams and frames through rigd and LCM
    ASSERT_EQ(d.stop(), 0);
    sleep_ns(100 * kMs);
    tap.stop();

    // 10 Hz single return is ~750 MSOP/s; allow for the start-up (sockets bound first).
    EXPECT_GT(lidar.msop_sent().size(), static_cast<size_t>(700 * scale * (seconds - 0.3)));
    EXPECT_GT(mti.sent().size(), static_cast<size_t>(100 * scale * (seconds - 0.5)));
    EXPECT_GT(vn.sent().size(), static_cast<size_t>(100 * scale * (seconds - 0.5)));
    EXPECT_TRUE(mti.xsens().configured_by_host()) << "rigd configured the MTi fake";
    EXPECT_TRUE(vn.vn().configured_by_host()) << "rigd configured the VN-100 fake";

    const auto log = read_log_dir(tr.log_dir);
    using rig::imu_sample_t;
    using rig::lidar_packet_t;
    expect_same(lidar.msop_sent(),
                lidar_stream(decode_events<lidar_packet_t>(log, channels::kRs16Msop)),
                "log MSOP");
    expect_same(lidar.difop_sent(),
                lidar_stream(decode_events<lidar_packet_t>(log, channels::kRs16Difop)),
                "log DIFOP");
    expect_same(mti.sent(),
                imu_stream(decode_events<imu_sample_t>(log, channels::kImuMti30)),
                "log MTi-30");
    expect_same(
        vn.sent(), imu_stream(decode_events<imu_sample_t>(log, channels::kImuVn100)), "log VN-100");

    // At 1x the tap keeps up: exact. At 10x see expect_subsequence.
    const auto lcm_check = [&](const std::vector<Bytes>& sent, const Stream& got, const char* w) {
        if (scale <= 1.0)
            expect_same(sent, got, w);
        else
            expect_subsequence(sent, got, w, 0.01);
    };
    lcm_check(lidar.msop_sent(),
              lidar_stream(tap.decoded<lidar_packet_t>(channels::kRs16Msop)),
              "LCM MSOP");
    lcm_check(lidar.difop_sent(),
              lidar_stream(tap.decoded<lidar_packet_t>(channels::kRs16Difop)),
              "LCM DIFOP");
    lcm_check(mti.sent(), imu_stream(tap.decoded<imu_sample_t>(channels::kImuMti30)), "LCM MTi-30");
    lcm_check(vn.sent(), imu_stream(tap.decoded<imu_sample_t>(channels::kImuVn100)), "LCM VN-100");

    // The range resolution rigd decodes with is carried in the calibration (decided once, by
    // rigd): 0 before the first DIFOP, then the DIFOP rule's value (docs/protocols/rs16.md §1.3).
    const auto cals = decode_events<rig::calibration_t>(log, channels::kCalibration);
    ASSERT_FALSE(cals.empty());
    rs16::Difop difop;
    ASSERT_EQ(rs16::decode_difop(lidar.difop_sent().front(), difop), rs16::DecodeStatus::kOk);
    EXPECT_EQ(cals.back().lidar_range_resolution_m, rs16::range_resolution_m(difop));
    for (const auto& c : cals)
        EXPECT_TRUE(c.lidar_range_resolution_m == 0.0 ||
                    c.lidar_range_resolution_m == rs16::range_resolution_m(difop));

    const auto& st = d.stats();
    EXPECT_EQ(st.msop, lidar.msop_sent().size());
    EXPECT_EQ(st.log_dropped, 0u);
    EXPECT_EQ(st.lcm_errors, 0u);
    std::printf(
        "scale %.0fx: %zu MSOP, %zu DIFOP, %zu MTi, %zu VN; latency p50/p99 us: "
        "msop %.0f/%.0f mti %.0f/%.0f vn %.0f/%.0f\n",
        scale,
        lidar.msop_sent().size(),
        lidar.difop_sent().size(),
        mti.sent().size(),
        vn.sent().size(),
        us(st.msop_latency.quantile_ns(0.5)),
        us(st.msop_latency.quantile_ns(0.99)),
        us(st.mti_latency.quantile_ns(0.5)),
        us(st.mti_latency.quantile_ns(0.99)),
        us(st.vn_latency.quantile_ns(0.5)),
        us(st.vn_latency.quantile_ns(0.99)));
}

TEST(RigdStream, EveryFrameInLogAndOnLcmAtNominalRate) { run_streaming(1.0, 2.0); }

TEST(RigdStream, EveryFrameInLogAndOnLcmAtTenTimesTheRate) { run_streaming(10.0, 1.5); }

// Health reports every device streaming once configured, with no anomalies on clean data.
TEST(RigdStream, HealthSaysStreaming) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    ImuFake mti(tr.mti_link, {.kind = ImuKind::kXsens});
    ImuFake vn(tr.vn_link, {.kind = ImuKind::kVn100});
    DaemonThread d;
    d.start(tr.config(true, true, true));
    ASSERT_TRUE(wait_bound(tr.msop_port));
    ASSERT_TRUE(wait_bound(tr.difop_port));
    LidarFake lidar(tr.msop_port, tr.difop_port);
    RigFake fake({}, &lidar, &mti, &vn);
    fake.start();
    const bool all_streaming = tap.wait_for<rig::health_t>(
        channels::kHealth,
        [](const rig::health_t& h) {
            int n = 0;
            for (const auto& dv : h.devices) n += dv.state_name == "streaming";
            return n == 3 && h.log_state == "ok";
        },
        3 * kSec);
    fake.stop();
    d.stop();
    EXPECT_TRUE(all_streaming);
    const auto hs = tap.decoded<rig::health_t>(channels::kHealth);
    ASSERT_FALSE(hs.empty());
    for (const auto& dv : hs.back().devices) {
        EXPECT_EQ(dv.checksum_errors, 0) << dv.name;
        EXPECT_EQ(dv.drops, 0) << dv.name;
        EXPECT_EQ(dv.reconnects, 0) << dv.name;
    }
}

}  // namespace
