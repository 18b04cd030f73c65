// rigsaave LOG --out DIR [--config FILE]: the MTi-30 stream of an LCM log corrected through
// gyro saturation by SAAVE with the full RTS smoother (docs/saave-evaluation.md).
// Exit status (util/exit_codes.hpp): 0 done (also on a truncated log, with a warning); 1 an
// output cannot be written; 2 usage or config error, or an input that cannot be read or has no
// MTi-30 stream.
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.hpp"
#include "lcm/channels.hpp"
#include "rigsaave.hpp"

namespace {

using namespace tumble;

constexpr const char* kAbout =
    "rigsaave: runs SAAVE (paper §3: saturation detector, centripetal estimator, RTS smoother\n"
    "over the whole run) on the MTi-30 stream (IMU_MTI30) of the LCM log LOG and writes\n"
    "  DIR/saave.csv  one row per sample: t_ns,recv_ns,packet_counter,wx,wy,wz (rad/s, IMU\n"
    "                 frame), cov_xx..cov_zz (rad^2/s^2, row-major), sat_x,sat_y,sat_z\n"
    "  DIR/saave.lcm  every event of LOG, plus one rig.saave_state_t on SAAVE_MTI30_SMOOTHED\n"
    "                 after each MTi-30 sample\n"
    "  DIR/lever_arm.json  the lever arm used: the calibration's prior, the data's estimate\n"
    "                 and covariance (--lever-arm auto), the accelerometer bias, blocks used\n"
    "Times are the log's system clock (CLOCK_MONOTONIC ns). The rig (lever arm, saturation\n"
    "point, noise) comes from the log's RIG_CALIBRATION message. FILE (TOML) overrides it with\n"
    "the rig file's tables ([rig], [rig.mti30]: docs/rig.md \"The rig file\") and SAAVE's\n"
    "[saave] keys, lever_arm_imu_m among them (docs/rig.md \"SAAVE's parameters\"): the same\n"
    "schema rigd and rigmap read.";

constexpr const char* kProg = "rigsaave";

struct Args {
    std::string log, out, config, lever_arm, lever_arm_prior;
    std::vector<double> com;
};

void add_options(CLI::App& app, Args& a) {
    app.add_option("LOG", a.log, "LCM log with an MTi-30 stream")->required();
    app.add_option("--out", a.out, "output folder (created)")->type_name("DIR")->required();
    app.add_option("--config", a.config, "TOML overrides of the rig and of SAAVE")
        ->type_name("FILE");
    app.add_option("--com",
                   a.com,
                   "centre of mass in the rig frame [m], over the log's and FILE's [rig] "
                   "com_rig_m: the prior of --lever-arm auto, the value of fixed")
        ->type_name("X,Y,Z")
        ->delimiter(',')
        ->expected(3);
    app.add_option("--lever-arm",
                   a.lever_arm,
                   "auto: estimate the lever arm from the free-flight data (default); fixed: "
                   "take the calibration's (over FILE's [saave] lever_arm)")
        ->check(CLI::IsMember({"auto", "fixed"}));
    app.add_option("--lever-arm-prior",
                   a.lever_arm_prior,
                   "the lever arm and its sigma from an earlier run's lever_arm.json (the rig's "
                   "own data), over the calibration's and FILE's")
        ->type_name("JSON");
    app.footer(
        "A truncated log is used as far as it goes, with a warning. A LOG that cannot be read\n"
        "or has no MTi-30 samples, or a bad FILE, exits 2; an output not writable, 1.");
}

bool read_text(const std::string& path, std::string& out) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return !f.bad();
}

