// rigsim: the simulator of the rig and its world (docs/rigsim.md). Exit status
// (util/exit_codes.hpp): 0 done, 1 a run could not be simulated or written, 2 usage or input.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "run.hpp"
#include "scenes.hpp"

using namespace tumble::rigsim;

namespace {

constexpr const char* kAbout =
    "rigsim: simulated tumbling-rig runs with ground truth (docs/rigsim.md)";

struct Args {
    std::string cmd, suite, out;
    uint64_t seed = 0, first_seed = 0;
    int runs = 32;
    double duration = 0.0;
    RunOptions opt;
    std::vector<std::string> dirs;
};

// The options of anything that simulates: length, LCM log, the sensor models' knobs.
void add_run_options(CLI::App& cmd, Args& a) {
    cmd.add_option("--duration", a.duration, "seconds simulated (default: the scenario's)")
        ->type_name("S")
        ->check(tumble::cli::non_negative());
    cmd.add_flag("--lcm", a.opt.lcm, "also write run.lcm");
    cmd.add_option("--mti-gyro-clip", a.opt.mti30_gyro_clip_radps, "MTi-30 gyro clip [rad/s]")
        ->type_name("R")
        ->capture_default_str()
        ->check(tumble::cli::positive());
    cmd.add_option("--imu-rate", a.opt.imu_rate_hz, "IMU sample rate")
        ->type_name("HZ")
        ->capture_default_str()
        ->check(tumble::cli::positive());
    cmd.add_option_function<std::string>(
           "--calibration",
           [&a](const std::string& v) { a.opt.calibration_errors = v == "measured"; },
           "the log's calibration: measured (COM and sensor poses with drawn errors, "
           "docs/rigsim.md) or exact (the truth)")
        ->type_name("measured|exact")
        ->default_str("measured")
        ->check(CLI::IsMember({"measured", "exact"}));
    cmd.add_option_function<std::string>(
           "--timing",
           [&a](const std::string& v) { a.opt.sync_device_clocks = v == "sync"; },
           "run.lcm's times: sync (rigd syncs the device clocks) or receive (receive stamps "
           "alone, as the paper's rig had them)")
        ->type_name("sync|receive")
        ->default_str("sync")
        ->check(CLI::IsMember({"sync", "receive"}));
}

void add_suite_arg(CLI::App& cmd, Args& a) {
    cmd.add_option("SUITE", a.suite, "tigs or hrmc")
        ->required()
        ->check(CLI::IsMember({"tigs", "hrmc"}));
}

void add_seeds(CLI::App& cmd, Args& a) {
    cmd.add_option("--runs", a.runs, "number of runs")
        ->type_name("N")
        ->capture_default_str()
        ->check(tumble::cli::positive());
    cmd.add_option("--first-seed", a.first_seed, "seed of the first run (then +1 each)")
        ->type_name("N")
        ->capture_default_str();
}

void add_commands(CLI::App& app, Args& a) {
    for (const char* suite : {"tigs", "hrmc"}) {
        CLI::App* run = app.add_subcommand(suite, std::string("one run of ") + suite + " into DIR");
        run->add_option("--seed", a.seed, "scenario seed")->type_name("N")->capture_default_str();
        run->add_option("--out", a.out, "run folder")->type_name("DIR")->required();
        add_run_options(*run, a);
    }
    CLI::App* suite = app.add_subcommand(
        "suite", "a whole suite: DIR/run_000 ... (seeds first-seed ...), progress on stderr");
    add_suite_arg(*suite, a);
    add_seeds(*suite, a);
    suite->add_option("--out", a.out, "folder of the runs")->type_name("DIR")->required();
    add_run_options(*suite, a);
    CLI::App* survey = app.add_subcommand(
        "survey",
        "the motion and IMU statistics of a suite's seeds without ray casting or files (fast),\n"
        "each against the suite's target range (docs/rigsim.md)");
    add_suite_arg(*survey, a);
    add_seeds(*survey, a);
    add_run_options(*survey, a);
    CLI::App* stats = app.add_subcommand(
        "stats", "statistics of run folders (or folders of runs) beside the paper's Table 1");
    stats->add_option("DIR", a.dirs, "run folders or folders of runs")->required();
    CLI::App* bench = app.add_subcommand(
        "bench", "speed: simulated seconds per wall-clock second, per stage, one core");
    bench->add_option("SUITE", a.suite, "tigs (default) or hrmc")
        ->check(CLI::IsMember({"tigs", "hrmc"}));
    add_run_options(*bench, a);
    app.require_subcommand(1);
    app.footer(
        "run folder: rs16.pcap, mti30.cap, vn100.cap, truth.tum, truth_omega.csv, scene.pcd,\n"
        "run.yaml (and run.lcm with --lcm). Same seed, same bytes. No run.yaml under the\n"
        "folders given to stats exits 2.");
}

Scenario make(const std::string& suite, uint64_t seed, double duration) {
    return suite == "tigs" ? make_tigs(seed, duration) : make_hrmc(seed, duration);
}

RunStats one_run(const Args& a, uint64_t seed, const std::string& dir) {
    const Scenario sc = make(a.suite, seed, a.duration);
    RunOutput out = simulate_run(sc, a.opt);
    write_run_folder(dir, sc, a.opt, out);
    return out.stats;
}

void collect(const std::filesystem::path& p, std::vector<std::filesystem::path>* runs) {
    if (std::filesystem::exists(p / "run.yaml")) {
        runs->push_back(p);
        return;
    }
    if (!std::filesystem::is_directory(p)) return;
    std::vector<std::filesystem::path> kids;
    for (const auto& e : std::filesystem::directory_iterator(p))
        if (e.is_directory()) kids.push_back(e.path());
    std::sort(kids.begin(), kids.end());
    for (const auto& k : kids) collect(k, runs);
}

int stats(const Args& a) {
    std::vector<std::filesystem::path> runs;
    for (const std::string& d : a.dirs) collect(d, &runs);
    if (runs.empty()) {
        std::fprintf(stderr, "rigsim stats: no run.yaml under the folders given\n");
        return tumble::kUsage;
    }
    struct Agg {
        int n = 0, sat_runs = 0, episodes = 0;
        double amax = 0, atrue = 0, wmax = 0, wmin = 1e9, amin = 1e9, sat_time = 0, dur = 0;
        double axis_max = 0, axis_min = 1e9, disp_max = 0, disp_min = 1e9;
    };
    std::map<std::string, Agg> by_suite;
    std::printf("%-40s %-5s %9s %9s %9s %6s %8s %7s\n",
                "run",
                "suite",
                "max|a|",
                "true|a|",
                "max|w|",
                "sat_ep",
                "sat_s",
                "dur_s");
    for (const auto& r : runs) {
        std::ifstream f(r / "run.yaml");
        std::stringstream ss;
        ss << f.rdbuf();
        const std::string text = ss.str();
        const RunYaml run_yaml = read_run_yaml(text);
        const auto& m = run_yaml.statistics;
        const std::string suite = run_yaml.suite.empty() ? "?" : run_yaml.suite;
        const auto g = [&](const char* k) {
            const auto it = m.find(k);
            return it == m.end() ? 0.0 : it->second;
        };
        Agg& A = by_suite[suite];
        ++A.n;
        A.amax = std::max(A.amax, g("max_accel_mps2"));
        A.amin = std::min(A.amin, g("max_accel_mps2"));
        A.atrue = std::max(A.atrue, g("max_accel_true_mps2"));
        A.axis_max = std::max(A.axis_max, g("max_accel_axis_mps2"));
        A.axis_min = std::min(A.axis_min, g("max_accel_axis_mps2"));
        A.disp_max = std::max(A.disp_max, g("displacement_m"));
        A.disp_min = std::min(A.disp_min, g("displacement_m"));
        A.wmax = std::max(A.wmax, g("max_omega_radps"));
        A.wmin = std::min(A.wmin, g("max_omega_radps"));
        A.episodes += static_cast<int>(g("mti30_sat_episodes"));
        A.sat_time += g("mti30_sat_time_s");
        A.sat_runs += g("mti30_sat_episodes") > 0 ? 1 : 0;
        A.dur += g("duration_s");
        std::printf("%-40s %-5s %9.1f %9.1f %9.2f %6d %8.2f %7.2f\n",
                    r.string().c_str(),
                    suite.c_str(),
                    g("max_accel_mps2"),
                    g("max_accel_true_mps2"),
                    g("max_omega_radps"),
                    static_cast<int>(g("mti30_sat_episodes")),
                    g("mti30_sat_time_s"),
                    g("duration_s"));
    }
    std::printf("\n%-34s %-22s %-22s\n", "", "simulated", "paper Table 1");
    for (const auto& [suite, A] : by_suite) {
        const bool tigs = suite == "tigs";
        std::printf("suite %s (%d runs)\n", suite.c_str(), A.n);
        std::printf("  %-32s %-22d %-22s\n", "runs", A.n, "32");
        std::printf("  %-32s %-22s %-22s\n",
                    "max acceleration [m/s^2] (VN-100)",
                    (std::to_string(static_cast<int>(std::lround(A.amax))) + " (runs " +
                     std::to_string(static_cast<int>(std::lround(A.amin))) + "-)")
                        .c_str(),
                    tigs ? "157.8" : "66.6");
        char ax[64];
        std::snprintf(ax, sizeof ax, "%.0f (runs %.0f-)", A.axis_max, A.axis_min);
        std::printf("  %-32s %-22s %-22s\n",
                    "largest VN-100 axis [m/s^2]",
                    ax,
                    tigs ? "157.8 (16 g range)" : "66.6");
        std::printf("  %-32s %-22.1f %-22s\n", "max true specific force [m/s^2]", A.atrue, "-");
        std::snprintf(ax, sizeof ax, "%.1f-%.1f", A.disp_min, A.disp_max);
        std::printf(
            "  %-32s %-22s %-22s\n", "start-to-end displacement [m]", ax, tigs ? "5-10" : "-");
        char w[64];
        std::snprintf(w, sizeof w, "%.1f (runs %.1f-)", A.wmax, A.wmin);
        std::printf("  %-32s %-22s %-22s\n", "max angular speed [rad/s]", w, tigs ? "18.6" : "6.0");
        std::snprintf(w, sizeof w, "%d in %d runs", A.episodes, A.sat_runs);
        std::printf("  %-32s %-22s %-22s\n",
                    "MTi-30 gyro saturation episodes",
                    w,
                    tigs ? "gyro, accel saturated" : "none");
        std::snprintf(w,
                      sizeof w,
                      "%.2f s (%.1f %%)",
                      A.sat_time,
                      100.0 * A.sat_time / std::max(A.dur, 1e-9));
        std::printf("  %-32s %-22s %-22s\n", "time MTi-30 gyro saturated", w, "-");
    }
    return 0;
}

// Target ranges of a suite (the issue's and paper Table 1's): a run outside one is flagged.
struct Range {
    const char* name;
    double lo, hi;
};

int survey(const Args& a) {
    const bool tigs = a.suite == "tigs";
    // TIGS: pushed down the hill, tumbling 5-10 m in 10-15 s, peaks 12-19 rad/s, VN-100
    // impacts 50-160 m/s^2, the MTi-30 saturating in every run. HRMC: <= 6 rad/s, <= 66 m/s^2.
    const Range r_w = tigs ? Range{"max|w|", 12.0, 19.0} : Range{"max|w|", 0.0, 6.0};
    // The paper's 157.8 m/s^2 is the VN-100's own reading, whose axes clip at 16 g (156.9):
    // compared with the largest axis reading here; the norm is printed beside it.
    const Range r_a = tigs ? Range{"axis|a|", 50.0, 160.0} : Range{"axis|a|", 0.0, 66.0};
    const Range r_d = tigs ? Range{"disp", 5.0, 10.0} : Range{"disp", 0.0, 1e9};
    const Range r_t = tigs ? Range{"dur", 10.0, 16.0} : Range{"dur", 10.0, 20.0};
    RunOptions opt = a.opt;
    opt.lidar = false;
    std::printf("%5s %5s %7s %7s %7s %8s %8s %8s %9s %6s  %s\n",
                "seed",
                "draws",
                "dur_s",
                "rest_s",
                "disp_m",
                "max|w|",
                "axis|a|",
                "max|a|",
                "true|a|",
                "sat_ep",
                "outside the target");
    int n_out = 0, n_sat = 0;
    double lo_w = 1e9, hi_w = 0, lo_a = 1e9, hi_a = 0, lo_d = 1e9, hi_d = 0;
    for (int i = 0; i < a.runs; ++i) {
        const uint64_t seed = a.first_seed + static_cast<uint64_t>(i);
        const Scenario sc = make(a.suite, seed, a.duration);
        const RunStats st = simulate_run(sc, opt).stats;
        std::string flags;
        const auto check = [&](const Range& r, double v) {
            if (v < r.lo || v > r.hi) flags += std::string(flags.empty() ? "" : ", ") + r.name;
        };
        check(r_w, st.max_omega_radps);
        check(r_a, st.max_accel_axis_mps2);
        check(r_d, st.displacement_m);
        check(r_t, st.duration_s);
        if (tigs && st.mti30_sat_episodes == 0)
            flags += std::string(flags.empty() ? "" : ", ") + "no saturation";
        // The start must be static (SLAM takes gravity and the gyro bias from it).
        double w_before = 0.0;
        for (const Kinematics& k : sc.traj)
            if (k.t_s < sc.t_push_s) w_before = std::max(w_before, k.s.w_radps.norm());
        if (w_before > 1e-6)
            flags += std::string(flags.empty() ? "" : ", ") + "moves before the push";
        n_out += flags.empty() ? 0 : 1;
        n_sat += st.mti30_sat_episodes > 0 ? 1 : 0;
        lo_w = std::min(lo_w, st.max_omega_radps), hi_w = std::max(hi_w, st.max_omega_radps);
        lo_a = std::min(lo_a, st.max_accel_axis_mps2),
        hi_a = std::max(hi_a, st.max_accel_axis_mps2);
        lo_d = std::min(lo_d, st.displacement_m), hi_d = std::max(hi_d, st.displacement_m);
        std::printf("%5llu %5d %7.2f %7.2f %7.2f %8.2f %8.1f %8.1f %9.1f %6d  %s\n",
                    static_cast<unsigned long long>(seed),
                    sc.draws,
                    st.duration_s,
                    st.rest_s,
                    st.displacement_m,
                    st.max_omega_radps,
                    st.max_accel_axis_mps2,
                    st.max_accel_mps2,
                    st.max_accel_true_mps2,
                    st.mti30_sat_episodes,
                    flags.c_str());
        std::fflush(stdout);
    }
    std::printf(
        "\n%s, %d runs: max|w| %.1f-%.1f rad/s (target %.0f-%.0f), VN-100 largest axis |a| "
        "%.0f-%.0f "
        "m/s^2 (%.0f-%.0f), displacement %.1f-%.1f m, MTi-30 saturated in %d; %d runs "
        "outside a target\n",
        a.suite.c_str(),
        a.runs,
        lo_w,
        hi_w,
        r_w.lo,
        r_w.hi,
        lo_a,
        hi_a,
        r_a.lo,
        r_a.hi,
        lo_d,
        hi_d,
        n_sat,
        n_out);
    return 0;
}

int bench(const Args& a) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    const Scenario sc = make(a.suite, 1, a.duration);
    const double t_phys = std::chrono::duration<double>(Clock::now() - t0).count();
    const RunOutput out = simulate_run(sc, a.opt);
    const double sim_s = sc.traj.back().t_s;
    const double total = t_phys + out.seconds_imu + out.seconds_lidar;
    std::printf("rigsim bench: %s, %.2f s simulated, one core\n", a.suite.c_str(), sim_s);
    std::printf("  physics (%.0f Hz)      %7.3f s wall  %8.1f x real time\n",
                1.0 / sc.dt_s,
                t_phys,
                sim_s / t_phys);
    std::printf("  IMUs + truth           %7.3f s wall  %8.1f x real time\n",
                out.seconds_imu,
                sim_s / out.seconds_imu);
    std::printf(
        "  RS-16 (%lld rays)  %7.3f s wall  %8.1f x real time  (%.0f ns/ray)\n",
        static_cast<long long>(out.stats.rays),
        out.seconds_lidar,
        sim_s / out.seconds_lidar,
        out.seconds_lidar / static_cast<double>(std::max<int64_t>(1, out.stats.rays)) * 1e9);
    std::printf("  total (without disk)   %7.3f s wall  %8.2f x real time\n", total, sim_s / total);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, "rigsim"};
    Args a;
    add_commands(app, a);
    if (const auto rc = tumble::cli::parse(app, argc, argv)) return *rc;
    a.cmd = app.get_subcommands().front()->get_name();  // exactly one is required
    if (a.cmd == "tigs" || a.cmd == "hrmc") a.suite = a.cmd;
    if (a.cmd == "bench") {
        if (a.suite.empty()) a.suite = "tigs";
        if (a.duration <= 0.0) a.duration = 5.0;
    }
    try {
        if (a.cmd == "stats") return stats(a);
        if (a.cmd == "bench") return bench(a);
        if (a.cmd == "survey") return survey(a);
        if (a.cmd == "suite") {
            for (int i = 0; i < a.runs; ++i) {
                const auto t0 = std::chrono::steady_clock::now();
                char name[32];
                std::snprintf(name, sizeof name, "run_%03d", i);
                const uint64_t seed = a.first_seed + static_cast<uint64_t>(i);
                const RunStats s = one_run(a, seed, a.out + "/" + name);
                std::fprintf(
                    stderr,
                    "[%2d/%d] %s seed %llu: %.1f s, max|w| %.1f rad/s, max|a| %.0f m/s^2, %d sat. "
                    "episodes (%.1f s wall)\n",
                    i + 1,
                    a.runs,
                    name,
                    static_cast<unsigned long long>(seed),
                    s.duration_s,
                    s.max_omega_radps,
                    s.max_accel_mps2,
                    s.mti30_sat_episodes,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
            return 0;
        }
        const RunStats s = one_run(a, a.seed, a.out);
        std::fprintf(stderr,
                     "rigsim %s seed %llu -> %s: %.2f s, max|w| %.2f rad/s, max|a| %.1f m/s^2, %d "
                     "MTi-30 saturation episodes\n",
                     a.suite.c_str(),
                     static_cast<unsigned long long>(a.seed),
                     a.out.c_str(),
                     s.duration_s,
                     s.max_omega_radps,
                     s.max_accel_mps2,
                     s.mti30_sat_episodes);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rigsim: %s\n", e.what());
        return 1;
    }
}
