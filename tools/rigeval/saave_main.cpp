// rigeval_saave RUNS... [--json] [--quick] [--dump DIR] [--plot-run NAME]: the compiled half of
// `rigeval saave` (tools/rigeval/saave.py runs it and draws the figures from --dump).
// The SAAVE angular-speed evaluation of docs/saave-evaluation.md (paper §6.2, Fig. 10).
// Exit status (util/exit_codes.hpp): 0 evaluated; 1 the --dump folder could not be written;
// 2 usage, or a run that could not be read.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.hpp"
#include "saave_eval.hpp"
#include "saave_lever_study.hpp"
#include "util/json.hpp"

namespace {

using namespace tumble;
using namespace tumble::rigeval;

constexpr const char* kAbout =
    "rigeval_saave: SAAVE angular-speed error over the saturated MTi-30 samples of rigsim run\n"
    "folders (run.lcm from `rigsim ... --lcm`, truth_omega.csv), paper §6.2: the median of\n"
    "| |w_MTi-30| - |w_ref| | without SAAVE (clipped gyro) and with it (RTS smoothed), and the\n"
    "reduction in percent, against the VN-100 (interpolated at the MTi-30 sample times, as in\n"
    "the paper) and against the simulator's true rate; per run and over all runs; for the\n"
    "options beyond the paper (a-d) and both estimate variances (3.65, 0.274); and for the\n"
    "centre of mass moved by +-1 and +-2 cm along each axis.\n"
    "Usually run as `rigeval saave` (tools/rigeval/saave.py), which adds --figures DIR.";

constexpr const char* kProg = "rigeval_saave";

struct Args {
    std::vector<std::string> runs;
    bool json = false, quick = false, lever_arm_study = false;
    std::string dump, plot_run;
};

void add_options(CLI::App& app, Args& a) {
    app.add_option("RUNS", a.runs, "run folders or folders of run folders")->required();
    app.add_flag("--json", a.json, "print the result as one JSON object instead of the tables");
    app.add_flag(
        "--quick", a.quick, "the paper's set-up only (no options, no centre-of-mass sweep)");
    app.add_option("--dump",
                   a.dump,
                   "write DIR/errors.csv, DIR/series.csv (one run, for Fig. 10 left), "
                   "DIR/variants.csv, DIR/com.csv and DIR/summary.json for the plots "
                   "(tools/rigeval/saave.py --figures)")
        ->type_name("DIR");
    app.add_flag("--lever-arm-study",
                 a.lever_arm_study,
                 "SAAVE with the lever arm fixed and estimated, the COM as logged, +-1.5 cm on "
                 "each axis and drawn with sigma 1 and 2 cm: rate error, 3-sigma coverage, NEES, "
                 "the lever arm against run.yaml's truth (docs/saave-evaluation.md)");
    app.add_option("--plot-run",
                   a.plot_run,
                   "the run of series.csv (default: the one with most saturated samples)")
        ->type_name("NAME");
    app.footer("A run that cannot be read exits 2; a --dump DIR that cannot be created, 1.");
}

// NaN (no saturated sample) is printed as null.
Json summary_json(const ErrorSummary& s) {
    Json j;
    j["saturated_samples"] = static_cast<uint64_t>(s.samples);
    j["median_error_without_radps"] = s.median_without_radps;
    j["median_error_with_radps"] = s.median_with_radps;
    j["reduction_pct"] = s.reduction_pct;
    return j;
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

// A run that cannot be read or configured: reported as bad input (exit 2) by run().
struct BadRun : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// What the evaluation of all runs gathers for the JSON, the --dump files and the tables.
struct Evaluation {
    std::vector<std::string> dirs;
    std::vector<Variant> variants;  // the paper's set-up first
    std::vector<ComShift> shifts;
    std::vector<std::string> names;
    std::vector<RunSummary> per_run;  // paper set-up
    std::vector<Pooled> by_variant, by_shift;
    std::vector<std::string> error_rows;  // errors.csv, paper set-up
    std::size_t best_sat = 0;
    std::string best_run;  // the run of series.csv
    std::size_t total_samples = 0, total_sat = 0, total_est = 0, total_near_impact = 0;
};

Evaluation plan_evaluation(const Args& a) {
    Evaluation ev;
    try {
        ev.dirs = find_runs(a.runs);
    } catch (const std::exception& e) {
        throw BadRun(e.what());
    }
    ev.variants = a.quick ? std::vector<Variant>{option_variants().front()} : option_variants();
    ev.shifts = a.quick ? std::vector<ComShift>{} : com_shifts();
    ev.by_variant.resize(ev.variants.size());
    ev.by_shift.resize(ev.shifts.size());
    ev.best_run = a.plot_run;
    return ev;
}

void append_error_rows(const std::string& name,
                       const RunResult& res,
                       std::vector<std::string>* rows) {
    char b[256];
    for (const SampleRow& row : res.rows) {
        std::snprintf(b,
                      sizeof b,
                      "%s,%lld,%d,%.6g,%.6g,%.6g,%.6g\n",
                      name.c_str(),
                      static_cast<long long>(row.t_ns),
                      row.near_impact ? 1 : 0,
                      row.err_without_vn,
                      row.err_with_vn,
                      row.err_without_truth,
                      row.err_with_truth);
        rows->push_back(b);
    }
}

// The per-run summary, the totals and the plotted run come from the paper's set-up only.
void add_paper_result(const std::string& name,
                      const RunResult& res,
                      const Args& a,
                      Evaluation* ev) {
    RunSummary rs{summarize(res.vn100),
                  summarize(res.truth),
                  summarize(res.vn100_clear),
                  summarize(res.truth_clear),
                  0};
    for (const SampleRow& row : res.rows) rs.near_impact += row.near_impact ? 1 : 0;
    ev->total_near_impact += rs.near_impact;
    ev->per_run.push_back(rs);
    ev->total_samples += res.samples;
    ev->total_sat += res.saturated;
    ev->total_est += res.estimated;
    if (a.plot_run.empty() && res.saturated > ev->best_sat) {
        ev->best_sat = res.saturated;
        ev->best_run = name;
    }
    append_error_rows(name, res, &ev->error_rows);
}

void evaluate_run(const std::string& dir, const Args& a, Evaluation* ev) {
    EvalRun r;
    try {
        r = load_run(dir);
    } catch (const std::exception& e) {
        throw BadRun(e.what());
    }
    if (r.log.truncated)
        std::fprintf(stderr, "rigeval_saave: warning: %s/run.lcm is truncated\n", dir.c_str());
    ev->names.push_back(r.name);
    for (std::size_t v = 0; v < ev->variants.size(); ++v) {
        RunResult res;
        try {
            res = evaluate(r, ev->variants[v].config, false);
        } catch (const rigsaave::ConfigError& e) {
            throw BadRun(r.name + ": " + (e.lines.empty() ? "" : e.lines.front()));
        }
        ev->by_variant[v].add(res);
        if (v == 0) add_paper_result(r.name, res, a, ev);
    }
    for (std::size_t s = 0; s < ev->shifts.size(); ++s)
        ev->by_shift[s].add(evaluate(r, com_config(r.com_rig_m, ev->shifts[s]), false));
}

constexpr const char* kAxes = "xyz";

Json per_run_json(const Evaluation& ev) {
    Json runs = Json::array();
    for (std::size_t i = 0; i < ev.names.size(); ++i) {
        Json r;
        r["run"] = ev.names[i];
        r["vn100"] = summary_json(ev.per_run[i].vn);
        r["truth"] = summary_json(ev.per_run[i].truth);
        r["near_impact_samples"] = static_cast<uint64_t>(ev.per_run[i].near_impact);
        r["vn100_away_from_impacts"] = summary_json(ev.per_run[i].vn_clear);
        r["truth_away_from_impacts"] = summary_json(ev.per_run[i].truth_clear);
        runs.push_back(std::move(r));
    }
    return runs;
}

// Over all runs pooled: the VN-100 and the true-rate reference.
void put_references(const Pooled& p, Json& r) {
    r["vn100"] = summary_json(summarize(p.vn));
    r["truth"] = summary_json(summarize(p.truth));
}

Json variants_json(const Evaluation& ev) {
    Json variants = Json::array();
    for (std::size_t v = 0; v < ev.variants.size(); ++v) {
        Json r;
        r["variant"] = ev.variants[v].name;
        put_references(ev.by_variant[v], r);
        variants.push_back(std::move(r));
    }
    return variants;
}

Json com_json(const Evaluation& ev) {
    Json com = Json::array();
    for (std::size_t s = 0; s < ev.shifts.size(); ++s) {
        Json r;
        r["axis"] = std::string(1, kAxes[ev.shifts[s].axis]);
        r["shift_m"] = ev.shifts[s].shift_m;
        put_references(ev.by_shift[s], r);
        com.push_back(std::move(r));
    }
    return com;
}

// Indented: read by people and by saave.py (json.load), one object either way.
std::string result_json(const Evaluation& ev) {
    const ErrorSummary all_vn = summarize(ev.by_variant[0].vn);
    Json j;
    j["reference"] = "vn100";
    j["runs"] = static_cast<uint64_t>(ev.dirs.size());
    j["mti30_samples"] = static_cast<uint64_t>(ev.total_samples);
    j["saturated_samples"] = static_cast<uint64_t>(ev.total_sat);
    j["estimated_samples"] = static_cast<uint64_t>(ev.total_est);
    j["median_error_without_radps"] = all_vn.median_without_radps;
    j["median_error_with_radps"] = all_vn.median_with_radps;
    j["reduction_pct"] = all_vn.reduction_pct;
    j["vn100"] = summary_json(all_vn);
    j["truth"] = summary_json(summarize(ev.by_variant[0].truth));
    j["near_impact_samples"] = static_cast<uint64_t>(ev.total_near_impact);
    j["vn100_away_from_impacts"] = summary_json(summarize(ev.by_variant[0].vn_clear));
    j["truth_away_from_impacts"] = summary_json(summarize(ev.by_variant[0].truth_clear));
    j["per_run"] = per_run_json(ev);
    j["variants"] = variants_json(ev);
    j["com_sensitivity"] = com_json(ev);
    return json_pretty(j);
}

void write_variants_csv(const std::string& path, const Evaluation& ev) {
    std::ofstream vf(path);
    vf << "variant,samples,vn_without,vn_with,vn_reduction_pct,truth_without,truth_with,"
          "truth_reduction_pct\n";
    for (std::size_t v = 0; v < ev.variants.size(); ++v) {
        const ErrorSummary sv = summarize(ev.by_variant[v].vn),
                           st = summarize(ev.by_variant[v].truth);
        vf << ev.variants[v].name << ',' << sv.samples << ',' << sv.median_without_radps << ','
           << sv.median_with_radps << ',' << sv.reduction_pct << ',' << st.median_without_radps
           << ',' << st.median_with_radps << ',' << st.reduction_pct << '\n';
    }
}

void write_com_csv(const std::string& path, const Evaluation& ev) {
    std::ofstream cf(path);
    cf << "axis,shift_m,vn_with,vn_reduction_pct,truth_with,truth_reduction_pct\n";
    for (std::size_t s = 0; s < ev.shifts.size(); ++s) {
        const ErrorSummary sv = summarize(ev.by_shift[s].vn), st = summarize(ev.by_shift[s].truth);
        cf << kAxes[ev.shifts[s].axis] << ',' << ev.shifts[s].shift_m << ',' << sv.median_with_radps
           << ',' << sv.reduction_pct << ',' << st.median_with_radps << ',' << st.reduction_pct
           << '\n';
    }
}

// Returns the exit status: a folder that cannot be created fails.
int write_dump(const std::string& dir, const Evaluation& ev, const std::string& json) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return cli::fail(kProg, kFailure, dir + ": cannot create: " + ec.message());
    std::ofstream(dir + "/summary.json") << json;
    std::ofstream ef(dir + "/errors.csv");
    ef << "run,t_ns,near_impact,err_without_vn,err_with_vn,err_without_truth,err_with_truth\n";
    for (const std::string& row : ev.error_rows) ef << row;
    write_variants_csv(dir + "/variants.csv", ev);
    write_com_csv(dir + "/com.csv", ev);
    // The plotted run is loaded again (one run): keeping every run's log would cost memory.
    for (std::size_t i = 0; i < ev.dirs.size(); ++i) {
        if (ev.names[i] != ev.best_run) continue;
        const EvalRun r = load_run(ev.dirs[i]);
        write_series(dir + "/series.csv", r, evaluate(r, ev.variants[0].config, true));
        std::ofstream(dir + "/series_run.txt") << r.name << '\n';
    }
    return kOk;
}

// One reference's column heads, as wide as table_cells.
std::string reference_heads() {
    char b[64];
    std::snprintf(b, sizeof b, "%6s %8s %7s %7s", "sat", "without", "with", "red.%");
    return b;
}

void print_two_reference_header(const char* title) {
    const std::string h = reference_heads();
    std::printf("%-22s | %s | %s\n", title, h.c_str(), h.c_str());
}

void print_run_table(const Evaluation& ev) {
    std::printf(
        "SAAVE angular-speed error over saturated MTi-30 samples: median of "
        "| |w| - |w_ref| | [rad/s]\n%zu runs, %zu MTi-30 samples, %zu saturated, %zu "
        "estimated (paper set-up), %zu within +-20 ms of |a| > 50 m/s^2 (impacts)\n\n",
        ev.dirs.size(),
        ev.total_samples,
        ev.total_sat,
        ev.total_est,
        ev.total_near_impact);
    std::printf("%-22s | %-30s | %-30s | %-30s\n",
                "",
                "reference VN-100 (paper 6.2)",
                "reference: true rate",
                "VN-100, away from impacts");
    const std::string h = reference_heads();
    std::printf("%-22s | %s | %s | %s\n", "run", h.c_str(), h.c_str(), h.c_str());
    for (std::size_t i = 0; i < ev.names.size(); ++i)
        std::printf("%-22s | %s | %s | %s\n",
                    ev.names[i].c_str(),
                    table_cells(ev.per_run[i].vn).c_str(),
                    table_cells(ev.per_run[i].truth).c_str(),
                    table_cells(ev.per_run[i].vn_clear).c_str());
    std::printf("%-22s | %s | %s | %s\n\n",
                "all runs",
                table_cells(summarize(ev.by_variant[0].vn)).c_str(),
                table_cells(summarize(ev.by_variant[0].truth)).c_str(),
                table_cells(summarize(ev.by_variant[0].vn_clear)).c_str());
}

void print_pooled_row(const char* name, const Pooled& p) {
    std::printf("%-22s | %s | %s\n",
                name,
                table_cells(summarize(p.vn)).c_str(),
                table_cells(summarize(p.truth)).c_str());
}

void print_variant_table(const Evaluation& ev) {
    print_two_reference_header("variant (all runs)");
    for (std::size_t v = 0; v < ev.variants.size(); ++v)
        print_pooled_row(ev.variants[v].name.c_str(), ev.by_variant[v]);
    std::printf("\n");
}

void print_com_table(const Evaluation& ev) {
    print_two_reference_header("COM error (paper set-up)");
    for (std::size_t s = 0; s < ev.shifts.size(); ++s) {
        char name[32];
        std::snprintf(
            name, sizeof name, "%c %+.0f cm", kAxes[ev.shifts[s].axis], ev.shifts[s].shift_m * 100);
        print_pooled_row(name, ev.by_shift[s]);
    }
}

int study(const Args& a) {
    std::vector<EvalRun> runs;
    try {
        for (const std::string& d : find_runs(a.runs)) runs.push_back(load_run(d));
        return lever_arm_study(runs, a.json);
    } catch (const std::exception& e) {
        return cli::fail(kProg, kUsage, e.what());
    }
}

int run(const Args& a) {
    if (a.lever_arm_study) return study(a);
    Evaluation ev;
    try {
        ev = plan_evaluation(a);
        for (const std::string& d : ev.dirs) evaluate_run(d, a, &ev);
    } catch (const BadRun& e) {
        return cli::fail(kProg, kUsage, e.what());
    }
    const std::string json = result_json(ev);
    if (!a.dump.empty())
        if (const int rc = write_dump(a.dump, ev, json); rc != kOk) return rc;
    if (a.json) {
        std::fputs(json.c_str(), stdout);
        return 0;
    }
    print_run_table(ev);
    if (ev.variants.size() > 1) print_variant_table(ev);
    if (!ev.shifts.empty()) print_com_table(ev);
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