int run(const Args& a) {
    std::string config_text;
    if (!a.config.empty() && !read_text(a.config, config_text))
        return cli::fail(kProg, kUsage, a.config + ": cannot read config: " + std::strerror(errno));

    rigsaave::LogData log;
    try {
        log = rigsaave::read_log(a.log);
    } catch (const std::exception& e) {
        return cli::fail(kProg, kUsage, e.what());  // unreadable or not an LCM log
    }
    if (log.truncated)
        std::fprintf(stderr,
                     "rigsaave: warning: %s: truncated after byte %" PRIu64 " of %" PRIu64
                     " (%zu complete events): using what was read\n",
                     a.log.c_str(),
                     log.bytes_read,
                     log.file_bytes,
                     log.events);
    // The reader's word on corrupt spans it skipped (the cut tail is said above).
    for (const std::string& w : log.warnings)
        if (w.rfind("log truncated", 0) != 0)
            std::fprintf(stderr, "rigsaave: warning: %s: %s\n", a.log.c_str(), w.c_str());
    if (log.decode_errors > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %s: %zu events did not decode (skipped)\n",
                     a.log.c_str(),
                     log.decode_errors);
    std::size_t damaged_spans = 0;
    for (const std::string& w : log.warnings)
        if (w.rfind("log corrupt", 0) == 0) ++damaged_spans;
    if (damaged_spans + log.decode_errors > 0)
        std::fprintf(stderr,
                     "rigsaave: degraded: %s: %zu damaged spans skipped and %zu events that did "
                     "not decode: their samples are missing\n",
                     a.log.c_str(),
                     damaged_spans,
                     log.decode_errors);
    if (log.mti30.empty())
        return cli::fail(
            kProg,
            kUsage,
            a.log + ": no MTi-30 samples on channel " + std::string(channels::kImuMti30));

    rigsaave::Setup setup;
    try {
        rigsaave::Overrides ov;
        if (a.com.size() == 3) ov.com_rig_m = Eigen::Vector3d(a.com[0], a.com[1], a.com[2]);
        if (!a.lever_arm_prior.empty()) {
            try {
                rigsaave::read_lever_arm_prior(a.lever_arm_prior, ov);
            } catch (const std::exception& e) {
                return cli::fail(kProg, kUsage, e.what());
            }
        }
        if (!a.lever_arm.empty())
            ov.lever_arm_mode =
                a.lever_arm == "auto" ? saave::LeverArmMode::kAuto : saave::LeverArmMode::kFixed;
        setup = rigsaave::make_setup(log.calibration ? &*log.calibration : nullptr,
                                     config_text,
                                     a.config.empty() ? "(no config)" : a.config,
                                     ov);
    } catch (const rigsaave::ConfigError& e) {
        for (const std::string& line : e.lines)
            std::fprintf(stderr, "rigsaave: %s\n", line.c_str());
        return kUsage;
    }
    for (const std::string& w : setup.warnings)
        std::fprintf(stderr, "rigsaave: warning: %s\n", w.c_str());

    const rigsaave::SmoothResult res = rigsaave::smooth_stream(log.mti30, setup.params);
    const rigsaave::SmoothCounters& n = res.counters;
    const std::size_t dropped =
        n.dropped_time + n.dropped_nonfinite + n.dropped_far_time + n.dropped_damaged;
    if (dropped > 0)
        std::fprintf(stderr,
                     "rigsaave: degraded: %zu MTi-30 samples dropped (%zu out of time order, %zu "
                     "with a time far ahead of the stream's, %zu non-finite, %zu damaged: their "
                     "device frame does not bear them out)\n",
                     dropped,
                     n.dropped_time,
                     n.dropped_far_time,
                     n.dropped_nonfinite,
                     n.dropped_damaged);
    if (n.far_time_steps > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: the MTi-30 stream's time stepped forward %zu times "
                     "(followed)\n",
                     n.far_time_steps);
    if (n.recv_time_used > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %zu MTi-30 samples have no t_ns: recv_ns used instead\n",
                     n.recv_time_used);

    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    if (ec) return cli::fail(kProg, kFailure, a.out + ": cannot create: " + ec.message());
    const std::string csv_path = a.out + "/saave.csv", lcm_path = a.out + "/saave.lcm";
    {
        std::ofstream f(csv_path, std::ios::binary | std::ios::trunc);
        f << rigsaave::csv_header();
        for (const rigsaave::SmoothedSample& s : res.samples) f << rigsaave::csv_row(s);
        if (!f) return cli::fail(kProg, kFailure, csv_path + ": write error");
    }
    rigsaave::WriteCounts w;
    try {
        w = rigsaave::write_lcm(a.log, lcm_path, res);
    } catch (const std::exception& e) {
        return cli::fail(kProg, kFailure, e.what());
    }
    if (w.replaced > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %zu old %s events replaced\n",
                     w.replaced,
                     channels::kSaaveSmoothed);
    const std::string json_path = a.out + "/lever_arm.json";
    {
        std::ofstream f(json_path, std::ios::binary | std::ios::trunc);
        f << rigsaave::lever_arm_json(res.lever_arm);
        if (!f) return cli::fail(kProg, kFailure, json_path + ": write error");
    }
    const rigsaave::LeverArmSummary& la = res.lever_arm;
    const Eigen::Vector3d& t = la.prior_m;
    const Eigen::Vector3d& te = la.estimate.lever_arm_m;
    const Eigen::Vector3d sd = la.estimate.lever_arm_cov_m2.diagonal().cwiseSqrt();
    for (int i = 0; i < 3; ++i)
        if (la.discrepancy_sigmas[i] > 3.0)
            std::fprintf(stderr,
                         "rigsaave: warning: the data put the lever arm's %c at %.4f m, %.1f "
                         "sigma from the calibration's %.4f m (COM sigma %.4f m): check the "
                         "rig's COM ([rig] com_rig_m, --com)\n",
                         "xyz"[i],
                         te[i],
                         la.discrepancy_sigmas[i],
                         t[i],
                         la.prior_sigma_m);
    std::fprintf(stderr,
                 "rigsaave: %zu MTi-30 samples, %zu saturated, %zu estimated; lever arm "
                 "[%.4f, %.4f, %.4f] m from %s, %s: [%.4f, %.4f, %.4f] +- [%.4f, %.4f, %.4f] m "
                 "(%llu blocks); wrote %s (%zu rows), %s (%zu events + %zu smoothed) and %s\n",
                 n.samples,
                 n.saturated,
                 n.estimated,
                 t[0],
                 t[1],
                 t[2],
                 rigsaave::lever_arm_source_name(setup.lever_arm_source),
                 saave::lever_arm_mode_name(la.mode),
                 te[0],
                 te[1],
                 te[2],
                 sd[0],
                 sd[1],
                 sd[2],
                 static_cast<unsigned long long>(la.counters.blocks_fused),
                 csv_path.c_str(),
                 res.samples.size(),
                 lcm_path.c_str(),
                 w.copied,
                 w.smoothed,
                 json_path.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, kProg};
    Args a;
    add_options(app, a);
    if (const auto rc = cli::parse(app, argc, argv)) return *rc;
    return cli::run_guarded(app, [&] { return run(a); });
}
