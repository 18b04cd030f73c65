// rigd against faulty fakes over real transports: foreign and wrong-size datagrams, a serial
// unplug and replug, garbage and corrupted frames, a device that never answers, a full disk.
#include <sys/mount.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "lcm/channels.hpp"
#include "rig/health_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rigd_fakes.hpp"
#include "rs16/scan.hpp"

namespace {

using namespace rigd_test;

std::vector<Bytes> raws(const std::vector<rig::imu_sample_t>& v) {
    std::vector<Bytes> out;
    for (const auto& m : v) out.emplace_back(m.raw.begin(), m.raw.end());
    return out;
}

// The last health of a device that satisfies pred, waiting up to limit_ns.
template <typename Pred>
bool wait_device(LcmTap& tap, const std::string& name, Pred pred, int64_t limit_ns) {
    return tap.wait_for<rig::health_t>(
        channels::kHealth,
        [&](const rig::health_t& h) {
            const auto* d = find_device(h, name);
            return d && pred(*d);
        },
        limit_ns);
}

// Datagrams from another host, and of the wrong size, are dropped and counted in health;
// every good one still arrives.
TEST(RigdFaults, ForeignAndWrongSizeDatagramsDroppedAndCounted) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    DaemonThread d;
    d.start(tr.config(true, false, false));
    ASSERT_TRUE(wait_bound(tr.msop_port));
    LidarFake good(tr.msop_port, tr.difop_port, "127.0.0.1");
    LidarFake foreign(tr.msop_port, tr.difop_port, "127.0.0.2");
    constexpr int kGood = 200, kForeign = 50, kShort = 30;
    for (int i = 0; i < kGood; ++i) {
        good.send_msop(static_cast<uint32_t>(i));
        if (i < kForeign) foreign.send_msop(static_cast<uint32_t>(1000 + i));
        if (i < kShort) {
            const auto p = LidarFake::msop(static_cast<uint32_t>(2000 + i));
            good.send_to(tr.msop_port, std::span<const uint8_t>(p.data(), 1000));  // not 1248
        }
        sleep_ns(kMs);
    }
    const bool counted = wait_device(
        tap,
        "rs16",
        [](const rig::device_health_t& h) { return h.drops == kForeign + kShort; },
        2 * kSec);
    d.stop();
    tap.stop();
    EXPECT_TRUE(counted) << "health rs16.drops never reached " << kForeign + kShort;
    const auto log =
        decode_events<rig::lidar_packet_t>(read_log_dir(tr.log_dir), channels::kRs16Msop);
    ASSERT_EQ(log.size(), static_cast<size_t>(kGood));
    for (size_t i = 0; i < log.size(); ++i) {
        ASSERT_EQ(log[i].data, good.msop_sent()[i]);
        ASSERT_EQ(log[i].src_ip, static_cast<int32_t>(0x7F000001));
    }
    EXPECT_EQ(d.stats().msop, static_cast<uint64_t>(kGood));
}

// Lost MSOP (header times 3 packets apart): rigd decides the gap once and carries it in the
// message (lidar_packet_t.continuity, missing_before), the same count its health gives.
TEST(RigdFaults, LostPacketsAreJudgedByRigdAndCarried) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    DaemonThread d;
    d.start(tr.config(true, false, false));
    ASSERT_TRUE(wait_bound(tr.msop_port));
    LidarFake lidar(tr.msop_port, tr.difop_port, "127.0.0.1");
    std::vector<uint32_t> sent;
    for (uint32_t i = 0; i < 40; ++i) {
        if (i >= 20 && i < 23) continue;  // lost on the way
        lidar.send_msop(i);
        sent.push_back(i);
        sleep_ns(kMs);
    }
    const bool counted = wait_device(
        tap, "rs16", [](const rig::device_health_t& h) { return h.gaps == 3; }, 2 * kSec);
    d.stop();
    tap.stop();
    EXPECT_TRUE(counted) << "health rs16.gaps never reached 3";
    const auto log =
        decode_events<rig::lidar_packet_t>(read_log_dir(tr.log_dir), channels::kRs16Msop);
    ASSERT_EQ(log.size(), sent.size());
    for (size_t k = 0; k < log.size(); ++k) {
        const auto want = k == 0          ? rs16::Continuity::kFirst
                          : sent[k] == 23 ? rs16::Continuity::kGap
                                          : rs16::Continuity::kNext;
        EXPECT_EQ(log[k].continuity, static_cast<int8_t>(want)) << "packet " << sent[k];
        EXPECT_EQ(log[k].missing_before, sent[k] == 23 ? 3 : 0) << "packet " << sent[k];
    }
}

