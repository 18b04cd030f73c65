// rigeval_saave RUNS... [--json] [--quick] [--dump DIR] [--plot-run NAME]: the compiled half of
// `rigeval saave` (tools/rigeval/saave.py runs it and draws the figures from --dump).
// The SAAVE angular-speed evaluation of docs/saave-evaluation.md (paper §6.2, Fig. 10).
// Exit 0: evaluated; 1: a run could not be read; 2: usage.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "saave_eval.hpp"
#include "util/json_line.hpp"

namespace {

using namespace tumble;
using namespace tumble::rigeval;

constexpr const char* kHelp =
    "usage: rigeval_saave RUNS... [--json] [--quick] [--dump DIR] [--plot-run NAME]\n"
    "\n"
    "SAAVE angular-speed error over the saturated MTi-30 samples of rigsim run folders\n"
    "(run.lcm from `rigsim ... --lcm`, truth_omega.csv), paper §6.2: the median of\n"
    "| |w_MTi-30| - |w_ref| | without SAAVE (clipped gyro) and with it (RTS smoothed), and the\n"
    "reduction in percent, against the VN-100 (interpolated at the MTi-30 sample times, as in\n"
    "the paper) and against the simulator's true rate; per run and over all runs; for the\n"
    "options beyond the paper (a-d) and both estimate variances (3.65, 0.274); and for the\n"
    "centre of mass moved by +-1 and +-2 cm along each axis. RUNS are run folders or folders of\n"
    "run folders.\n"
    "Usually run as `rigeval saave` (tools/rigeval/saave.py), which adds --figures DIR.\n"
    "  --json          print the result as one JSON object instead of the tables\n"
    "  --quick         the paper's set-up only (no options, no centre-of-mass sweep)\n"
    "  --dump DIR      write DIR/errors.csv, DIR/series.csv (one run, for Fig. 10 left),\n"
    "                  DIR/variants.csv, DIR/com.csv and DIR/summary.json for the plots\n"
    "                  (tools/rigeval/saave_figures.py)\n"
    "  --plot-run NAME the run of series.csv (default: the one with most saturated samples)\n"
    "Exit status: 0 evaluated, 1 a run could not be read, 2 usage error.\n";

int fail(int code, const std::string& what) {
    std::fprintf(stderr, "rigeval_saave: %s\n", what.c_str());
    return code;
}

struct Args {
    std::vector<std::string> runs;
    bool json = false, quick = false;
    std::string dump, plot_run;
};

JsonLine& put(JsonLine& j, const std::string& key, double v) {
    if (std::isfinite(v)) return j.num(key, v);
    return j.raw(key, "null");
}

std::string summary_json(const ErrorSummary& s) {
    JsonLine j;
    j.num("saturated_samples", static_cast<uint64_t>(s.samples));
    put(j, "median_error_without_radps", s.median_without_radps);
    put(j, "median_error_with_radps", s.median_with_radps);
    put(j, "reduction_pct", s.reduction_pct);
    return j.finish();
}

std::string fmt(double v, const char* f = "%.3f") {
    if (!std::isfinite(v)) return "n/a";
    char b[32];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string table_cells(const ErrorSummary& s) {
    char b[128];
    std::snprintf(b,
                  sizeof b,
                  "%6zu %8s %7s %7s",
                  s.samples,
                  fmt(s.median_without_radps).c_str(),
                  fmt(s.median_with_radps).c_str(),
                  fmt(s.reduction_pct, "%.1f").c_str());
    return b;
}

struct Pooled {
    ErrorSet vn, truth, vn_clear, truth_clear;
    void add(const RunResult& r) {
        vn.append(r.vn100);
        truth.append(r.truth);
        vn_clear.append(r.vn100_clear);
        truth_clear.append(r.truth_clear);
    }
};

// Per run, paper set-up: VN-100 and truth references, all saturated samples and those away
// from impacts (the diagnostic column).
struct RunSummary {
    ErrorSummary vn, truth, vn_clear, truth_clear;
    std::size_t near_impact = 0;
};

std::string join(const std::vector<std::string>& items) {
    std::string s = "[";
    for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
    return s + "]";
}

void write_series(const std::string& path, const EvalRun& run, const RunResult& res) {
    std::ofstream f(path);
    f << "t_s,gyro_x,gyro_y,gyro_z,saave_x,saave_y,saave_z,sigma_x,sigma_y,sigma_z,sat_x,sat_y,"
         "sat_z,vn_x,vn_y,vn_z,truth_x,truth_y,truth_z\n";
    if (res.smooth.samples.empty()) return;
    const std::int64_t t0 = res.smooth.samples.front().t_ns;
    char b[64];
    auto cell = [&](double v) {
        std::snprintf(b, sizeof b, ",%.6g", v);
        f << b;
    };
    for (const rigsaave::SmoothedSample& s : res.smooth.samples) {
        std::snprintf(b, sizeof b, "%.6f", static_cast<double>(s.t_ns - t0) * 1e-9);
        f << b;
        for (double v : s.gyro_radps) cell(v);
        for (double v : s.omega_radps) cell(v);
        for (std::size_t i = 0; i < 3; ++i) cell(std::sqrt(s.cov_rad2ps2[4 * i]));
        for (bool v : s.saturated) f << (v ? ",1" : ",0");
        const auto vn = interpolate(run.vn100, s.t_ns, 50'000'000);
        const Eigen::Vector3d vm =
            vn ? Eigen::Vector3d(run.R_mti_vn * *vn) : Eigen::Vector3d::Constant(std::nan(""));
        for (int i = 0; i < 3; ++i) cell(vm[i]);
        const auto tr = interpolate(run.truth, s.t_ns, 5'000'000);
        for (int i = 0; i < 3; ++i) cell(tr ? (*tr)[i] : std::nan(""));
        f << '\n';
    }
}

int run(const Args& a) {
    std::vector<std::string> dirs;
    try {
        dirs = find_runs(a.runs);
    } catch (const std::exception& e) {
        return fail(1, e.what());
    }
    const std::vector<Variant> variants =
        a.quick ? std::vector<Variant>{option_variants().front()} : option_variants();
    const std::vector<ComShift> shifts = a.quick ? std::vector<ComShift>{} : com_shifts();

    std::vector<std::string> names;
    std::vector<RunSummary> per_run;  // paper set-up
    std::vector<Pooled> by_variant(variants.size()), by_shift(shifts.size());
    std::vector<std::string> error_rows;
    std::size_t best_sat = 0;
    std::string best_run = a.plot_run;
    std::size_t total_samples = 0, total_sat = 0, total_est = 0, total_near_impact = 0;
    for (const std::string& d : dirs) {
        EvalRun r;
        try {
            r = load_run(d);
        } catch (const std::exception& e) {
            return fail(1, e.what());
        }
        if (r.log.truncated)
            std::fprintf(stderr, "rigeval_saave: warning: %s/run.lcm is truncated\n", d.c_str());
        names.push_back(r.name);
        for (std::size_t v = 0; v < variants.size(); ++v) {
            RunResult res;
            try {
                res = evaluate(r, variants[v].config, false);
            } catch (const rigsaave::ConfigError& e) {
                return fail(1, r.name + ": " + (e.lines.empty() ? "" : e.lines.front()));
            }
            by_variant[v].add(res);
            if (v != 0) continue;
            RunSummary rs{summarize(res.vn100),
                          summarize(res.truth),
                          summarize(res.vn100_clear),
                          summarize(res.truth_clear),
                          0};
            for (const SampleRow& row : res.rows) rs.near_impact += row.near_impact ? 1 : 0;
            total_near_impact += rs.near_impact;
            per_run.push_back(rs);
            total_samples += res.samples;
            total_sat += res.saturated;
            total_est += res.estimated;
            if (a.plot_run.empty() && res.saturated > best_sat) {
                best_sat = res.saturated;
                best_run = r.name;
            }
            char b[256];
            for (const SampleRow& row : res.rows) {
                std::snprintf(b,
                              sizeof b,
                              "%s,%lld,%d,%.6g,%.6g,%.6g,%.6g\n",
                              r.name.c_str(),
                              static_cast<long long>(row.t_ns),
                              row.near_impact ? 1 : 0,
                              row.err_without_vn,
                              row.err_with_vn,
                              row.err_without_truth,
                              row.err_with_truth);
                error_rows.push_back(b);
            }
        }
        for (std::size_t s = 0; s < shifts.size(); ++s)
            by_shift[s].add(evaluate(r, com_config(r.com_rig_m, shifts[s]), false));
    }

    const ErrorSummary all_vn = summarize(by_variant[0].vn),
                       all_truth = summarize(by_variant[0].truth);
    JsonLine j;
    j.str("reference", "vn100");
    j.num("runs", static_cast<uint64_t>(dirs.size()));
    j.num("mti30_samples", static_cast<uint64_t>(total_samples));
    j.num("saturated_samples", static_cast<uint64_t>(total_sat));
    j.num("estimated_samples", static_cast<uint64_t>(total_est));
    put(j, "median_error_without_radps", all_vn.median_without_radps);
    put(j, "median_error_with_radps", all_vn.median_with_radps);
    put(j, "reduction_pct", all_vn.reduction_pct);
    j.raw("vn100", summary_json(all_vn));
    j.raw("truth", summary_json(all_truth));
    j.num("near_impact_samples", static_cast<uint64_t>(total_near_impact));
    j.raw("vn100_away_from_impacts", summary_json(summarize(by_variant[0].vn_clear)));
    j.raw("truth_away_from_impacts", summary_json(summarize(by_variant[0].truth_clear)));
    std::vector<std::string> runs_json, var_json, com_json;
    for (std::size_t i = 0; i < names.size(); ++i) {
        JsonLine r;
        r.str("run", names[i]).raw("vn100", summary_json(per_run[i].vn));
        r.raw("truth", summary_json(per_run[i].truth));
        r.num("near_impact_samples", static_cast<uint64_t>(per_run[i].near_impact));
        r.raw("vn100_away_from_impacts", summary_json(per_run[i].vn_clear));
        r.raw("truth_away_from_impacts", summary_json(per_run[i].truth_clear));
        runs_json.push_back(r.finish());
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
        JsonLine r;
        r.str("variant", variants[v].name)
            .raw("vn100", summary_json(summarize(by_variant[v].vn)))
            .raw("truth", summary_json(summarize(by_variant[v].truth)));
        var_json.push_back(r.finish());
    }
    const char* axes = "xyz";
    for (std::size_t s = 0; s < shifts.size(); ++s) {
        JsonLine r;
        r.str("axis", std::string(1, axes[shifts[s].axis])).num("shift_m", shifts[s].shift_m);
        r.raw("vn100", summary_json(summarize(by_shift[s].vn)));
        r.raw("truth", summary_json(summarize(by_shift[s].truth)));
        com_json.push_back(r.finish());
    }
    j.raw("per_run", join(runs_json))
        .raw("variants", join(var_json))
        .raw("com_sensitivity", join(com_json));
    const std::string json = j.finish();

    if (!a.dump.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(a.dump, ec);
        if (ec) return fail(1, a.dump + ": cannot create: " + ec.message());
        std::ofstream(a.dump + "/summary.json") << json << '\n';
        std::ofstream ef(a.dump + "/errors.csv");
        ef << "run,t_ns,near_impact,err_without_vn,err_with_vn,err_without_truth,err_with_truth\n";
        for (const std::string& row : error_rows) ef << row;
        std::ofstream vf(a.dump + "/variants.csv");
        vf << "variant,samples,vn_without,vn_with,vn_reduction_pct,truth_without,truth_with,"
              "truth_reduction_pct\n";
        for (std::size_t v = 0; v < variants.size(); ++v) {
            const ErrorSummary sv = summarize(by_variant[v].vn),
                               st = summarize(by_variant[v].truth);
            vf << variants[v].name << ',' << sv.samples << ',' << sv.median_without_radps << ','
               << sv.median_with_radps << ',' << sv.reduction_pct << ',' << st.median_without_radps
               << ',' << st.median_with_radps << ',' << st.reduction_pct << '\n';
        }
        std::ofstream cf(a.dump + "/com.csv");
        cf << "axis,shift_m,vn_with,vn_reduction_pct,truth_with,truth_reduction_pct\n";
        for (std::size_t s = 0; s < shifts.size(); ++s) {
            const ErrorSummary sv = summarize(by_shift[s].vn), st = summarize(by_shift[s].truth);
            cf << axes[shifts[s].axis] << ',' << shifts[s].shift_m << ',' << sv.median_with_radps
               << ',' << sv.reduction_pct << ',' << st.median_with_radps << ',' << st.reduction_pct
               << '\n';
        }
        // The plotted run is loaded again (one run): keeping every run's log would cost memory.
        for (std::size_t i = 0; i < dirs.size(); ++i) {
            if (names[i] != best_run) continue;
            const EvalRun r = load_run(dirs[i]);
            write_series(a.dump + "/series.csv", r, evaluate(r, variants[0].config, true));
            std::ofstream(a.dump + "/series_run.txt") << r.name << '\n';
        }
    }

    if (a.json) {
        std::printf("%s\n", json.c_str());
        return 0;
    }
    std::printf(
        "SAAVE angular-speed error over saturated MTi-30 samples: median of "
        "| |w| - |w_ref| | [rad/s]\n%zu runs, %zu MTi-30 samples, %zu saturated, %zu "
        "estimated (paper set-up), %zu within +-20 ms of |a| > 50 m/s^2 (impacts)\n\n",
        dirs.size(),
        total_samples,
        total_sat,
        total_est,
        total_near_impact);
    std::printf("%-22s | %-30s | %-30s | %-30s\n",
                "",
                "reference VN-100 (paper 6.2)",
                "reference: true rate",
                "VN-100, away from impacts");
    std::printf("%-22s | %6s %8s %7s %7s | %6s %8s %7s %7s | %6s %8s %7s %7s\n",
                "run",
                "sat",
                "without",
                "with",
                "red.%",
                "sat",
                "without",
                "with",
                "red.%",
                "sat",
                "without",
                "with",
                "red.%");
    for (std::size_t i = 0; i < names.size(); ++i)
        std::printf("%-22s | %s | %s | %s\n",
                    names[i].c_str(),
                    table_cells(per_run[i].vn).c_str(),
                    table_cells(per_run[i].truth).c_str(),
                    table_cells(per_run[i].vn_clear).c_str());
    std::printf("%-22s | %s | %s | %s\n\n",
                "all runs",
                table_cells(all_vn).c_str(),
                table_cells(all_truth).c_str(),
                table_cells(summarize(by_variant[0].vn_clear)).c_str());
    if (variants.size() > 1) {
        std::printf("%-22s | %6s %8s %7s %7s | %6s %8s %7s %7s\n",
                    "variant (all runs)",
                    "sat",
                    "without",
                    "with",
                    "red.%",
                    "sat",
                    "without",
                    "with",
                    "red.%");
        for (std::size_t v = 0; v < variants.size(); ++v)
            std::printf("%-22s | %s | %s\n",
                        variants[v].name.c_str(),
                        table_cells(summarize(by_variant[v].vn)).c_str(),
                        table_cells(summarize(by_variant[v].truth)).c_str());
        std::printf("\n");
    }
    if (!shifts.empty()) {
        std::printf("%-22s | %6s %8s %7s %7s | %6s %8s %7s %7s\n",
                    "COM error (paper set-up)",
                    "sat",
                    "without",
                    "with",
                    "red.%",
                    "sat",
                    "without",
                    "with",
                    "red.%");
        for (std::size_t s = 0; s < shifts.size(); ++s) {
            char name[32];
            std::snprintf(
                name, sizeof name, "%c %+.0f cm", axes[shifts[s].axis], shifts[s].shift_m * 100);
            std::printf("%-22s | %s | %s\n",
                        name,
                        table_cells(summarize(by_shift[s].vn)).c_str(),
                        table_cells(summarize(by_shift[s].truth)).c_str());
        }
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string s = argv[i];
        if (s == "--help" || s == "-h") {
            std::fputs(kHelp, stdout);
            return 0;
        } else if (s == "--json") {
            a.json = true;
        } else if (s == "--quick") {
            a.quick = true;
        } else if (s == "--dump" || s == "--plot-run") {
            if (i + 1 >= argc) return fail(2, s + " needs a value (see rigeval_saave --help)");
            (s == "--dump" ? a.dump : a.plot_run) = argv[++i];
        } else if (!s.empty() && s[0] == '-') {
            return fail(2, "unknown option " + s + " (see rigeval_saave --help)");
        } else {
            a.runs.push_back(s);
        }
    }
    if (a.runs.empty()) return fail(2, "no run folders given (see rigeval_saave --help)");
    try {
        return run(a);
    } catch (const std::exception& e) {
        return fail(1, e.what());
    }
}
