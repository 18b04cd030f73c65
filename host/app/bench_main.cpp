// rigmap_bench: the cost figures of docs/rigmap.md ("Figures", the docs/design.md metric "cost":
// the real-time factor of each stage on one core). Maps one LCM log N times per configuration in
// this one process, configurations interleaved (icp, stretch, icp, ...) so machine load hits
// them alike, and prints per configuration: scans per second of thread CPU time, its ratio to
// the RS-16's 10 Hz, the time of each stage per scan, peak RSS of the run, start-to-end error
// against truth.tum when given, and the Stretch/ICP cost ratio. Exit status
// (util/exit_codes.hpp): 0 done, 2 usage, config or input error.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "icp/cpu_time.hpp"
#include "io/lcm_log.hpp"
#include "io/proc_status.hpp"
#include "pipeline/config.hpp"
#include "pipeline/mapper.hpp"

namespace {

using namespace tumble;

constexpr const char* kAbout =
    "rigmap_bench: maps LOG N times (default 3) per registration method in one process,\n"
    "interleaved, and prints scans/s of thread CPU time, x real time (/ 10 Hz), ms per scan of\n"
    "each stage, peak RSS per run (VmHWM, reset before each run), the Stretch/ICP cost ratio\n"
    "and, with --truth, the start-to-end error (docs/rigmap.md \"Figures\"). The log is read\n"
    "into memory first.";

struct Args {
    std::string log_path, config_path, truth_path, methods = "icp,stretch", saave;
    int repeat = 3;
};

void add_options(CLI::App& app, Args& a) {
    app.add_option("LOG", a.log_path, "LCM log to map")->required();
    app.add_option("--repeat", a.repeat, "runs per registration method")
        ->type_name("N")
        ->check(cli::positive());
    app.add_option(
           "--registration", a.methods, "comma list of icp and stretch (default icp,stretch)")
        ->type_name("LIST");
    app.add_option("--saave", a.saave, "SAAVE on the MTi-30 stream (default: the config's)")
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option("--config", a.config_path, "TOML mapper configuration")->type_name("FILE");
    app.add_option("--truth", a.truth_path, "ground truth for the start-to-end error")
        ->type_name("truth.tum");
}

constexpr double kSensorRateHz = 10.0;  // RS-16 at 600 rpm (paper §5)

struct Event {
    std::string channel;
    std::vector<uint8_t> data;
    int64_t num = 0, t_us = 0;
};

// Per-scan stage times [s] summed over a run; the stage names of docs/rigmap.md.
struct Stages {
    double filters = 0, imu = 0, deskew = 0, match = 0, minimise = 0, stretch = 0, place = 0;
    double map_insert = 0, states = 0;
};

struct RunResult {
    double cpu_s = 0, wall_s = 0, data_s = 0;
    uint64_t scans = 0, failed = 0, iterations = 0;
    std::size_t map_points = 0;
    long rss_before_kb = 0, peak_rss_kb = 0;
    Stages st;
    bool have_error = false;
    double err_m = 0, err_deg = 0, travelled_m = 0;
};

// Linux >= 4.0: "5" resets the peak RSS (VmHWM) to the current RSS, so each run gets its own.
void reset_peak_rss() {
    std::ofstream f("/proc/self/clear_refs");
    f << "5";
}

struct Pose {
    double t = 0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
};

std::vector<Pose> load_tum(const std::string& path) {
    std::vector<Pose> out;
    std::ifstream f(path);
    std::string line;
    while (std::getline(f, line)) {
        std::istringstream ss(line);
        double v[8];
        int n = 0;
        while (n < 8 && ss >> v[n]) ++n;
        if (n != 8) continue;  // header or comment
        Pose p;
        p.t = v[0];
        p.T.linear() = Eigen::Quaterniond(v[7], v[4], v[5], v[6]).normalized().toRotationMatrix();
        p.T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
        out.push_back(p);
    }
    return out;
}

// Truth interpolated at t (linear position, slerped rotation), clamped at its ends.
Eigen::Isometry3d truth_at(const std::vector<Pose>& tru, double t) {
    const auto it = std::upper_bound(
        tru.begin(), tru.end(), t, [](double x, const Pose& p) { return x < p.t; });
    if (it == tru.begin()) return tru.front().T;
    if (it == tru.end()) return tru.back().T;
    const Pose& a = *(it - 1);
    const Pose& b = *it;
    const double u = (t - a.t) / (b.t - a.t);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(a.T.linear())
                     .slerp(u, Eigen::Quaterniond(b.T.linear()))
                     .toRotationMatrix();
    T.translation() = (1 - u) * a.T.translation() + u * b.T.translation();
    return T;
}

Eigen::Isometry3d iso(const pipeline::LidarState& s) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = s.q_map_lidar.toRotationMatrix();
    T.translation() = s.p_map_lidar_m;
    return T;
}

