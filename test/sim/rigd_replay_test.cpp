// rigsim's run.lcm is rigd's replay of the run folder (firmware/daemon/replay.hpp): the same
// bytes as `rigd --replay`, the same each time; every time in it is rigd's: t_ns is the true
// instant to within the sync error, recv_ns the true instant plus the modelled latency
// (docs/rigsim.md "One clock and the latency model"; statistics in docs/rigd.md "Replay").
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "daemon/replay.hpp"
#include "io/lcm_log.hpp"
#include "lcm/channels.hpp"
#include "lcm/decode.hpp"
#include "lcm/schema.hpp"
#include "rig/imu_sample_t.hpp"
#include "run.hpp"

using namespace tumble;
using namespace tumble::rigsim;
namespace fs = std::filesystem;

namespace {

std::vector<uint8_t> bytes_of(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct Folder {
    fs::path dir;
    RunOutput out;
    ~Folder() { fs::remove_all(dir); }
};

void make(Folder& f, uint64_t seed, double duration_s, bool sync = true) {
    f.dir = fs::temp_directory_path() /
            ("tumble_replay_" + std::to_string(::getpid()) + "_" + std::to_string(seed));
    fs::remove_all(f.dir);
    RunOptions opt;
    opt.lcm = true;
    opt.sync_device_clocks = sync;
    const Scenario sc = make_tigs(seed, duration_s);
    f.out = simulate_run(sc, opt);
    write_run_folder(f.dir.string(), sc, opt, f.out);
}

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST(RigdReplay, RunLcmIsRigdsReplayByteForByte) {
    Folder f;
    make(f, 11, 2.0);
    const auto run_lcm = bytes_of(f.dir / "run.lcm");
    ASSERT_GT(run_lcm.size(), 100000u);
    // In-process, twice, and the rigd binary as a user runs it.
    for (int k = 0; k < 2; ++k) {
        rigd::ReplayResult r;
        std::string error;
        const fs::path again = f.dir / ("again" + std::to_string(k) + ".lcm");
        ASSERT_TRUE(rigd::replay_run_folder(
            f.dir.string(), (f.dir / "rigd.toml").string(), again.string(), r, error))
            << error;
        EXPECT_TRUE(bytes_of(again) == run_lcm) << k;
        EXPECT_EQ(r.stats.msop, f.out.msop_true_ns.size());
        EXPECT_EQ(r.stats.mti_frames, f.out.mti30_true_ns.size());
        EXPECT_EQ(r.stats.log_dropped, 0u);
    }
    const std::string cmd = std::string(TUMBLE_BINARY_DIR) + "/firmware/rigd --replay " +
                            f.dir.string() + " --out " + (f.dir / "bin").string() + " 2>/dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    EXPECT_TRUE(bytes_of(f.dir / "bin" / "rigd.lcm") == run_lcm);
}

TEST(RigdReplay, TimesAreRigdsNotTheTruth) {
    Folder f;
    make(f, 12, 4.0);
    io::LogReader log;
    ASSERT_TRUE(log.open((f.dir / "run.lcm").string()));
    io::LogEvent e;
    std::vector<rig::lidar_packet_t> msop;
    std::vector<rig::imu_sample_t> mti;
    ASSERT_TRUE(log.next(e));
    EXPECT_EQ(e.channel, channels::kCalibration);  // the log describes its rig first
    while (log.next(e)) {
        if (e.channel == channels::kRs16Msop) {
            rig::lidar_packet_t m{};
            ASSERT_EQ(lcmmsg::decode_lidar_packet(e.data, m), 2);
            msop.push_back(std::move(m));
        } else if (e.channel == channels::kImuMti30) {
            rig::imu_sample_t m{};
            ASSERT_TRUE(lcmmsg::decode_exact(std::span<const uint8_t>(e.data), m));
            mti.push_back(std::move(m));
        }
    }
    ASSERT_EQ(msop.size(), f.out.msop_true_ns.size());
    ASSERT_EQ(mti.size(), f.out.mti30_true_ns.size());
    // After the first second (the sync filter's window filling), per MSOP: t_ns - truth is the
    // sync error, recv_ns - truth the packet's span plus the modelled network latency.
    std::vector<double> sync_us, latency_us;
    for (size_t i = 0; i < msop.size(); ++i) {
        const double truth = static_cast<double>(f.out.msop_true_ns[i]);
        if (truth < static_cast<double>(msop.front().recv_ns) + 1e9) continue;
        sync_us.push_back((static_cast<double>(msop[i].t_ns) - truth) * 1e-3);
        latency_us.push_back((static_cast<double>(msop[i].recv_ns) - truth) * 1e-3);
    }
    std::vector<double> imu_sync_us;
    for (size_t i = 0; i < mti.size(); ++i) {
        const double truth = static_cast<double>(f.out.mti30_true_ns[i]);
        if (truth < static_cast<double>(mti.front().recv_ns) + 1e9) continue;
        imu_sync_us.push_back((static_cast<double>(mti[i].t_ns) - truth) * 1e-3);
    }
    std::printf(
        "MSOP t_ns - truth min %.1f p1 %.1f p50 %.1f max %.1f us; recv_ns - truth p50 %.1f "
        "p99 %.1f us; MTi-30 t_ns - truth min %.1f p50 %.1f max %.1f us\n",
        quantile(sync_us, 0.0),
        quantile(sync_us, 0.01),
        quantile(sync_us, 0.5),
        quantile(sync_us, 1.0),
        quantile(latency_us, 0.5),
        quantile(latency_us, 0.99),
        quantile(imu_sync_us, 0.0),
        quantile(imu_sync_us, 0.5),
        quantile(imu_sync_us, 1.0));
    ASSERT_FALSE(sync_us.empty());
    ASSERT_FALSE(imu_sync_us.empty());
    // What rigd cannot know stays in t_ns: for the RS-16 the switch/NIC/kernel floor (40 us in
    // rigsim), around it once the filter's drift fit has settled (10 us early in the run);
    // for the MTi-30 its processing (0.4 ms), the wait for the USB
    // poll (0-1 ms, nearly the same for a whole sync segment: the two clocks beat slowly) and
    // where the output's average sits in its period. Before rigd subtracted its floors these
    // were 1.475 ms and 10 ms.
    EXPECT_GT(quantile(sync_us, 0.5), 30.0);
    EXPECT_LT(quantile(sync_us, 0.99), 50.0);
    EXPECT_GT(quantile(sync_us, 0.0), 0.0);
    EXPECT_LT(quantile(sync_us, 1.0), 100.0);
    EXPECT_GT(quantile(imu_sync_us, 0.0), -1500.0);
    EXPECT_LT(quantile(imu_sync_us, 1.0), 1500.0);
    // The receipt follows the packet's last firing (1.332 ms after its first) and the wire.
    EXPECT_GT(quantile(latency_us, 0.0), 1332.0);
    EXPECT_LT(quantile(latency_us, 0.5), 1332.0 + 400.0);
}

// The paper's timing (receive stamps alone): the MSOP's t_ns then carries the network
// jitter, which the sync filter removes; the device time is still logged.
TEST(RigdReplay, ReceiveTimingKeepsTheJitter) {
    const auto spread_us = [](bool sync) {
        Folder f;
        make(f, 13, 3.0, sync);
        io::LogReader log;
        EXPECT_TRUE(log.open((f.dir / "run.lcm").string()));
        io::LogEvent e;
        std::vector<double> d;
        size_t k = 0;
        while (log.next(e)) {
            if (e.channel != channels::kRs16Msop) continue;
            rig::lidar_packet_t m{};
            EXPECT_EQ(lcmmsg::decode_lidar_packet(e.data, m), 2);
            EXPECT_NE(m.device_time_ns, 0);
            const double truth = static_cast<double>(f.out.msop_true_ns.at(k++));
            if (truth > static_cast<double>(f.out.msop_true_ns.front()) + 1e9)
                d.push_back((static_cast<double>(m.t_ns) - truth) * 1e-3);
        }
        return quantile(d, 0.95) - quantile(d, 0.05);
    };
    const double synced = spread_us(true), received = spread_us(false);
    std::printf(
        "MSOP t_ns - truth, p5..p95 spread: sync %.1f us, receive %.1f us\n", synced, received);
    EXPECT_LT(synced, 20.0);  // includes the drift fit settling early in the run
    EXPECT_LT(synced, received / 4.0);
    // rigsim's network jitter is exponential, mean 30 us: p5..p95 spans 3 means (88 us).
    EXPECT_GT(received, 60.0);
}

}  // namespace
