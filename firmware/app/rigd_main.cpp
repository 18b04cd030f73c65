// rigd: the rig daemon. Exit status (util/exit_codes.hpp): 0 clean stop, 1 a resource could not
// be set up, 2 bad usage or configuration (one line per problem on stderr, naming the file,
// line and key).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "daemon/config.hpp"
#include "daemon/replay.hpp"
#include "daemon/rigd.hpp"
#include "util/json.hpp"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

constexpr const char* kAbout =
    "rigd: the rig daemon. Drives the RS-16 (UDP), the MTi-30 and the VN-100 (serial), stamps\n"
    "everything on CLOCK_MONOTONIC, runs SAAVE on the MTi-30 stream, publishes on LCM, sends\n"
    "the SAAVE state on SocketCAN and writes its own LCM log.\n"
    "  rigd --config FILE [--log-dir DIR] [--no-log] [--duration S] [--stats FILE] [-v]\n"
    "  rigd --check-config FILE\n"
    "  rigd --replay RUNDIR --out DIR [--config FILE]   offline: a run folder's captures\n"
    "       (rs16.pcap, mti30.cap, vn100.cap) through rigd on their own receive stamps into\n"
    "       DIR/rigd.lcm (config: RUNDIR/rigd.toml unless given; docs/rigd.md \"Replay\")";

struct Args {
    std::string config, check, stats_path, replay, out;
    bool no_log = false;
    tumble::rigd::RunOptions opt;
};

void add_options(CLI::App& app, Args& a) {
    app.add_option("--config", a.config, "TOML configuration (firmware/deploy/rigd.toml)")
        ->type_name("FILE");
    app.add_option("--check-config", a.check, "validate FILE and exit (0 valid, 2 invalid)")
        ->type_name("FILE");
    app.add_option("--log-dir", a.opt.log_dir_override, "write the log into DIR, not log.dir")
        ->type_name("DIR");
    app.add_flag("--no-log", a.no_log, "do not write a log (streaming only)");
    app.add_option("--duration", a.opt.duration_s, "stop after S seconds (tests, bench)")
        ->type_name("S")
        ->check(tumble::cli::non_negative());
    app.add_option("--stats", a.stats_path, "write run statistics as JSON to FILE at exit")
        ->type_name("FILE");
    app.add_flag("-v", a.opt.verbose, "print device state changes");
    app.add_option("--replay", a.replay, "replay the run folder RUNDIR offline (needs --out)")
        ->type_name("RUNDIR")
        ->check(CLI::ExistingDirectory);
    app.add_option("--out", a.out, "with --replay: write DIR/rigd.lcm")->type_name("DIR");
    app.footer("SIGINT and SIGTERM stop it cleanly (the log is flushed and closed): exit 0.");
}

// One latency histogram of --stats, in microseconds.
tumble::Json latency_json(const tumble::rigd::LatencyHistogram& h) {
    return {{"count", h.count()},
            {"p50", static_cast<double>(h.quantile_ns(0.5)) / 1000},
            {"p99", static_cast<double>(h.quantile_ns(0.99)) / 1000},
            {"max", static_cast<double>(h.max_ns()) / 1000}};
}

// --stats FILE (docs/rigd.md): counts, latencies, CPU and memory of the run.
void write_stats(const std::string& path, const tumble::rigd::RunStats& s) {
    tumble::Json j;
    j["msop"] = s.msop;
    j["difop"] = s.difop;
    j["mti30_frames"] = s.mti_frames;
    j["vn100_frames"] = s.vn_frames;
    j["saave"] = s.saave;
    j["saave_lever_arm"] = s.saave_lever_arm;
    j["can_frames"] = s.can_frames;
    j["published"] = s.published;
    j["lcm_errors"] = s.lcm_errors;
    j["log_events"] = s.log_events;
    j["log_dropped"] = s.log_dropped;
    j["log_state"] = s.log_state;
    j["log_file"] = s.log_file;
    j["msop_latency_us"] = latency_json(s.msop_latency);
    j["mti30_latency_us"] = latency_json(s.mti_latency);
    j["vn100_latency_us"] = latency_json(s.vn_latency);
    j["saave_latency_us"] = latency_json(s.saave_latency);
    j["can_latency_us"] = latency_json(s.can_latency);
    j["wakeups"] = s.wakeups;
    j["cpu_s"] = s.cpu_s;
    j["wall_s"] = s.wall_s;
    j["cpu_fraction"] = s.wall_s > 0 ? s.cpu_s / s.wall_s : 0.0;
    j["max_rss_kib"] = int64_t{s.max_rss_kib};
    std::ofstream(path) << tumble::json_pretty(j);
}

// rigd --replay RUNDIR --out DIR: the log rigd would have written from the run's captures.
int replay_main(const Args& a) {
    if (a.out.empty()) {
        std::fprintf(stderr, "rigd: --replay needs --out DIR\n");
        return tumble::kUsage;
    }
    const std::string config = a.config.empty() ? a.replay + "/rigd.toml" : a.config;
    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    const std::string out = a.out + "/rigd.lcm";
    tumble::rigd::ReplayResult r;
    std::string error;
    if (!tumble::rigd::replay_run_folder(a.replay, config, out, r, error)) {
        std::fprintf(stderr, "rigd: %s\n", error.c_str());
        return tumble::kFailure;
    }
    for (const auto& w : r.warnings) std::fprintf(stderr, "rigd: warning: %s\n", w.c_str());
    std::fprintf(
        stderr,
        "rigd: replayed %llu events (%llu MSOP, %llu DIFOP, %llu MTi-30, %llu VN-100 "
        "frames, %llu SAAVE states, %llu lever-arm updates; %llu other datagrams left out) "
        "into %s\n",
        static_cast<unsigned long long>(r.stats.events),
        static_cast<unsigned long long>(r.stats.msop),
        static_cast<unsigned long long>(r.stats.difop),
        static_cast<unsigned long long>(r.stats.mti_frames),
        static_cast<unsigned long long>(r.stats.vn_frames),
        static_cast<unsigned long long>(r.stats.saave),
        static_cast<unsigned long long>(r.stats.saave_lever_arm),
        static_cast<unsigned long long>(r.other_datagrams),
        out.c_str());
    return tumble::kOk;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, "rigd"};
    Args args;
    add_options(app, args);
    if (const auto rc = tumble::cli::parse(app, argc, argv)) return *rc;
    const std::string& check = args.check;
    if (!args.replay.empty()) return replay_main(args);
    tumble::rigd::RunOptions opt = args.opt;
    opt.log_enabled = !args.no_log;
    const std::string file = !check.empty() ? check : args.config;
    if (file.empty())
        return tumble::cli::usage_error(app, "no configuration given (--config FILE)");
    tumble::rigd::RigdConfig cfg;
    std::vector<std::string> errors;
    tumble::rigd::load_config(file, cfg, errors);
    for (const auto& e : errors) std::fprintf(stderr, "rigd: %s\n", e.c_str());
    if (!errors.empty()) return tumble::kUsage;
    if (!check.empty()) {
        std::printf("%s: ok\n", check.c_str());
        return tumble::kOk;
    }
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    tumble::rigd::RunStats stats;
    const int rc = tumble::rigd::run_daemon(cfg, opt, g_stop, &stats);
    if (rc == tumble::kOk && !args.stats_path.empty()) write_stats(args.stats_path, stats);
    return rc;
}