RunResult run_once(const std::vector<Event>& events,
                   const pipeline::MapperConfig& cfg,
                   const pipeline::RigOverrides& ov,
                   const std::vector<Pose>& truth) {
    RunResult r;
    malloc_trim(0);  // the previous run's memory back to the system, so VmHWM is this run's
    r.rss_before_kb = io::proc_status_kib("VmRSS");
    reset_peak_rss();
    pipeline::Diagnostics diag;  // silent: warnings are counted, not printed
    bool have_first = false;
    pipeline::LidarState first, last;
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = icp::thread_cpu_s();
    {
        pipeline::Mapper mapper(cfg, ov, diag);
        mapper.set_scan_callback([&](const pipeline::ScanReport& rep) {
            if (rep.states.empty()) return;
            if (!have_first) first = rep.states.front();
            have_first = true;
            last = rep.states.back();
            Stages& s = r.st;
            s.filters += rep.time_preprocess_s;
            s.imu += rep.time_imu_s;
            s.deskew += rep.time_deskew_s;
            s.match += rep.icp.time_match_s;
            s.minimise += rep.icp.time_minimise_s;
            // The stretcher's solve runs inside the ICP's placement callback.
            const double stretch = std::min(rep.stretch_time_s, rep.icp.time_place_s);
            s.stretch += stretch;
            s.place += rep.icp.time_place_s - stretch;
            s.map_insert += rep.time_map_insert_s;
            s.states += rep.time_map_s - rep.time_map_insert_s;
        });
        for (const Event& e : events) mapper.on_event(e.channel, e.data, e.num, e.t_us);
        mapper.finish();
        const auto& t = mapper.totals();
        r.scans = t.scans_processed;
        r.failed = t.scans_failed;
        r.iterations = t.icp_iterations;
        r.data_s = t.last_data_s - t.first_data_s;
        r.map_points = mapper.map().size();
        r.cpu_s = icp::thread_cpu_s() - c0;  // the map's destruction is not part of a run
    }
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    r.peak_rss_kb = io::proc_status_kib("VmHWM");
    if (have_first && truth.size() >= 2) {
        // Start-to-end transform (docs/slam-evaluation.md): the map frame's choice cancels.
        const Eigen::Isometry3d e = iso(first).inverse() * iso(last);
        const Eigen::Isometry3d g =
            truth_at(truth, first.t_s).inverse() * truth_at(truth, last.t_s);
        const Eigen::Isometry3d E = g.inverse() * e;
        r.have_error = true;
        r.err_m = E.translation().norm();
        r.err_deg = Eigen::AngleAxisd(E.linear()).angle() * 180.0 / std::numbers::pi;
        r.travelled_m = g.translation().norm();
    }
    return r;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The run whose CPU time is the median: its stage split and memory are reported.
const RunResult& median_run(const std::vector<RunResult>& runs) {
    std::vector<std::size_t> idx(runs.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
        return runs[a].cpu_s < runs[b].cpu_s;
    });
    return runs[idx[idx.size() / 2]];
}

