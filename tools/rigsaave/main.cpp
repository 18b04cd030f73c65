// rigsaave LOG --out DIR [--config FILE]: the MTi-30 stream of an LCM log corrected through
// gyro saturation by SAAVE with the full RTS smoother (docs/saave-evaluation.md).
// Exit 0: done (also on a truncated log, with a warning); 1: the input cannot be read or has no
// MTi-30 stream, or an output cannot be written; 2: usage or config error.
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "lcm/channels.hpp"
#include "rigsaave.hpp"

namespace {

using namespace tumble;

constexpr const char* kHelp =
    "usage: rigsaave LOG --out DIR [--config FILE]\n"
    "\n"
    "Runs SAAVE (paper §3: saturation detector, centripetal estimator, RTS smoother over the\n"
    "whole run) on the MTi-30 stream (IMU_MTI30) of the LCM log LOG and writes\n"
    "  DIR/saave.csv  one row per sample: t_ns,recv_ns,packet_counter,wx,wy,wz (rad/s, IMU\n"
    "                 frame), cov_xx..cov_zz (rad^2/s^2, row-major), sat_x,sat_y,sat_z\n"
    "  DIR/saave.lcm  every event of LOG, plus one rig.saave_state_t on SAAVE_MTI30_SMOOTHED\n"
    "                 after each MTi-30 sample\n"
    "Times are the log's system clock (CLOCK_MONOTONIC ns). The rig (lever arm, saturation\n"
    "point, noise) comes from the log's RIG_CALIBRATION message; FILE (TOML) overrides it:\n"
    "  [rig]   com_rig_m = [x, y, z]\n"
    "  [mti30] lever_arm_imu_m, p_rig_m, q_rig_wxyz, gyro_saturation_radps,\n"
    "          accel_saturation_mps2, gyro_noise_density, rate_hz\n"
    "  [saave] estimate_var_rad2ps2, jerk_psd_rad2ps5, gyro_var_rad2ps2, gyro_margin_radps,\n"
    "          accel_margin_mps2, min_lever_arm_m, min_axis_rate_radps, min_axis_share,\n"
    "          max_tangential_ratio, tangential_slack_mps2, multi_axis_from_prior,\n"
    "          flight_gate, tangential_check, axis_from_reading_when_none,\n"
    "          lower_bound_when_rejected\n"
    "Exit status: 0 done (a truncated log is used as far as it goes, with a warning),\n"
    "1 LOG unreadable, without MTi-30 samples, or an output not writable, 2 usage or config.\n";

int fail(int code, const std::string& what) {
    std::fprintf(stderr, "rigsaave: %s\n", what.c_str());
    return code;
}

struct Args {
    std::string log, out, config;
};

// Returns 0 to go on, else the exit code.
int parse(int argc, char** argv, Args& a) {
    for (int i = 1; i < argc; ++i) {
        const std::string s = argv[i];
        const bool has_next = i + 1 < argc;
        if (s == "--help" || s == "-h") {
            std::fputs(kHelp, stdout);
            return -1;
        } else if (s == "--out" || s == "--config") {
            if (!has_next) return fail(2, s + " needs a value (see rigsaave --help)");
            (s == "--out" ? a.out : a.config) = argv[++i];
        } else if (!s.empty() && s[0] == '-') {
            return fail(2, "unknown option " + s + " (see rigsaave --help)");
        } else if (a.log.empty()) {
            a.log = s;
        } else {
            return fail(2, "unexpected argument " + s + " (see rigsaave --help)");
        }
    }
    if (a.log.empty()) return fail(2, "no LOG given (see rigsaave --help)");
    if (a.out.empty()) return fail(2, "--out DIR is required (see rigsaave --help)");
    return 0;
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
        return fail(2, a.config + ": cannot read config: " + std::strerror(errno));

    rigsaave::LogData log;
    try {
        log = rigsaave::read_log(a.log);
    } catch (const std::exception& e) {
        return fail(1, e.what());
    }
    if (log.truncated)
        std::fprintf(stderr,
                     "rigsaave: warning: %s: truncated after byte %" PRIu64 " of %" PRIu64
                     " (%zu complete events): using what was read\n",
                     a.log.c_str(),
                     log.bytes_read,
                     log.file_bytes,
                     log.events);
    if (log.decode_errors > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %s: %zu events did not decode (skipped)\n",
                     a.log.c_str(),
                     log.decode_errors);
    if (log.mti30.empty())
        return fail(1,
                    a.log + ": no MTi-30 samples on channel " + std::string(channels::kImuMti30));

    rigsaave::Setup setup;
    try {
        setup = rigsaave::make_setup(log.calibration ? &*log.calibration : nullptr,
                                     config_text,
                                     a.config.empty() ? "(no config)" : a.config);
    } catch (const rigsaave::ConfigError& e) {
        for (const std::string& line : e.lines)
            std::fprintf(stderr, "rigsaave: %s\n", line.c_str());
        return 2;
    }
    for (const std::string& w : setup.warnings)
        std::fprintf(stderr, "rigsaave: warning: %s\n", w.c_str());

    const rigsaave::SmoothResult res = rigsaave::smooth_stream(log.mti30, setup.params);
    const rigsaave::SmoothCounters& n = res.counters;
    if (n.dropped_time + n.dropped_nonfinite > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %zu MTi-30 samples dropped (%zu out of time order, %zu "
                     "non-finite)\n",
                     n.dropped_time + n.dropped_nonfinite,
                     n.dropped_time,
                     n.dropped_nonfinite);
    if (n.recv_time_used > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %zu MTi-30 samples have no t_ns: recv_ns used instead\n",
                     n.recv_time_used);

    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    if (ec) return fail(1, a.out + ": cannot create: " + ec.message());
    const std::string csv_path = a.out + "/saave.csv", lcm_path = a.out + "/saave.lcm";
    {
        std::ofstream f(csv_path, std::ios::binary | std::ios::trunc);
        f << rigsaave::csv_header();
        for (const rigsaave::SmoothedSample& s : res.samples) f << rigsaave::csv_row(s);
        if (!f) return fail(1, csv_path + ": write error");
    }
    rigsaave::WriteCounts w;
    try {
        w = rigsaave::write_lcm(a.log, lcm_path, res, log.bytes_read);
    } catch (const std::exception& e) {
        return fail(1, e.what());
    }
    if (w.replaced > 0)
        std::fprintf(stderr,
                     "rigsaave: warning: %zu old %s events replaced\n",
                     w.replaced,
                     channels::kSaaveSmoothed);
    const auto& t = setup.params.imu.lever_arm_imu_m;
    std::fprintf(stderr,
                 "rigsaave: %zu MTi-30 samples, %zu saturated, %zu estimated; lever arm "
                 "[%.4f, %.4f, %.4f] m from %s; wrote %s (%zu rows) and %s (%zu events + %zu "
                 "smoothed)\n",
                 n.samples,
                 n.saturated,
                 n.estimated,
                 t[0],
                 t[1],
                 t[2],
                 rigsaave::lever_arm_source_name(setup.lever_arm_source),
                 csv_path.c_str(),
                 res.samples.size(),
                 lcm_path.c_str(),
                 w.copied,
                 w.smoothed);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    const int rc = parse(argc, argv, a);
    if (rc != 0) return rc < 0 ? 0 : rc;
    try {
        return run(a);
    } catch (const std::exception& e) {
        return fail(1, e.what());
    }
}
