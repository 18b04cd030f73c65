// rigd: the rig daemon. Exit status: 0 clean stop, 1 runtime setup failure, 2 bad usage or
// configuration (one line per problem on stderr, naming the file, line and key).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/rigd.hpp"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

constexpr const char* kUsage =
    "usage: rigd --config FILE [--log-dir DIR] [--no-log] [--duration S] [--stats FILE] [-v]\n"
    "       rigd --check-config FILE\n"
    "\n"
    "The rig daemon: drives the RS-16 (UDP), the MTi-30 and the VN-100 (serial), stamps\n"
    "everything on CLOCK_MONOTONIC, runs SAAVE on the MTi-30 stream, publishes on LCM, sends\n"
    "the SAAVE state on SocketCAN and writes its own LCM log.\n"
    "  --config FILE        TOML configuration (firmware/deploy/rigd.toml is an example)\n"
    "  --check-config FILE  validate FILE and exit (0 valid, 2 invalid)\n"
    "  --log-dir DIR        write the log into DIR instead of log.dir\n"
    "  --no-log             do not write a log (streaming only)\n"
    "  --duration S         stop after S seconds (tests, bench)\n"
    "  --stats FILE         write run statistics as JSON to FILE at exit\n"
    "  -v                   print device state changes\n"
    "SIGINT and SIGTERM stop it cleanly (the log is flushed and closed).\n";

int usage(const std::string& why) {
    std::fprintf(stderr, "rigd: %s\n%s", why.c_str(), kUsage);
    return 2;
}

void write_stats(const std::string& path, const tumble::rigd::RunStats& s) {
    std::ofstream f(path);
    const auto lat = [&](const char* name, const tumble::rigd::LatencyHistogram& h) {
        f << "  \"" << name << "_latency_us\": {\"count\": " << h.count()
          << ", \"p50\": " << static_cast<double>(h.quantile_ns(0.5)) / 1000
          << ", \"p99\": " << static_cast<double>(h.quantile_ns(0.99)) / 1000
          << ", \"max\": " << static_cast<double>(h.max_ns()) / 1000 << "},\n";
    };
    f << "{\n";
    f << "  \"msop\": " << s.msop << ", \"difop\": " << s.difop
      << ", \"mti30_frames\": " << s.mti_frames << ", \"vn100_frames\": " << s.vn_frames
      << ", \"saave\": " << s.saave << ", \"can_frames\": " << s.can_frames << ",\n";
    f << "  \"published\": " << s.published << ", \"lcm_errors\": " << s.lcm_errors
      << ", \"log_events\": " << s.log_events << ", \"log_dropped\": " << s.log_dropped
      << ", \"log_state\": \"" << s.log_state << "\", \"log_file\": \"" << s.log_file << "\",\n";
    lat("msop", s.msop_latency);
    lat("mti30", s.mti_latency);
    lat("vn100", s.vn_latency);
    lat("saave", s.saave_latency);
    lat("can", s.can_latency);
    f << "  \"wakeups\": " << s.wakeups << ",\n";
    f << "  \"cpu_s\": " << s.cpu_s << ", \"wall_s\": " << s.wall_s
      << ", \"cpu_fraction\": " << (s.wall_s > 0 ? s.cpu_s / s.wall_s : 0.0)
      << ", \"max_rss_kib\": " << s.max_rss_kib << "\n}\n";
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string_view> a(argv + 1, argv + argc);
    std::string config, check, stats_path;
    tumble::rigd::RunOptions opt;
    for (size_t i = 0; i < a.size(); ++i) {
        const auto need = [&](std::string& out) {
            if (i + 1 >= a.size()) return false;
            out = std::string(a[++i]);
            return true;
        };
        if (a[i] == "-h" || a[i] == "--help") {
            std::fputs(kUsage, stdout);
            return 0;
        } else if (a[i] == "--config") {
            if (!need(config)) return usage("--config needs a FILE");
        } else if (a[i] == "--check-config") {
            if (!need(check)) return usage("--check-config needs a FILE");
        } else if (a[i] == "--log-dir") {
            if (!need(opt.log_dir_override)) return usage("--log-dir needs a DIR");
        } else if (a[i] == "--no-log") {
            opt.log_enabled = false;
        } else if (a[i] == "--duration") {
            std::string s;
            if (!need(s)) return usage("--duration needs seconds");
            char* end = nullptr;
            opt.duration_s = std::strtod(s.c_str(), &end);
            if (end == s.c_str() || *end || opt.duration_s < 0)
                return usage("--duration: bad number '" + s + "'");
        } else if (a[i] == "--stats") {
            if (!need(stats_path)) return usage("--stats needs a FILE");
        } else if (a[i] == "-v") {
            opt.verbose = true;
        } else {
            return usage("unknown argument '" + std::string(a[i]) + "'");
        }
    }
    const std::string file = !check.empty() ? check : config;
    if (file.empty()) return usage("no configuration given (--config FILE)");
    tumble::rigd::RigdConfig cfg;
    std::vector<std::string> errors;
    tumble::rigd::load_config(file, cfg, errors);
    for (const auto& e : errors) std::fprintf(stderr, "rigd: %s\n", e.c_str());
    if (!errors.empty()) return 2;
    if (!check.empty()) {
        std::printf("%s: ok\n", check.c_str());
        return 0;
    }
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    tumble::rigd::RunStats stats;
    const int rc = tumble::rigd::run_daemon(cfg, opt, g_stop, &stats);
    if (rc == 0 && !stats_path.empty()) write_stats(stats_path, stats);
    return rc;
}