// Unplug (master closed, link removed) for 1.5 s, then a fresh, unconfigured device under
// the same path: rigd streams again within 1 s of its return, having configured it anew,
// and health counts the reconnect.
TEST(RigdFaults, SerialUnplugAndReplugStreamsAgainWithinOneSecond) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    ImuFake mti(tr.mti_link, {.kind = ImuKind::kXsens});
    DaemonThread d;
    d.start(tr.config(false, true, false));
    RigFake fake({.rs16 = false}, nullptr, &mti, nullptr);
    fake.start();
    ASSERT_TRUE(wait_device(
        tap,
        "mti30",
        [](const rig::device_health_t& h) { return h.state_name == "streaming"; },
        3 * kSec));
    // Samples stop, and rigd has read them all, before the plug is pulled: bytes still in the
    // pty when its master closes are discarded by the kernel (as a pulled adapter loses its
    // FIFO), and under emulation rigd may run far behind.
    size_t held_at = 0;
    fake.with_lock([&] {
        mti.held = true;
        held_at = mti.sent().size();
    });
    ASSERT_TRUE(wait_published(tap, channels::kImuMti30, held_at));
    size_t before = 0;
    fake.with_lock([&] {
        before = mti.sent().size();
        mti.unplug();
    });
    sleep_ns(1500 * kMs);
    int64_t t_back = 0;
    fake.with_lock([&] {
        mti.replug();
        t_back = now_ns();
    });
    // The first frame rigd receives after the replug, seen on LCM.
    int64_t t_first = 0;
    const int64_t end = t_back + 3 * kSec;
    while (now_ns() < end && !t_first) {
        for (const auto& m : tap.take(channels::kImuMti30))
            if (m.mono_ns > t_back) {
                t_first = m.mono_ns;
                break;
            }
        sleep_ns(5 * kMs);
    }
    const bool reconnect_counted = wait_device(
        tap,
        "mti30",
        [](const rig::device_health_t& h) {
            return h.reconnects >= 1 && h.state_name == "streaming";
        },
        2 * kSec);
    fake.stop();
    EXPECT_TRUE(wait_published(tap, channels::kImuMti30, mti.sent().size()));
    d.stop();
    tap.stop();
    ASSERT_GT(t_first, 0) << "no frame after the replug";
    const double back_s = static_cast<double>(t_first - t_back) * 1e-9;
    std::printf("streaming again %.0f ms after the replug\n", back_s * 1e3);
    EXPECT_LT(back_s, 1.0);
    EXPECT_TRUE(reconnect_counted);
    // Configuration re-applied: the new device was configured with what rigd asks for.
    EXPECT_TRUE(mti.xsens().configured_by_host());
    EXPECT_EQ(mti.xsens().output_configuration().count, 5u);
    EXPECT_GT(mti.sent().size(), before);
    // Every frame sent, before and after, is in the log.
    const auto log =
        raws(decode_events<rig::imu_sample_t>(read_log_dir(tr.log_dir), channels::kImuMti30));
    EXPECT_EQ(log, mti.sent());
}

