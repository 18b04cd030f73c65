// rigmap: the host mapper (docs/rigmap.md). Offline on an LCM log, or live on LCM.
#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "lcm/channels.hpp"
#include "lcm_log.hpp"
#include "live.hpp"
#include "outputs.hpp"
#include "pipeline/config.hpp"
#include "pipeline/mapper.hpp"
#include "rig/pose_t.hpp"

namespace {

using namespace tumble;

constexpr const char* kUsage =
    "usage:\n"
    "  rigmap LOG --out DIR [--registration icp|stretch] [--saave on|off] [--config FILE]\n"
    "  rigmap --live [--out DIR] [--lcm-url URL] [--idle-exit S] [...same options]\n"
    "  rigmap --help\n"
    "Maps an LCM log of the rig (offline, as fast as it computes) or live LCM traffic (also from\n"
    "lcm-logplayer) into DIR: trajectory.tum, scans.tum, twist.csv, map.pcd, summary.json.\n"
    "Live mode publishes every state on RIG_POSE (rig.pose_t) and ends on SIGINT/SIGTERM or\n"
    "after --idle-exit S seconds without input. More options:\n"
    "  --channel-prefix P  prefix of every channel read and written\n"
    "  --quiet             no progress lines\n"
    "Exit codes: 0 done, 1 usage or config error, 2 input error (unreadable log, nothing\n"
    "mapped), 3 output error. docs/rigmap.md describes inputs, outputs and bad-input behaviour.\n";

struct Args {
    std::string log, out, config, lcm_url, prefix;
    std::string registration, saave;
    bool live = false, quiet = false, help = false;
    double idle_exit_s = 0.0;
};

bool parse_args(int argc, char** argv, Args& a, std::string& err) {
    for (int i = 1; i < argc; ++i) {
        const std::string s = argv[i];
        const auto value = [&](std::string& dst) {
            if (i + 1 >= argc) {
                err = s + " needs a value";
                return false;
            }
            dst = argv[++i];
            return true;
        };
        if (s == "--help" || s == "-h") {
            a.help = true;
        } else if (s == "--live") {
            a.live = true;
        } else if (s == "--quiet") {
            a.quiet = true;
        } else if (s == "--out") {
            if (!value(a.out)) return false;
        } else if (s == "--config") {
            if (!value(a.config)) return false;
        } else if (s == "--lcm-url") {
            if (!value(a.lcm_url)) return false;
        } else if (s == "--channel-prefix") {
            if (!value(a.prefix)) return false;
        } else if (s == "--registration") {
            if (!value(a.registration)) return false;
            if (a.registration != "icp" && a.registration != "stretch") {
                err = "--registration takes icp or stretch, not '" + a.registration + "'";
                return false;
            }
        } else if (s == "--saave") {
            if (!value(a.saave)) return false;
            if (a.saave != "on" && a.saave != "off") {
                err = "--saave takes on or off, not '" + a.saave + "'";
                return false;
            }
        } else if (s == "--idle-exit") {
            std::string v;
            if (!value(v)) return false;
            char* end = nullptr;
            a.idle_exit_s = std::strtod(v.c_str(), &end);
            if (end == v.c_str() || *end != '\0' || !(a.idle_exit_s > 0.0)) {
                err = "--idle-exit takes a positive number of seconds";
                return false;
            }
        } else if (!s.empty() && s[0] == '-') {
            err = "unknown option " + s;
            return false;
        } else if (a.log.empty()) {
            a.log = s;
        } else {
            err = "one log only (got '" + a.log + "' and '" + s + "')";
            return false;
        }
    }
    if (a.help) return true;
    if (a.live && !a.log.empty()) {
        err = "--live takes no LOG";
        return false;
    }
    if (!a.live && a.log.empty()) {
        err = "no LOG given (or --live)";
        return false;
    }
    if (!a.live && a.out.empty()) {
        err = "--out DIR is required with a LOG";
        return false;
    }
    return true;
}

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double cpu_seconds() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

long peak_rss_kb() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

rig::pose_t to_pose_msg(const pipeline::LidarState& s, uint64_t scan) {
    rig::pose_t p{};
    p.t_ns = static_cast<int64_t>(std::llround(s.t_s * 1e9));
    for (int k = 0; k < 3; ++k) {
        p.p_map_lidar_m[k] = s.p_map_lidar_m[k];
        p.v_map_mps[k] = s.v_map_mps[k];
        p.omega_lidar_radps[k] = s.omega_lidar_radps[k];
    }
    p.q_map_lidar_wxyz[0] = s.q_map_lidar.w();
    p.q_map_lidar_wxyz[1] = s.q_map_lidar.x();
    p.q_map_lidar_wxyz[2] = s.q_map_lidar.y();
    p.q_map_lidar_wxyz[3] = s.q_map_lidar.z();
    for (int i = 0; i < 9; ++i) {
        p.cov_v_m2ps2[i] = s.cov_v_m2ps2(i / 3, i % 3);
        p.cov_omega_rad2ps2[i] = s.cov_omega_rad2ps2(i / 3, i % 3);
    }
    p.scan = static_cast<int64_t>(scan);
    return p;
}

int run(const Args& a) {
    pipeline::MapperConfig cfg;
    pipeline::RigOverrides overrides;
    if (!a.config.empty()) {
        std::ifstream f(a.config);
        if (!f) {
            std::fprintf(stderr, "rigmap: cannot read config file %s\n", a.config.c_str());
            return 1;
        }
        std::stringstream ss;
        ss << f.rdbuf();
        const auto errs = pipeline::parse_config(ss.str(), a.config, cfg, overrides);
        for (const auto& e : errs) std::fprintf(stderr, "rigmap: config: %s\n", e.c_str());
        if (!errs.empty()) return 1;
    }
    if (!a.registration.empty())
        cfg.method = a.registration == "icp" ? pipeline::Method::kIcp : pipeline::Method::kStretch;
    if (!a.saave.empty()) cfg.saave = a.saave == "on";
    cfg.channel_prefix = a.prefix;

    pipeline::Diagnostics diag([](std::string_view l) {
        std::fprintf(stderr, "%.*s\n", static_cast<int>(l.size()), l.data());
    });
    pipeline::Mapper mapper(cfg, overrides, diag);
    rigmap::Outputs out;
    const bool write = !a.out.empty();
    if (write && !out.open(a.out)) {
        std::fprintf(stderr, "rigmap: %s\n", out.error().c_str());
        return 3;
    }
    rigmap::LiveSource live;
    const std::string pose_channel = a.prefix + channels::kPose;
    const auto t0 = std::chrono::steady_clock::now();
    double first_scan_s = -1.0;
    mapper.set_scan_callback([&](const pipeline::ScanReport& r) {
        if (write) out.scan(r);
        if (a.live && live.lcm()) {
            for (const auto& s : r.states) {
                const rig::pose_t p = to_pose_msg(s, r.scan);
                live.lcm()->publish(pose_channel, &p);
            }
        }
        if (first_scan_s < 0.0) first_scan_s = r.t_start_s;
        if (!a.quiet && r.scan % 10 == 9) {
            const double wall =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double data = r.t_end_s - first_scan_s;
            std::fprintf(stderr,
                         "rigmap: %llu scans, %.1f s of data, %.2fx real time, map %zu points\n",
                         static_cast<unsigned long long>(r.scan + 1),
                         data,
                         wall > 0.0 ? data / wall : 0.0,
                         r.map_points);
        }
    });

    rigmap::RunInfo info;
    info.registration = pipeline::method_name(cfg.method);
    info.saave = cfg.saave;
    if (!a.live) {
        info.input = a.log;
        rigmap::LogReader reader;
        if (!reader.open(a.log)) {
            std::fprintf(stderr, "rigmap: %s\n", reader.error().c_str());
            return 2;
        }
        rigmap::LogEvent ev;
        while (true) {
            const bool got = reader.next(ev);
            for (const auto& w : reader.warnings()) {
                diag.warn("log", a.log + ": " + w);
                info.log_warnings.push_back(w);
            }
            if (!got) break;
            mapper.on_event(ev.channel, ev.data, ev.event_num, ev.timestamp_us);
        }
    } else {
        info.input = "live " + (a.lcm_url.empty() ? std::string("(LCM default URL)") : a.lcm_url);
        const std::vector<std::string> chans = {a.prefix + channels::kRs16Msop,
                                                a.prefix + channels::kRs16Difop,
                                                a.prefix + channels::kImuMti30,
                                                a.prefix + channels::kImuVn100,
                                                a.prefix + channels::kCalibration};
        if (!live.start(a.lcm_url, chans)) {
            std::fprintf(stderr, "rigmap: %s\n", live.error().c_str());
            return 2;
        }
        std::signal(SIGINT, on_signal);
        std::signal(SIGTERM, on_signal);
        if (!a.quiet)
            std::fprintf(stderr, "rigmap: live, waiting for %s* (Ctrl-C ends)\n", a.prefix.c_str());
        rigmap::LiveEvent ev;
        int64_t n = 0;
        auto last = std::chrono::steady_clock::now();
        while (!g_stop) {
            if (live.pop(ev, 100)) {
                mapper.on_event(ev.channel, ev.data, n++, ev.recv_utime);
                last = std::chrono::steady_clock::now();
            } else if (a.idle_exit_s > 0.0 && n > 0 &&
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - last)
                               .count() > a.idle_exit_s) {
                break;
            }
        }
        // Whatever is still queued belongs to the run.
        while (live.pop(ev, 0)) mapper.on_event(ev.channel, ev.data, n++, ev.recv_utime);
        if (!a.quiet)
            std::fprintf(stderr,
                         "rigmap: %lld events, largest queue %zu\n",
                         static_cast<long long>(n),
                         live.max_queue());
    }
    info.ok = mapper.finish();
    live.stop();
    info.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    info.cpu_s = cpu_seconds();
    info.peak_rss_kb = peak_rss_kb();
    const auto& t = mapper.totals();
    const double data_s = t.last_data_s - t.first_data_s;
    std::fprintf(
        stderr,
        "rigmap: %s%s: %llu scans (%llu failed, %llu dropped), %.2f s of data in %.2f s "
        "(%.2fx real time, %.1f scans/s), map %zu points, peak RSS %ld kB, %llu warnings\n",
        info.registration.c_str(),
        cfg.saave ? "+saave" : "",
        static_cast<unsigned long long>(t.scans_processed),
        static_cast<unsigned long long>(t.scans_failed),
        static_cast<unsigned long long>(t.scans_dropped),
        data_s,
        info.wall_s,
        info.wall_s > 0 ? data_s / info.wall_s : 0.0,
        info.wall_s > 0 ? static_cast<double>(t.scans_processed) / info.wall_s : 0.0,
        mapper.map().size(),
        info.peak_rss_kb,
        static_cast<unsigned long long>(diag.total()));
    if (write && !out.finish(mapper, diag, info)) {
        std::fprintf(stderr, "rigmap: %s\n", out.error().c_str());
        return 3;
    }
    return info.ok ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    std::string err;
    if (!parse_args(argc, argv, a, err)) {
        std::fprintf(stderr, "rigmap: %s\n%s", err.c_str(), kUsage);
        return 1;
    }
    if (a.help) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    try {
        return run(a);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rigmap: error: %s\n", e.what());
        return 2;
    }
}
