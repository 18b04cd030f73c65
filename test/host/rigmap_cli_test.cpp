// The rigmap executable as a user runs it: offline on a synthetic LCM log, the same log over
// real LCM into a live instance (identical trajectories), damaged logs, the output formats,
// and end to end on a rigsim run against its ground truth.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "pipeline_synth.hpp"

namespace {

namespace fs = std::filesystem;
using tumble::testing::SynthLog;

const std::string kRigmap = TUMBLE_BINARY_DIR "/host/app/rigmap";
const std::string kRigsim = TUMBLE_BINARY_DIR "/tools/rigsim/rigsim";

std::string tmp_dir(const std::string& name) {
    const fs::path p =
        fs::temp_directory_path() / ("rigmap_cli_" + std::to_string(getpid()) + "_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p.string();
}

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

int sh(const std::string& cmd) {
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

void write_log(const SynthLog& log, const std::string& path) {
    lcm::LogFile f(path, "w");
    ASSERT_TRUE(f.good());
    int64_t n = 0;
    for (const auto& e : log.events) {
        lcm::LogEvent le;
        le.eventnum = n++;
        le.timestamp = e.recv_ns / 1000;
        le.channel = e.channel;
        le.datalen = static_cast<int32_t>(e.data.size());
        le.data = const_cast<uint8_t*>(e.data.data());
        f.writeEvent(&le);
    }
}

const std::string& synth_log_path() {
    static const std::string path = [] {
        const std::string d = tmp_dir("log");
        tumble::testing::SynthOptions o;
        o.duration_s = 2.5;
        o.range_noise_m = 0.01;
        write_log(tumble::testing::make_synth_log(o), d + "/run.lcm");
        return d + "/run.lcm";
    }();
    return path;
}

std::vector<std::vector<double>> load_rows(const std::string& path) {
    std::vector<std::vector<double>> rows;
    std::ifstream f(path);
    std::string line;
    while (std::getline(f, line)) {
        std::istringstream ss(line);
        std::vector<double> r;
        double v = 0.0;
        while (ss >> v) r.push_back(v);
        rows.push_back(r);
    }
    return rows;
}

TEST(RigmapCli, HelpAndUsage) {
    EXPECT_EQ(sh(kRigmap + " --help > /dev/null"), 0);
    EXPECT_EQ(sh(kRigmap + " 2> /dev/null"), 2);
    EXPECT_EQ(sh(kRigmap + " x.lcm 2> /dev/null"), 2);  // no --out
    EXPECT_EQ(sh(kRigmap + " x.lcm --out /tmp/x --registration fast 2> /dev/null"), 2);
    const std::string d = tmp_dir("nofile");
    EXPECT_EQ(sh(kRigmap + " /nonexistent.lcm --out " + d + " 2> " + d + "/err"), 2);
    EXPECT_NE(slurp(d + "/err").find("cannot open /nonexistent.lcm"), std::string::npos);
}

TEST(RigmapCli, OfflineOutputsHaveTheirFormats) {
    const std::string d = tmp_dir("offline");
    ASSERT_EQ(sh(kRigmap + " " + synth_log_path() + " --out " + d + " --quiet 2> " + d + "/err"), 0)
        << slurp(d + "/err");
    const auto traj = load_rows(d + "/trajectory.tum");
    const auto scans = load_rows(d + "/scans.tum");
    ASSERT_GT(traj.size(), 200U);
    ASSERT_GE(scans.size(), 20U);
    for (std::size_t i = 1; i < traj.size(); ++i) {
        ASSERT_EQ(traj[i].size(), 8U);
        EXPECT_GE(traj[i][0], traj[i - 1][0]);  // time order, equal only at a scan boundary
        const double qn =
            std::hypot(std::hypot(traj[i][4], traj[i][5]), std::hypot(traj[i][6], traj[i][7]));
        EXPECT_NEAR(qn, 1.0, 1e-9);
    }
    // Stretch (the default): each scan starts with the previous scan's last line, repeated.
    std::size_t repeats = 0;
    for (std::size_t i = 1; i < traj.size(); ++i)
        if (traj[i][0] == traj[i - 1][0]) {
            ++repeats;
            for (int c = 1; c < 8; ++c)
                EXPECT_NEAR(traj[i][static_cast<std::size_t>(c)],
                            traj[i - 1][static_cast<std::size_t>(c)],
                            1e-9);
        }
    EXPECT_EQ(repeats, scans.size() - 1);
    const std::string twist = slurp(d + "/twist.csv");
    EXPECT_EQ(twist.rfind("t_s,scan,v_map_x_mps", 0), 0U);
    const std::string summary = slurp(d + "/summary.json");
    EXPECT_NE(summary.find("\"totals\""), std::string::npos);
    EXPECT_NE(summary.find("\"scans_processed\": " + std::to_string(scans.size())),
              std::string::npos);
    EXPECT_GT(fs::file_size(d + "/map.pcd"), 10000U);
}

// summary.json is JSON whatever the strings in it: the input path is written with its quote,
// backslash and tab escaped, and reads back as the same path.
TEST(RigmapCli, SummaryJsonEscapesTheInputPath) {
    const std::string d = tmp_dir("escape");
    const std::string log = d + "/run \"quoted\" back\\slash\ttab.lcm";
    fs::copy_file(synth_log_path(), log);
    ASSERT_EQ(sh(kRigmap + " '" + log + "' --out " + d + "/out --quiet 2> " + d + "/err"), 0)
        << slurp(d + "/err");
    const std::string text = slurp(d + "/out/summary.json");
    const auto j = nlohmann::json::parse(text, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << text.substr(0, 400);
    EXPECT_EQ(j.at("totals").at("input").get<std::string>(), log);
    EXPECT_TRUE(j.at("totals").at("ok").get<bool>());
    EXPECT_TRUE(j.at("scans").is_array());
}

TEST(RigmapCli, LiveGivesTheSameTrajectoryAsOffline) {
    const std::string url = "udpm://239.255.76.67:7667?ttl=0";
    lcm::LCM pub(url);
    if (!pub.good()) GTEST_SKIP() << "LCM udpm not available here (no multicast route?)";
    const std::string off = tmp_dir("cmp_off"), on = tmp_dir("cmp_on");
    ASSERT_EQ(
        sh(kRigmap + " " + synth_log_path() + " --out " + off + " --quiet 2> " + off + "/err"), 0);
    const std::string prefix = "RIGMAPTEST" + std::to_string(getpid()) + "_";
    const pid_t pid = fork();
    if (pid == 0) {
        const std::string err = on + "/err";
        freopen(err.c_str(), "w", stderr);
        const std::string sub_url = url + "&recv_buf_size=8388608";
        execl(kRigmap.c_str(),
              kRigmap.c_str(),
              "--live",
              "--out",
              on.c_str(),
              "--lcm-url",
              sub_url.c_str(),
              "--channel-prefix",
              prefix.c_str(),
              "--idle-exit",
              "1.5",
              static_cast<char*>(nullptr));
        _exit(127);
    }
    // rigmap prints this line once it has subscribed: no datagram is sent before (a fixed sleep
    // was too short when the machine was loaded). 20 s covers a start under heavy load.
    bool ready = false;
    for (int i = 0; i < 400 && !ready; ++i) {
        ready = slurp(on + "/err").find("rigmap: live, waiting for") != std::string::npos;
        if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!ready) kill(pid, SIGKILL);
    ASSERT_TRUE(ready) << "rigmap --live did not subscribe within 20 s: " << slurp(on + "/err");
    lcm::LogFile log(synth_log_path(), "r");
    int64_t n = 0;
    for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
        pub.publish(prefix + e->channel, e->data, static_cast<unsigned>(e->datalen));
        // 2 MB/s, close to the rig's own rate. Nothing in between may drop a datagram: the
        // kernel buffer is 8 MB (recv_buf_size above, rmem_max permitting) and rigmap lifts
        // LCM's 30-message queue per subscription (live.cpp), which is what overflowed while
        // rigmap's receive thread waited for a core on a loaded machine.
        std::this_thread::sleep_for(std::chrono::microseconds(600));
        ++n;
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << slurp(on + "/err");
    ASSERT_EQ(WEXITSTATUS(status), 0) << slurp(on + "/err");
    // Every datagram must have arrived, or the comparison below is void: say how many were lost
    // (rigmap's "N events" line) rather than report a trajectory mismatch.
    const std::string err = slurp(on + "/err");
    const std::size_t at = err.find(" events, largest queue");
    ASSERT_NE(at, std::string::npos) << err;
    const std::size_t from = err.rfind(' ', at - 1) + 1;
    const long received = std::stol(err.substr(from, at - from));
    ASSERT_EQ(received, n) << (n - received) << " of " << n
                           << " datagrams lost between the publisher and rigmap --live: " << err;
    // Byte for byte: the pipeline depends on the events' order and contents only.
    EXPECT_EQ(slurp(off + "/trajectory.tum"), slurp(on + "/trajectory.tum"));
    EXPECT_EQ(slurp(off + "/twist.csv"), slurp(on + "/twist.csv"));
    EXPECT_FALSE(slurp(on + "/trajectory.tum").empty());
}

TEST(RigmapCli, TruncatedLogWarnsAndMapsWhatIsThere) {
    const std::string d = tmp_dir("trunc");
    const std::string bytes = slurp(synth_log_path());
    {
        std::ofstream f(d + "/cut.lcm", std::ios::binary);
        f.write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 6 / 10 + 7));
    }
    ASSERT_EQ(sh(kRigmap + " " + d + "/cut.lcm --out " + d + "/out --quiet 2> " + d + "/err"), 0)
        << slurp(d + "/err");
    const std::string err = slurp(d + "/err");
    EXPECT_NE(err.find("log truncated: event"), std::string::npos) << err;
    EXPECT_GT(load_rows(d + "/out/trajectory.tum").size(), 50U);
}

TEST(RigmapCli, CorruptedLogResynchronises) {
    const std::string d = tmp_dir("corrupt");
    std::string bytes = slurp(synth_log_path());
    for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 3000; ++i)
        bytes[i] = static_cast<char>(0xAB);
    {
        std::ofstream f(d + "/bad.lcm", std::ios::binary);
        f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    ASSERT_EQ(sh(kRigmap + " " + d + "/bad.lcm --out " + d + "/out --quiet 2> " + d + "/err"), 0)
        << slurp(d + "/err");
    const std::string err = slurp(d + "/err");
    EXPECT_NE(err.find("log corrupt"), std::string::npos) << err;
    EXPECT_NE(err.find("resynchronised at event"), std::string::npos) << err;
    EXPECT_GT(load_rows(d + "/out/trajectory.tum").size(), 200U);
}

TEST(RigmapCli, EmptyLogIsAClearError) {
    const std::string d = tmp_dir("empty");
    { std::ofstream f(d + "/empty.lcm"); }
    EXPECT_EQ(sh(kRigmap + " " + d + "/empty.lcm --out " + d + "/out 2> " + d + "/err"), 2);
    EXPECT_NE(slurp(d + "/err").find("no RS16_MSOP events"), std::string::npos)
        << slurp(d + "/err");
}

// Start-to-end error of trajectory.tum against truth.tum (same clock: the lidar frame's pose
// at the physical instant on the simulated CLOCK_MONOTONIC): the transform from the first
// state to the last, so the map frame's choice cancels.
struct EndError {
    double trans_m = 0.0, rot_deg = 0.0, travelled_m = 0.0;
};
Eigen::Isometry3d tum_pose(const std::vector<double>& r) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(r[7], r[4], r[5], r[6]).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(r[1], r[2], r[3]);
    return T;
}
Eigen::Isometry3d truth_at(const std::vector<std::vector<double>>& tru, double t) {
    std::size_t i = 0;
    while (i + 2 < tru.size() && tru[i + 1][0] <= t) ++i;
    const double u = std::clamp((t - tru[i][0]) / (tru[i + 1][0] - tru[i][0]), 0.0, 1.0);
    const Eigen::Isometry3d a = tum_pose(tru[i]), b = tum_pose(tru[i + 1]);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() =
        Eigen::Quaterniond(a.linear()).slerp(u, Eigen::Quaterniond(b.linear())).toRotationMatrix();
    T.translation() = (1 - u) * a.translation() + u * b.translation();
    return T;
}
EndError end_error(const std::string& traj_path, const std::string& truth_path) {
    auto est = load_rows(traj_path);
    auto tru = load_rows(truth_path);
    std::erase_if(tru, [](const auto& r) { return r.size() != 8; });
    std::erase_if(est, [](const auto& r) { return r.size() != 8; });
    if (est.size() < 2 || tru.size() < 2) return {1e9, 1e9, 0.0};
    const Eigen::Isometry3d e = tum_pose(est.front()).inverse() * tum_pose(est.back());
    const Eigen::Isometry3d t =
        truth_at(tru, est.front()[0]).inverse() * truth_at(tru, est.back()[0]);
    const Eigen::Isometry3d E = t.inverse() * e;
    return {E.translation().norm(),
            Eigen::AngleAxisd(E.linear()).angle() * 180.0 / std::numbers::pi,
            t.translation().norm()};
}

TEST(RigmapCli, EndToEndOnARigsimRun) {
    if (!fs::exists(kRigsim)) GTEST_SKIP() << "rigsim not built";
    const std::string d = tmp_dir("rigsim");
    // Seed 3: at rest about 2.3 s, then down the slope, tumbling (distance, rates and
    // saturation change as rigsim is retuned; the first lines printed below say). The mapper takes
    // gravity and gyro bias from the static start, so the run must have one of at least 1 s (rigsim
    // is retuned from time to time; some seeds once started moving within 0.35 s): checked, so a
    // retune says so instead of a bad map.
    ASSERT_EQ(sh(kRigsim + " tigs --seed 3 --out " + d + "/run --lcm --duration 4 > /dev/null"), 0);
    {
        const std::string yaml = slurp(d + "/run/run.yaml");
        const std::size_t at = yaml.find("start_static_s:");
        ASSERT_NE(at, std::string::npos) << "run.yaml has no start_static_s";
        const double static_s = std::stod(yaml.substr(at + 15));
        ASSERT_GE(static_s, 1.0)
            << "rigsim seed 3 no longer starts static for 1 s: pick another seed";
    }
    for (const char* method : {"icp", "stretch"}) {
        const std::string out = d + "/" + method;
        ASSERT_EQ(sh(kRigmap + " " + d + "/run/run.lcm --out " + out + " --registration " + method +
                     " --quiet 2> " + out + ".err"),
                  0)
            << slurp(out + ".err");
        const EndError e = end_error(out + "/trajectory.tum", d + "/run/truth.tum");
        const std::string err = slurp(out + ".err");
        std::printf(
            "rigsim tigs seed 3, 4 s, %s: start-to-end error %.3f m %.2f deg over %.2f m\n  %s",
            method,
            e.trans_m,
            e.rot_deg,
            e.travelled_m,
            err.substr(err.rfind("rigmap: ", err.size() - 2)).c_str());
        EXPECT_GT(e.travelled_m,
                  3.0);  // the rig did tumble down the slope (rigsim retunes move it)
        if (std::string(method) == "icp") {
            // Measured 0.20 m and 0.6 deg. Bound 0.6 m and 3 deg (10 % of the distance): a
            // broken time base, extrinsic or deskew gives metres (the lidar turns up to 1.6 rad
            // in a scan). Stretch-ICP is printed, not asserted: on this run it diverges (4.4 m,
            // docs/rigmap.md "Known problems").
            EXPECT_LT(e.trans_m, 0.6);
            EXPECT_LT(e.rot_deg, 3.0);
        }
    }
}

}  // namespace