int bad_input(const std::string& msg) {
    std::fprintf(stderr, "rigmap_bench: %s (see rigmap_bench --help)\n", msg.c_str());
    return kUsage;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, "rigmap_bench"};
    Args args;
    add_options(app, args);
    if (const auto rc = cli::parse(app, argc, argv)) return *rc;

    // Whatever throws below (a library's exception) is a failure of the work: exit 1, said.
    try {
        return [&]() -> int {
            const std::string &log_path = args.log_path, &config_path = args.config_path;
            const std::string &truth_path = args.truth_path, &methods = args.methods,
                              &saave = args.saave;
            const int repeat = args.repeat;

            pipeline::MapperConfig base;
            pipeline::RigOverrides ov;
            if (!config_path.empty()) {
                std::ifstream f(config_path);
                if (!f) return bad_input("cannot read " + config_path);
                std::stringstream ss;
                ss << f.rdbuf();
                const auto errs = pipeline::parse_config(ss.str(), config_path, base, ov);
                for (const auto& e : errs)
                    std::fprintf(stderr, "rigmap_bench: config: %s\n", e.c_str());
                if (!errs.empty()) return kUsage;
            }
            if (!saave.empty()) base.saave = saave == "on";
            std::vector<pipeline::Method> cfgs;
            std::stringstream ms(methods);
            for (std::string m; std::getline(ms, m, ',');) {
                if (m == "icp") {
                    cfgs.push_back(pipeline::Method::kIcp);
                } else if (m == "stretch") {
                    cfgs.push_back(pipeline::Method::kStretch);
                } else {
                    return cli::usage_error(
                        app,
                        "--registration takes a comma list of icp and stretch, not '" + m + "'");
                }
            }

            std::vector<Event> events;
            {
                io::LogReader reader;
                if (!reader.open(log_path)) {
                    std::fprintf(stderr, "rigmap_bench: %s\n", reader.error().c_str());
                    return kUsage;
                }
                io::LogEvent ev;
                while (reader.next(ev))
                    events.push_back({ev.channel, ev.data, ev.event_num, ev.timestamp_us});
            }
            const std::vector<Pose> truth =
                truth_path.empty() ? std::vector<Pose>{} : load_tum(truth_path);
            if (!truth_path.empty() && truth.size() < 2)
                return bad_input("no poses in " + truth_path);

            std::vector<std::vector<RunResult>> runs(cfgs.size());
            for (int k = 0; k < repeat; ++k)
                for (std::size_t c = 0; c < cfgs.size(); ++c) {
                    pipeline::MapperConfig cfg = base;
                    cfg.method = cfgs[c];
                    runs[c].push_back(run_once(events, cfg, ov, truth));
                }

            const RunResult& any = runs[0][0];
            std::printf(
                "rigmap_bench %s: %zu events, %.2f s of data, %llu scans, %d runs per config, "
                "thread CPU time (one core), medians\n",
                log_path.c_str(),
                events.size(),
                any.data_s,
                static_cast<unsigned long long>(any.scans),
                repeat);
            std::printf("%-8s %8s %7s %8s %8s %6s %5s %9s %9s %9s %s\n",
                        "config",
                        "scans/s",
                        "x10Hz",
                        "ms/scan",
                        "cpu_s",
                        "wall_s",
                        "fail",
                        "icp_iter",
                        "map_pts",
                        "RSS_MB",
                        "start-to-end");
            std::vector<double> cost_per_scan(cfgs.size());
            for (std::size_t c = 0; c < cfgs.size(); ++c) {
                std::vector<double> cpu, wall;
                for (const auto& r : runs[c]) {
                    cpu.push_back(r.cpu_s);
                    wall.push_back(r.wall_s);
                }
                const RunResult& m = median_run(runs[c]);
                const double scans = static_cast<double>(m.scans);
                const double cpu_med = median(cpu);
                cost_per_scan[c] = cpu_med / std::max(scans, 1.0);
                const double sps = scans / cpu_med;
                char err[96] = "-";
                if (m.have_error)
                    std::snprintf(err,
                                  sizeof err,
                                  "%.3f m %.2f deg over %.2f m",
                                  m.err_m,
                                  m.err_deg,
                                  m.travelled_m);
                std::printf("%-8s %8.1f %7.2f %8.2f %8.3f %6.2f %5llu %9llu %9zu %9.1f %s\n",
                            pipeline::method_name(cfgs[c]),
                            sps,
                            sps / kSensorRateHz,
                            1e3 * cost_per_scan[c],
                            cpu_med,
                            median(wall),
                            static_cast<unsigned long long>(m.failed),
                            static_cast<unsigned long long>(m.iterations),
                            m.map_points,
                            static_cast<double>(m.peak_rss_kb) / 1024.0,
                            err);
            }
            std::printf(
                "ms per scan by stage (median run; map = new points, normals, far-cell removal; "
                "other = decode, assembly, SAAVE, prior):\n");
            std::printf("%-8s %7s %7s %7s %7s %8s %7s %7s %7s %7s %9s\n",
                        "config",
                        "filters",
                        "imu",
                        "deskew",
                        "match",
                        "minimise",
                        "stretch",
                        "place",
                        "map",
                        "states",
                        "other");
            for (std::size_t c = 0; c < cfgs.size(); ++c) {
                const RunResult& m = median_run(runs[c]);
                const Stages& s = m.st;
                const double k = 1e3 / std::max(static_cast<double>(m.scans), 1.0);
                const double staged = s.filters + s.imu + s.deskew + s.match + s.minimise +
                                      s.stretch + s.place + s.map_insert + s.states;
                std::printf("%-8s %7.2f %7.2f %7.2f %7.2f %8.2f %7.2f %7.2f %7.2f %7.2f %9.2f\n",
                            pipeline::method_name(cfgs[c]),
                            k * s.filters,
                            k * s.imu,
                            k * s.deskew,
                            k * s.match,
                            k * s.minimise,
                            k * s.stretch,
                            k * s.place,
                            k * s.map_insert,
                            k * s.states,
                            k * (m.cpu_s - staged));
            }
            for (std::size_t c = 0; c < cfgs.size(); ++c)
                if (cfgs[c] == pipeline::Method::kStretch)
                    for (std::size_t i = 0; i < cfgs.size(); ++i)
                        if (cfgs[i] == pipeline::Method::kIcp)
                            std::printf("stretch/icp cost ratio (CPU per scan): %.2f\n",
                                        cost_per_scan[c] / cost_per_scan[i]);
            std::printf(
                "peak RSS is per run (VmHWM reset before it); the process held %.1f MB before "
                "the first run (the log in memory)\n",
                static_cast<double>(runs[0][0].rss_before_kb) / 1024.0);
            return 0;
        }();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rigmap_bench: %s\n", e.what());
        return tumble::kFailure;
    }
}
