// rigmap: the host mapper (docs/rigmap.md). Offline on an LCM log, or live on LCM. Exit status
// (util/exit_codes.hpp): 0 done, 1 an output or LCM could not be opened or written, 2 usage,
// config or input error (unreadable log, nothing mapped).
#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "io/lcm_log.hpp"
#include "io/proc_status.hpp"
#include "lcm/channels.hpp"
#include "live.hpp"
#include "outputs.hpp"
#include "pipeline/config.hpp"
#include "pipeline/mapper.hpp"
#include "rig/pose_t.hpp"

namespace {

using namespace tumble;

constexpr const char* kAbout =
    "rigmap: the host mapper (docs/rigmap.md).\n"
    "  rigmap LOG --out DIR [--registration icp|stretch] [--saave on|off] [--config FILE]\n"
    "  rigmap --live [--out DIR] [--lcm-url URL] [--idle-exit S] [...same options]\n"
    "Maps an LCM log of the rig (offline, as fast as it computes) or live LCM traffic (also from\n"
    "lcm-logplayer) into DIR: trajectory.tum, scans.tum, twist.csv, map.pcd, summary.json.\n"
    "Live mode publishes every state on RIG_POSE (rig.pose_t) and ends on SIGINT/SIGTERM or\n"
    "after --idle-exit S seconds without input.";

struct Args {
    std::string log, out, config, lcm_url, prefix, rig;
    std::string registration, saave;
    bool live = false, quiet = false;
    double idle_exit_s = 0.0;
};

void add_options(CLI::App& app, Args& a) {
    CLI::Option* log = app.add_option("LOG", a.log, "LCM log to map (offline)");
    CLI::Option* out = app.add_option("--out", a.out, "output folder")->type_name("DIR");
    app.add_flag("--live", a.live, "map live LCM traffic instead of a LOG")->excludes(log);
    log->needs(out);
    app.add_option("--registration", a.registration, "scan registration (default stretch)")
        ->check(CLI::IsMember({"icp", "stretch"}));
    app.add_option("--saave", a.saave, "SAAVE on the MTi-30 stream (default on)")
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option("--config", a.config, "TOML mapper configuration")->type_name("FILE");
    app.add_option("--lcm-url", a.lcm_url, "live: LCM URL (default: LCM's)")->type_name("URL");
    app.add_option("--idle-exit", a.idle_exit_s, "live: end after S seconds without input")
        ->type_name("S")
        ->check(tumble::cli::positive());
    app.add_option("--rig",
                   a.rig,
                   "take calibrations of this rig only (its name; default: the first one's)")
        ->type_name("NAME");
    app.add_option("--channel-prefix", a.prefix, "prefix of every channel read and written")
        ->type_name("P");
    app.add_flag("--quiet", a.quiet, "no progress lines");
    app.footer(
        "docs/rigmap.md describes inputs, outputs and bad-input behaviour. Bad input (an\n"
        "unreadable log, nothing mapped) exits 2; an output that cannot be written, 1.");
}

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double cpu_seconds() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

long peak_rss_kb() { return io::peak_rss_kib(); }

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

// The config file, then the command line over it. kOk or kUsage (messages printed).
int load_config(const Args& a, pipeline::MapperConfig& cfg, pipeline::RigOverrides& overrides) {
    if (!a.config.empty()) {
        std::ifstream f(a.config);
        if (!f) {
            std::fprintf(stderr, "rigmap: cannot read config file %s\n", a.config.c_str());
            return kUsage;
        }
        std::stringstream ss;
        ss << f.rdbuf();
        const auto errs = pipeline::parse_config(ss.str(), a.config, cfg, overrides);
        for (const auto& e : errs) std::fprintf(stderr, "rigmap: config: %s\n", e.c_str());
        if (!errs.empty()) return kUsage;
    }
    if (!a.registration.empty())
        cfg.method = a.registration == "icp" ? pipeline::Method::kIcp : pipeline::Method::kStretch;
    if (!a.saave.empty()) cfg.saave = a.saave == "on";
    cfg.channel_prefix = a.prefix;
    if (!a.rig.empty()) cfg.bind_rig = a.rig;
    return kOk;
}

// Every finished scan: into the outputs, onto RIG_POSE when live, and a progress line.
void watch_scans(const Args& a,
                 pipeline::Mapper& mapper,
                 rigmap::Outputs* out,
                 rigmap::LiveSource& live) {
    const std::string pose_channel = a.prefix + channels::kPose;
    const auto t0 = std::chrono::steady_clock::now();
    double first_scan_s = -1.0;
    mapper.set_scan_callback([=, &a, &live](const pipeline::ScanReport& r) mutable {
        if (out) out->scan(r);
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
}

// Offline: every event of the log. kOk, or kUsage when the log cannot be opened.
int map_log(const Args& a,
            pipeline::Mapper& mapper,
            pipeline::Diagnostics& diag,
            rigmap::RunInfo& info) {
    info.input = a.log;
    io::LogReader reader;
    if (!reader.open(a.log)) {
        std::fprintf(stderr, "rigmap: %s\n", reader.error().c_str());
        return kUsage;
    }
    io::LogEvent ev;
    while (true) {
        const bool got = reader.next(ev);
        for (const auto& w : reader.warnings()) {
            diag.warn("log", a.log + ": " + w);
            info.log_warnings.push_back(w);
        }
        if (!got) return kOk;
        mapper.on_event(ev.channel, ev.data, ev.event_num, ev.timestamp_us);
    }
}

// Live: LCM until SIGINT/SIGTERM or --idle-exit. kOk, or kFailure when LCM cannot be opened.
int map_live(const Args& a,
             pipeline::Mapper& mapper,
             rigmap::LiveSource& live,
             rigmap::RunInfo& info) {
    info.input = "live " + (a.lcm_url.empty() ? std::string("(LCM default URL)") : a.lcm_url);
    const std::vector<std::string> chans = {a.prefix + channels::kRs16Msop,
                                            a.prefix + channels::kRs16Difop,
                                            a.prefix + channels::kImuMti30,
                                            a.prefix + channels::kImuVn100,
                                            a.prefix + channels::kCalibration};
    if (!live.start(a.lcm_url, chans)) {
        std::fprintf(stderr, "rigmap: %s\n", live.error().c_str());
        return kFailure;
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
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - last).count() >
                       a.idle_exit_s) {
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
    return kOk;
}

void print_totals(const pipeline::Mapper& mapper,
                  const pipeline::Diagnostics& diag,
                  const rigmap::RunInfo& info) {
    const auto& t = mapper.totals();
    const double data_s = t.last_data_s - t.first_data_s;
    std::fprintf(
        stderr,
        "rigmap: %s%s: %llu scans (%llu failed, %llu dropped), %.2f s of data in %.2f s "
        "(%.2fx real time, %.1f scans/s), map %zu points, peak RSS %ld kB, %llu warnings\n",
        info.registration.c_str(),
        info.saave ? "+saave" : "",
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
}

int run(const Args& a) {
    pipeline::MapperConfig cfg;
    pipeline::RigOverrides overrides;
    if (const int rc = load_config(a, cfg, overrides); rc != kOk) return rc;
    pipeline::Diagnostics diag([](std::string_view l) {
        std::fprintf(stderr, "%.*s\n", static_cast<int>(l.size()), l.data());
    });
    pipeline::Mapper mapper(cfg, overrides, diag);
    rigmap::Outputs out;
    const bool write = !a.out.empty();
    if (write && !out.open(a.out)) {
        std::fprintf(stderr, "rigmap: %s\n", out.error().c_str());
        return kFailure;
    }
    rigmap::LiveSource live;
    const auto t0 = std::chrono::steady_clock::now();
    watch_scans(a, mapper, write ? &out : nullptr, live);
    rigmap::RunInfo info;
    info.registration = pipeline::method_name(cfg.method);
    info.saave = cfg.saave;
    const int rc = a.live ? map_live(a, mapper, live, info) : map_log(a, mapper, diag, info);
    if (rc != kOk) return rc;
    info.ok = mapper.finish();
    live.stop();
    info.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    info.cpu_s = cpu_seconds();
    info.peak_rss_kb = peak_rss_kb();
    print_totals(mapper, diag, info);
    for (const std::string& r : mapper.degraded_reasons())
        std::fprintf(stderr, "rigmap: degraded: %s\n", r.c_str());
    if (write && !out.finish(mapper, diag, info)) {
        std::fprintf(stderr, "rigmap: %s\n", out.error().c_str());
        return kFailure;
    }
    // Nothing mapped is the input's fault (no lidar, no IMU): the error names the channel.
    return info.ok ? kOk : kUsage;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, "rigmap"};
    Args a;
    add_options(app, a);
    if (const auto rc = cli::parse(app, argc, argv)) return *rc;
    if (!a.live && a.log.empty()) return cli::usage_error(app, "no LOG given (or --live)");
    try {
        return run(a);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rigmap: error: %s\n", e.what());
        return kFailure;
    }
}
