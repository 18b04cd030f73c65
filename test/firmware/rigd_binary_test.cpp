// The real rigd binary (TUMBLE_BINARY_DIR/firmware/rigd) against the fakes: SIGTERM flushes
// and closes the log, which reads whole to its last event; --check-config on the deployed
// example. And the benchmark (disabled by default; docs/rigd.md "Figures"):
//   RIGD_BENCH_S=20 RIGD_BENCH_IMU_HZ=400 RIGD_BENCH_SCALE=1 RIGD_BENCH_ROUNDS=2
//     build/test/rigd_binary_test --gtest_also_run_disabled_tests --gtest_filter='*Bench*'
// (one command line): MSOP read per datagram (rs16.batch_period_s = 0) and batched (the
// default) in alternating rounds, so both see the same machine load; the CPU ratio is printed.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include "lcm/channels.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rigd_fakes.hpp"

extern char** environ;

namespace {

using namespace rigd_test;

const std::string kRigd = TUMBLE_BINARY_DIR "/firmware/rigd";

// A TOML config for the fakes of `tr` (the same settings as TestRig::config).
// batch_period_s < 0: rigd's default.
std::string toml_for(const TestRig& tr, double imu_hz, double batch_period_s = -1) {
    const int baud = imu_hz > 100 ? 921600 : 115200;
    std::string s;
    s += "health_period_s = 0.2\n";
    s += "[rs16]\nlidar_address = \"127.0.0.1\"\nbind_address = \"127.0.0.1\"\n";
    s += "msop_port = " + std::to_string(tr.msop_port) +
         "\ndifop_port = " + std::to_string(tr.difop_port) +
         "\nucwp_port = " + std::to_string(tr.ucwp_port) + "\n";
    if (batch_period_s >= 0) s += "batch_period_s = " + std::to_string(batch_period_s) + "\n";
    for (const auto& [name, link] :
         {std::pair{"mti30", tr.mti_link}, std::pair{"vn100", tr.vn_link}}) {
        s += std::string("[") + name + "]\ndevice = \"" + link.string() + "\"\n";
        s += "baud = " + std::to_string(baud) + "\n";
        s += std::string("[rig.") + name + "]\nrate_hz = " + std::to_string(imu_hz) + "\n";
    }
    s += "[lcm]\nurl = \"" + tr.lcm_url + "\"\n";
    s += "[log]\ndir = \"" + tr.log_dir.string() + "\"\nsync_period_s = 0.2\n";
    s += "[can]\nenabled = false\n[watchdog]\nenabled = false\n";
    return s;
}

pid_t spawn(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = -1;
    if (::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
    return pid;
}

int wait_exit(pid_t pid, int64_t limit_ns) {
    const int64_t end = now_ns() + limit_ns;
    int status = 0;
    while (now_ns() < end) {
        if (::waitpid(pid, &status, WNOHANG) == pid)
            return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        sleep_ns(10 * kMs);
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    return -1;
}

TEST(RigdBinary, CheckConfigAcceptsTheDeployedExample) {
    const pid_t pid =
        spawn({kRigd, "--check-config", TUMBLE_TEST_DATA "/../../firmware/deploy/rigd.toml"});
    ASSERT_GT(pid, 0);
    EXPECT_EQ(wait_exit(pid, 10 * kSec), 0);
}

// Runs the binary against the fakes for `seconds`, then SIGTERM. Returns its exit code.
struct BinaryRun {
    TestRig tr;
    std::filesystem::path stats = tr.dir.path / "stats.json";
    int rc = -1;
    size_t msop = 0, mti = 0, vn = 0;
    std::vector<Bytes> msop_sent, mti_sent, vn_sent;

    void run(double seconds, double imu_hz, double scale, double batch_period_s = -1) {
        const auto cfg_path = tr.dir.path / "rigd.toml";
        std::ofstream(cfg_path) << toml_for(tr, imu_hz, batch_period_s);
        ImuFake mti_fake(tr.mti_link, {.kind = ImuKind::kXsens});
        ImuFake vn_fake(tr.vn_link, {.kind = ImuKind::kVn100});
        const pid_t pid = spawn({kRigd, "--config", cfg_path, "--stats", stats});
        ASSERT_GT(pid, 0);
        ASSERT_TRUE(wait_bound(tr.msop_port, 5 * kSec));
        LidarFake lidar(tr.msop_port, tr.difop_port);
        RigFake fake({.scale = scale, .imu_hz = imu_hz}, &lidar, &mti_fake, &vn_fake);
        fake.start();
        sleep_ns(static_cast<int64_t>(seconds * 1e9));
        fake.stop();
        sleep_ns(200 * kMs);
        ::kill(pid, SIGTERM);
        rc = wait_exit(pid, 10 * kSec);
        msop_sent = lidar.msop_sent();
        mti_sent = mti_fake.sent();
        vn_sent = vn_fake.sent();
    }
};

// One number from rigd's --stats JSON ("key": value).
double stat(const std::string& json, const std::string& key) {
    const auto at = json.find("\"" + key + "\":");
    if (at == std::string::npos) return -1;
    return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

TEST(RigdBinary, SigtermFlushesAndClosesTheLog) {
    BinaryRun r;
    r.run(1.5, 100.0, 1.0);
    ASSERT_EQ(r.rc, 0) << "rigd exits 0 on SIGTERM";
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(r.tr.log_dir))
        files.push_back(e.path());
    ASSERT_EQ(files.size(), 1u);
    bool whole = false;
    const auto log = read_log(files[0], &whole);
    EXPECT_TRUE(whole) << "the file ends with a whole event";
    ASSERT_FALSE(log.empty());
    // Everything sent up to the signal is in it (the ring was drained before the close).
    std::vector<Bytes> msop;
    for (const auto& m : decode_events<rig::lidar_packet_t>(log, channels::kRs16Msop))
        msop.push_back(m.data);
    EXPECT_EQ(msop, r.msop_sent);
    std::vector<Bytes> mti;
    for (const auto& m : decode_events<rig::imu_sample_t>(log, channels::kImuMti30))
        mti.emplace_back(m.raw.begin(), m.raw.end());
    EXPECT_EQ(mti, r.mti_sent);
    const Bytes js = read_file(r.stats);
    const std::string json(js.begin(), js.end());
    EXPECT_EQ(stat(json, "log_events"), static_cast<double>(log.size()));
    EXPECT_EQ(stat(json, "log_dropped"), 0.0);
}

double env_or(const char* name, double dflt) {
    const char* v = std::getenv(name);
    return v ? std::strtod(v, nullptr) : dflt;
}

// The benchmark: full sensor rate (RS-16 750 MSOP/s, both IMUs at RIGD_BENCH_IMU_HZ, SAAVE
// on), rigd's CPU time per second of data, peak RSS, loop wake-ups and receipt-to-publish
// latency from its --stats, and whether anything was lost (log against what was sent).
// Rounds alternate MSOP per datagram (batch_period_s = 0, the old loop) and batched.
TEST(RigdBinary, DISABLED_Bench) {
    const double seconds = env_or("RIGD_BENCH_S", 10.0);
    const double imu_hz = env_or("RIGD_BENCH_IMU_HZ", 100.0);
    const double scale = env_or("RIGD_BENCH_SCALE", 1.0);
    const int rounds = static_cast<int>(env_or("RIGD_BENCH_ROUNDS", 1.0));
    double cpu[2] = {0, 0};
    for (int round = 0; round < 2 * rounds; ++round) {
        const bool batched = round % 2 == 1;
        BinaryRun r;
        r.run(seconds, imu_hz, scale, batched ? -1.0 : 0.0);
        ASSERT_EQ(r.rc, 0);
        const auto log = read_log_dir(r.tr.log_dir);
        const size_t msop = decode_events<rig::lidar_packet_t>(log, channels::kRs16Msop).size();
        const size_t mti = decode_events<rig::imu_sample_t>(log, channels::kImuMti30).size();
        const size_t vn = decode_events<rig::imu_sample_t>(log, channels::kImuVn100).size();
        const Bytes js = read_file(r.stats);
        const std::string json(js.begin(), js.end());
        const double data_s = stat(json, "wall_s");
        cpu[batched] += stat(json, "cpu_s") / data_s / rounds;
        std::printf(
            "bench %s, imu %.0f Hz x%.1f for %.1f s: sent msop %zu mti %zu vn %zu, "
            "logged %zu %zu %zu (lost %zd)\n  cpu %.4f of a core, %.0f wake-ups/s, "
            "max RSS %.1f MiB\n  %s\n",
            batched ? "MSOP batched" : "MSOP per datagram",
            imu_hz,
            scale,
            seconds,
            r.msop_sent.size(),
            r.mti_sent.size(),
            r.vn_sent.size(),
            msop,
            mti,
            vn,
            static_cast<ssize_t>(r.msop_sent.size() + r.mti_sent.size() + r.vn_sent.size()) -
                static_cast<ssize_t>(msop + mti + vn),
            stat(json, "cpu_s") / data_s,
            stat(json, "wakeups") / data_s,
            stat(json, "max_rss_kib") / 1024.0,
            json.c_str());
        EXPECT_EQ(msop, r.msop_sent.size());
        EXPECT_EQ(mti, r.mti_sent.size());
        EXPECT_EQ(vn, r.vn_sent.size());
    }
    std::printf(
        "cpu per datagram %.4f, batched %.4f of a core: batched / per datagram = %.2f "
        "(%d round(s) each, alternating)\n",
        cpu[0],
        cpu[1],
        cpu[0] > 0 ? cpu[1] / cpu[0] : 0.0,
        rounds);
}

}  // namespace