// Random garbage between frames and corrupted copies of frames: each is counted (resync
// bytes, checksum errors) and no valid frame is lost. Seeded, so the same bytes every run.
TEST(RigdFaults, GarbageAndCorruptFramesCountedNoValidFrameLost) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    ImuFake mti(tr.mti_link, {.kind = ImuKind::kXsens});
    ImuFake vn(tr.vn_link, {.kind = ImuKind::kVn100});
    DaemonThread d;
    d.start(tr.config(false, true, true));
    RigFake fake({.scale = 2.0, .rs16 = false}, nullptr, &mti, &vn);
    std::mt19937 rng(1234);
    uint64_t corrupted = 0, noise_events = 0;
    uint32_t k = 0;
    fake.hook = [&](int64_t) {
        if (!mti.host_seen() || !vn.host_seen() || rng() % 4 != 0) return;
        ++noise_events;
        Bytes junk(1 + rng() % 40);
        for (auto& b : junk) b = static_cast<uint8_t>(rng());
        // A sync byte now and then, so the lexers see false starts too.
        if (rng() % 2) junk[0] = 0xFA;
        mti.write_noise(junk);
        vn.write_noise(junk);
        if (rng() % 3 == 0) {
            // A frame with one byte flipped after the header: its checksum fails.
            Bytes f(256);
            const Bytes p = xsens_recorded(60000 + k, 100.0);
            f.resize(xbus::encode_frame(xbus::mid::kMtData2, p, f));
            f[4 + rng() % (f.size() - 5)] ^= static_cast<uint8_t>(1 + rng() % 255);
            mti.write_noise(f);
            Bytes v = vn_recorded(60000 + k++, 100.0);
            v[8 + rng() % (v.size() - 9)] ^= static_cast<uint8_t>(1 + rng() % 255);
            vn.write_noise(v);
            ++corrupted;
        }
    };
    fake.start();
    sleep_ns(2500 * kMs);
    fake.stop();
    // Everything sent has reached LCM (a frame behind a false start in the last junk comes
    // out once the line has been quiet for the partial-frame timeout), then one more health.
    EXPECT_TRUE(wait_published(tap, channels::kImuMti30, mti.sent().size()));
    EXPECT_TRUE(wait_published(tap, channels::kImuVn100, vn.sent().size()));
    sleep_ns(300 * kMs);
    d.stop();
    tap.stop();
    ASSERT_GT(corrupted, 20u);
    const auto log = read_log_dir(tr.log_dir);
    EXPECT_EQ(raws(decode_events<rig::imu_sample_t>(log, channels::kImuMti30)), mti.sent());
    EXPECT_EQ(raws(decode_events<rig::imu_sample_t>(log, channels::kImuVn100)), vn.sent());
    EXPECT_GT(mti.sent().size(), 300u);
    const auto hs = decode_events<rig::health_t>(log, channels::kHealth);
    ASSERT_FALSE(hs.empty());
    for (const char* name : {"mti30", "vn100"}) {
        const auto* h = find_device(hs.back(), name);
        ASSERT_NE(h, nullptr);
        // Every corrupted frame fails its checksum (a flip can also land in the length byte,
        // a length error, which checksum_errors includes).
        EXPECT_GE(h->checksum_errors, static_cast<int64_t>(corrupted) * 9 / 10) << name;
        EXPECT_GT(h->resync_bytes, static_cast<int64_t>(noise_events)) << name;
        std::printf("%s: %lld checksum errors (%llu corrupted sent), %lld resync bytes\n",
                    name,
                    static_cast<long long>(h->checksum_errors),
                    static_cast<unsigned long long>(corrupted),
                    static_cast<long long>(h->resync_bytes));
    }
}

