// A live rigd fed a run through rigreplay's fakes (tools/bench: loopback UDP, ptys) and rigd's
// replay of the same run folder (run.lcm) agree event for event on what the sensors sent and
// what rigd decided of it: the same MSOP payloads in order with the same sequence numbers,
// header times and continuity verdicts, the same IMU frames, the same calibration; the times
// differ by the one offset between this machine's clock and the recording's, to within the
// sync error (docs/rigd.md "Replay").
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "io/lcm_log.hpp"
#include "lcm/channels.hpp"
#include "lcm/decode.hpp"
#include "lcm/schema.hpp"
#include "rig/imu_sample_t.hpp"

namespace {

using namespace tumble;
namespace fs = std::filesystem;

struct Log {
    std::vector<rig::lidar_packet_t> msop;
    std::vector<std::vector<uint8_t>> mti, vn;
    std::vector<rig::calibration_t> cal;
};

Log read(const fs::path& path) {
    Log l;
    io::LogReader r;
    EXPECT_TRUE(r.open(path.string())) << path;
    io::LogEvent e;
    while (r.next(e)) {
        if (e.channel == channels::kRs16Msop) {
            rig::lidar_packet_t m{};
            EXPECT_EQ(lcmmsg::decode_lidar_packet(e.data, m), 2);
            l.msop.push_back(std::move(m));
        } else if (e.channel == channels::kImuMti30 || e.channel == channels::kImuVn100) {
            rig::imu_sample_t m{};
            EXPECT_TRUE(lcmmsg::decode_exact(std::span<const uint8_t>(e.data), m));
            // The fakes re-encode each recorded sample into the output rigd configured, so the
            // frames' bytes differ; the sample (device time, rates, forces) must not.
            std::vector<uint8_t> key(sizeof(int64_t) + 6 * sizeof(double));
            std::memcpy(key.data(), &m.device_time_ns, sizeof(int64_t));
            std::memcpy(key.data() + 8, m.gyro_radps, 3 * sizeof(double));
            std::memcpy(key.data() + 32, m.accel_mps2, 3 * sizeof(double));
            (e.channel == channels::kImuMti30 ? l.mti : l.vn).push_back(std::move(key));
        } else if (e.channel == channels::kCalibration) {
            rig::calibration_t m{};
            EXPECT_EQ(lcmmsg::decode_calibration(e.data, m), 2);
            l.cal.push_back(std::move(m));
        }
    }
    return l;
}

// How many of `live`'s frames appear in `replayed`, in order.
size_t in_order(const std::vector<std::vector<uint8_t>>& live,
                const std::vector<std::vector<uint8_t>>& replayed) {
    size_t j = 0, found = 0;
    for (const auto& f : live) {
        const auto it =
            std::find(replayed.begin() + static_cast<std::ptrdiff_t>(j), replayed.end(), f);
        if (it == replayed.end()) continue;
        j = static_cast<size_t>(it - replayed.begin()) + 1;
        ++found;
    }
    return found;
}

TEST(LiveReplay, LiveRigdAndItsReplayAgree) {
    const std::string bin = TUMBLE_BINARY_DIR;
    const std::string src = fs::path(TUMBLE_TEST_DATA).parent_path().parent_path().string();
    if (std::system("command -v lcm-logger >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "lcm-logger not installed (tools/setup installs it)";
    const fs::path dir = fs::temp_directory_path() / ("tumble_live_" + std::to_string(getpid()));
    fs::remove_all(dir);
    const std::string quiet = " >>" + (dir / "log.txt").string() + " 2>&1";
    fs::create_directories(dir);
    ASSERT_EQ(std::system((bin + "/tools/rigsim/rigsim tigs --seed 21 --duration 3 --lcm --out " +
                           (dir / "run").string() + quiet)
                              .c_str()),
              0);
    ASSERT_EQ(std::system((src + "/tools/bench " + (dir / "run").string() + " --out " +
                           (dir / "bench").string() + " --rigd " + bin + "/firmware/rigd" +
                           " --rigreplay " + bin + "/tools/rigreplay/rigreplay" + quiet)
                              .c_str()),
              0)
        << "tools/bench failed: " << (dir / "log.txt");
    fs::path live_log;
    for (const auto& e : fs::directory_iterator(dir / "bench" / "log")) live_log = e.path();
    const Log live = read(live_log), replay = read(dir / "run" / "run.lcm");

    // Lidar: every datagram, in order, decided alike.
    ASSERT_EQ(live.msop.size(), replay.msop.size());
    std::vector<double> dt_us;
    std::vector<int64_t> offset;
    for (size_t i = 0; i < live.msop.size(); ++i)
        offset.push_back(live.msop[i].recv_ns - replay.msop[i].recv_ns);
    std::nth_element(offset.begin(),
                     offset.begin() + static_cast<std::ptrdiff_t>(offset.size() / 2),
                     offset.end());
    const int64_t clock_offset_ns = offset[offset.size() / 2];
    size_t differ = 0;
    for (size_t i = 0; i < live.msop.size(); ++i) {
        const auto &a = live.msop[i], &b = replay.msop[i];
        differ += a.data != b.data || a.seq != b.seq || a.device_time_ns != b.device_time_ns ||
                  a.continuity != b.continuity || a.missing_before != b.missing_before;
        if (i > live.msop.size() / 2)  // once both sync filters have a second of data
            dt_us.push_back(std::abs(static_cast<double>(a.t_ns - b.t_ns - clock_offset_ns)) *
                            1e-3);
    }
    EXPECT_EQ(differ, 0u) << "MSOP messages that differ in payload, seq, header time or verdict";
    std::sort(dt_us.begin(), dt_us.end());
    const double p99 = dt_us[static_cast<size_t>(0.99 * static_cast<double>(dt_us.size() - 1))];
    std::printf("MSOP: %zu alike; |t_ns(live) - t_ns(replay) - offset| p50 %.1f p99 %.1f us\n",
                live.msop.size(),
                dt_us[dt_us.size() / 2],
                p99);
    EXPECT_LT(p99, 500.0);

    // IMUs: the samples the live rigd got are the replay's, in order (the fakes answer rigd's
    // configuration first, so a live run may start a few samples later).
    EXPECT_EQ(in_order(live.mti, replay.mti), live.mti.size());
    EXPECT_EQ(in_order(live.vn, replay.vn), live.vn.size());
    EXPECT_GT(live.mti.size(), replay.mti.size() * 9 / 10);
    EXPECT_GT(live.vn.size(), replay.vn.size() * 9 / 10);

    // The calibration: the same rig (its publish time aside).
    ASSERT_FALSE(live.cal.empty());
    ASSERT_FALSE(replay.cal.empty());
    rig::calibration_t a = live.cal.back(), b = replay.cal.back();
    a.mono_ns = b.mono_ns = 0;
    std::vector<uint8_t> ea(static_cast<size_t>(a.getEncodedSize())),
        eb(static_cast<size_t>(b.getEncodedSize()));
    a.encode(ea.data(), 0, static_cast<int>(ea.size()));
    b.encode(eb.data(), 0, static_cast<int>(eb.size()));
    EXPECT_TRUE(ea == eb) << "the calibration messages differ";
    fs::remove_all(dir);
}

}  // namespace