// A device that never answers: rigd retries each command, backs off between rounds with a
// growing delay, and health says "no-answer-backoff".
TEST(RigdFaults, DeviceThatNeverAnswersIsRetriedWithBackoff) {
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    ImuFakeParams p{.kind = ImuKind::kXsens};
    p.xsens.answer_config = false;
    p.xsens.start_in_measurement = false;  // and sends nothing
    ImuFake mti(tr.mti_link, p);
    auto cfg = tr.config(false, true, false);
    cfg.mti30.config_retries = 3;
    cfg.mti30.retry_period_s = 0.05;
    cfg.mti30.backoff_max_s = 0.8;
    DaemonThread d;
    d.start(cfg);
    RigFake fake({.rs16 = false}, nullptr, &mti, nullptr);
    fake.start();
    const bool backoff_seen = wait_device(
        tap,
        "mti30",
        [](const rig::device_health_t& h) { return h.state_name == "no-answer-backoff"; },
        3 * kSec);
    sleep_ns(2000 * kMs);
    fake.stop();
    d.stop();
    tap.stop();
    EXPECT_TRUE(backoff_seen);
    std::vector<int64_t> t;
    for (const auto& c : mti.host_commands())
        if (c.mid == xbus::mid::kGoToConfig) t.push_back(c.t_ns);
    // Rounds of 3 tries 50 ms apart, separated by back-offs of 0.1, 0.2, 0.4, 0.8 s (the
    // first is twice the retry period, doubling up to backoff_max_s).
    ASSERT_GE(t.size(), 9u) << "at least three rounds of three tries";
    std::vector<double> gaps_s;
    for (size_t i = 1; i < t.size(); ++i)
        gaps_s.push_back(static_cast<double>(t[i] - t[i - 1]) * 1e-9);
    // The times are when the fake read each command, and the fake's thread can stall on a
    // loaded machine (under qemu by tens of ms): one stall lengthens one gap and shortens the
    // next. So each rule may be broken by the gaps around one stall, never more: a wrong retry
    // period or back-off breaks it at every round.
    int rounds = 1;
    double prev_backoff = 0.0, max_backoff = 0.0;
    std::vector<std::string> broken;
    for (double g : gaps_s) {
        if (g < 0.075) {
            if (!(g > 0.03)) broken.push_back("retry gap " + std::to_string(g) + " s < 0.03");
            continue;
        }
        ++rounds;
        // Scheduling slack of 40 ms either way on a shared machine.
        if (!(g + 0.04 >= prev_backoff))
            broken.push_back("back-off shrank to " + std::to_string(g));
        if (!(g <= 0.8 + 0.05 + 0.05)) broken.push_back("back-off " + std::to_string(g) + " > max");
        prev_backoff = g;
        max_backoff = std::max(max_backoff, g);
    }
    std::string all;
    for (const auto& b : broken) all += b + "; ";
    EXPECT_LE(broken.size(), 2u) << all;
    EXPECT_GE(rounds, 3);
    EXPECT_GT(max_backoff, 0.3) << "the back-off grew";
}

// A full disk under the log: streaming goes on, health says "disk-full".
TEST(RigdFaults, FullDiskKeepsStreamingAndSaysDiskFull) {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a small tmpfs as the log dir";
    TestRig tr;
    const std::string opts = "size=256k";
    if (::mount("tmpfs", tr.log_dir.c_str(), "tmpfs", 0, opts.c_str()) != 0)
        GTEST_SKIP() << "cannot mount a tmpfs (" << std::strerror(errno)
                     << "): no CAP_SYS_ADMIN in this container";
    struct Unmount {
        std::string dir;
        ~Unmount() { ::umount2(dir.c_str(), MNT_DETACH); }
    } unmount{tr.log_dir};
    LcmTap tap(tr.lcm_url);
    ImuFake mti(tr.mti_link, {.kind = ImuKind::kXsens});
    auto cfg = tr.config(true, true, false);
    cfg.log.sync_period_s = 0.05;
    DaemonThread d;
    d.start(cfg);
    ASSERT_TRUE(wait_bound(tr.msop_port));
    LidarFake lidar(tr.msop_port, tr.difop_port);
    RigFake fake({}, &lidar, &mti, nullptr);
    fake.start();
    // 256 KiB hold about 0.2 s of the stream.
    const bool full = tap.wait_for<rig::health_t>(
        channels::kHealth,
        [](const rig::health_t& h) { return h.log_state == "disk-full"; },
        4 * kSec);
    sleep_ns(1000 * kMs);  // streaming on after the disk filled
    // Health while the fake still streams: one published after it stops can already say
    // the MTi-30 went stale (0.2 s), a race under load (seen under ASan).
    const auto hs = tap.decoded<rig::health_t>(channels::kHealth);
    fake.stop();
    sleep_ns(200 * kMs);
    d.stop();
    tap.stop();
    EXPECT_TRUE(full);
    EXPECT_EQ(d.stats().log_state, "disk-full");
    EXPECT_EQ(tap.take(channels::kRs16Msop).size(), lidar.msop_sent().size());
    EXPECT_EQ(tap.take(channels::kImuMti30).size(), mti.sent().size());
    ASSERT_FALSE(hs.empty());
    EXPECT_FALSE(hs.back().logging);
    // Some health message after the disk filled says: not logging, the MTi-30 streaming. (The
    // last one alone can catch a reconfiguration when a loaded machine stalls the fake for
    // more than the 0.2 s staleness limit.)
    bool streaming_while_full = false;
    for (const auto& m : hs) {
        const auto* h = find_device(m, "mti30");
        if (!m.logging && m.log_state == "disk-full" && h && h->state_name == "streaming")
            streaming_while_full = true;
    }
    EXPECT_TRUE(streaming_while_full);
}

}  // namespace
