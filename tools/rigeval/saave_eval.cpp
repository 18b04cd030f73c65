#include "saave_eval.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "config/writer.hpp"
#include "rig/rig.hpp"
#include "rig/rig_lcm.hpp"
#include "saave/params.hpp"

namespace tumble::rigeval {

namespace fs = std::filesystem;

namespace {

// Largest step a reference may be interpolated across: 3 of its median sample periods.
std::int64_t max_gap_ns(const Series& s) {
    if (s.size() < 2) return 0;
    std::vector<double> dt;
    dt.reserve(s.size() - 1);
    for (std::size_t i = 1; i < s.size(); ++i)
        dt.push_back(static_cast<double>(s.t_ns[i] - s.t_ns[i - 1]));
    return static_cast<std::int64_t>(3.0 * median(dt));
}

// truth_omega.csv (docs/rigsim.md): t_s on the simulated CLOCK_MONOTONIC, then w_mti30_x..z.
Series read_truth(const std::string& path) {
    Series s;
    std::ifstream f(path);
    if (!f) return s;
    std::string line;
    std::getline(f, line);
    std::vector<std::string> names;
    {
        std::stringstream ss(line);
        std::string c;
        while (std::getline(ss, c, ',')) names.push_back(c);
    }
    const auto col = [&](const std::string& n) {
        const auto it = std::find(names.begin(), names.end(), n);
        if (it == names.end()) throw std::runtime_error(path + ": no column " + n);
        return static_cast<std::size_t>(it - names.begin());
    };
    const std::size_t ct = col("t_s"), cx = col("w_mti30_x"), cy = col("w_mti30_y"),
                      cz = col("w_mti30_z");
    std::vector<double> v;
    while (std::getline(f, line)) {
        v.clear();
        const char* p = line.c_str();
        char* end = nullptr;
        for (;;) {
            v.push_back(std::strtod(p, &end));
            if (*end != ',') break;
            p = end + 1;
        }
        if (v.size() != names.size()) throw std::runtime_error(path + ": short row");
        const std::int64_t t = std::llround(v[ct] * 1e9);
        if (s.size() > 0 && t <= s.t_ns.back()) continue;
        s.push(t, Eigen::Vector3d(v[cx], v[cy], v[cz]));
    }
    return s;
}

}  // namespace

EvalRun load_run(const std::string& dir) {
    EvalRun r;
    r.dir = dir;
    r.name = fs::path(dir).filename().string();
    if (r.name.empty()) r.name = fs::path(dir).parent_path().filename().string();
    r.log = rigsaave::read_log(dir + "/run.lcm");
    for (const rig::imu_sample_t& m : r.log.vn100) {
        const bool clipped = m.gyro_clip[0] != 0 || m.gyro_clip[1] != 0 || m.gyro_clip[2] != 0;
        if (r.vn100.size() > 0 && m.t_ns <= r.vn100.t_ns.back()) continue;
        r.vn100.push(
            m.t_ns, Eigen::Vector3d(m.gyro_radps[0], m.gyro_radps[1], m.gyro_radps[2]), clipped);
    }
    if (r.log.calibration) {
        rigspec::Rig rig;
        rigspec::from_message(*r.log.calibration, rig);
        r.com_rig_m = rig.com_rig_m;
        const auto* mti = rig.sensor("mti30");
        const auto* vn = rig.sensor("vn100");
        if (mti && vn)
            r.R_mti_vn =
                (mti->q_rig_sensor.normalized().conjugate() * vn->q_rig_sensor.normalized())
                    .toRotationMatrix();
    }
    for (const rig::imu_sample_t& m : r.log.mti30) {
        const Eigen::Vector3d a(m.accel_mps2[0], m.accel_mps2[1], m.accel_mps2[2]);
        const bool clip = m.accel_clip[0] != 0 || m.accel_clip[1] != 0 || m.accel_clip[2] != 0;
        if (clip || a.norm() > kImpactAccel_mps2) r.impact_t_ns.push_back(m.t_ns);
    }
    std::sort(r.impact_t_ns.begin(), r.impact_t_ns.end());
    r.truth = read_truth(dir + "/truth_omega.csv");
    return r;
}

std::vector<std::string> find_runs(const std::vector<std::string>& args) {
    std::vector<std::string> runs;
    for (const std::string& a : args) {
        if (fs::exists(fs::path(a) / "run.lcm")) {
            runs.push_back(a);
            continue;
        }
        if (!fs::is_directory(a)) throw std::runtime_error(a + ": not a run folder (no run.lcm)");
        std::vector<std::string> kids;
        for (const auto& e : fs::directory_iterator(a))
            if (e.is_directory() && fs::exists(e.path() / "run.lcm"))
                kids.push_back(e.path().string());
        if (kids.empty()) throw std::runtime_error(a + ": no run folders (with run.lcm) in it");
        std::sort(kids.begin(), kids.end());
        runs.insert(runs.end(), kids.begin(), kids.end());
    }
    return runs;
}

std::vector<Variant> option_variants() {
    // Each variant's [saave] keys beyond the paper's, written by the config writer that every
    // config reader reads back.
    const std::vector<std::pair<std::string, std::vector<const char*>>> options = {
        {"paper", {}},
        {"a_multi_axis", {"multi_axis_from_prior"}},
        {"b_flight_gate", {"flight_gate"}},
        {"c_tangential_check", {"tangential_check"}},
        {"d_lower_bound", {"lower_bound_when_rejected"}},
        {"abcd",
         {"multi_axis_from_prior", "flight_gate", "tangential_check", "lower_bound_when_rejected"}},
    };
    std::vector<Variant> v;
    for (const double var : {3.65, saave::kPrototypeEstimateVar_rad2ps2}) {
        const bool paper_var = var == 3.65;
        for (const auto& [name, keys] : options) {
            config::Writer w;
            // The paper's set-up: the calibration's lever arm and one variance for every
            // estimate (the tool's defaults estimate both: docs/saave.md).
            w.set("saave.lever_arm", std::string("fixed"));
            w.set("saave.per_sample_variance", false);
            w.set("saave.estimate_var_rad2ps2", var);
            // Every option written, on or off: the tool's defaults are not the paper's.
            for (const char* k : {"multi_axis_from_prior",
                                  "flight_gate",
                                  "tangential_check",
                                  "lower_bound_when_rejected"}) {
                const bool on = std::find_if(keys.begin(), keys.end(), [&](const char* x) {
                                    return std::string(x) == k;
                                }) != keys.end();
                w.set(std::string("saave.") + k, on);
            }
            v.push_back({name + (paper_var ? "" : "_var0.274"), w.str()});
        }
    }
    return v;
}

std::vector<ComShift> com_shifts() {
    std::vector<ComShift> v;
    for (int axis = 0; axis < 3; ++axis)
        for (const double d : {-0.02, -0.01, 0.01, 0.02}) v.push_back({axis, d});
    return v;
}

std::string com_config(const Eigen::Vector3d& com_rig_m, const ComShift& s) {
    Eigen::Vector3d c = com_rig_m;
    c[s.axis] += s.shift_m;
    config::Writer w;
    w.set("rig.com_rig_m", c.data(), 3);
    w.set("saave.lever_arm", std::string("fixed"));  // the paper's set-up, as the table's rows
    w.set("saave.per_sample_variance", false);
    w.set("saave.flight_gate", false);
    return w.str();
}

RunResult evaluate(const EvalRun& run, const std::string& config_text, bool keep_smooth) {
    RunResult r;
    const rigsaave::Setup setup = rigsaave::make_setup(
        run.log.calibration ? &*run.log.calibration : nullptr, config_text, "(variant)");
    rigsaave::SmoothResult sm = rigsaave::smooth_stream(run.log.mti30, setup.params);
    r.samples = sm.counters.samples;
    r.saturated = sm.counters.saturated;
    r.estimated = sm.counters.estimated;
    const std::int64_t gap_vn = max_gap_ns(run.vn100), gap_truth = max_gap_ns(run.truth);
    for (const rigsaave::SmoothedSample& s : sm.samples) {
        if (!(s.saturated[0] || s.saturated[1] || s.saturated[2])) continue;
        const Eigen::Vector3d gyro(s.gyro_radps[0], s.gyro_radps[1], s.gyro_radps[2]);
        const Eigen::Vector3d est(s.omega_radps[0], s.omega_radps[1], s.omega_radps[2]);
        SampleRow row;
        row.t_ns = s.t_ns;
        row.near_impact = near_any(run.impact_t_ns, s.t_ns, kImpactWindow_ns);
        if (!row.near_impact) {
            add_sample(r.vn100_clear, run.vn100, s.t_ns, gyro, est, gap_vn);
            if (run.truth.size() > 0)
                add_sample(r.truth_clear, run.truth, s.t_ns, gyro, est, gap_truth);
        }
        const std::size_t nv = r.vn100.with_radps.size(), nt = r.truth.with_radps.size();
        add_sample(r.vn100, run.vn100, s.t_ns, gyro, est, gap_vn);
        if (r.vn100.with_radps.size() > nv) {
            row.err_without_vn = r.vn100.without_radps.back();
            row.err_with_vn = r.vn100.with_radps.back();
        }
        if (run.truth.size() > 0) {
            add_sample(r.truth, run.truth, s.t_ns, gyro, est, gap_truth);
            if (r.truth.with_radps.size() > nt) {
                row.err_without_truth = r.truth.without_radps.back();
                row.err_with_truth = r.truth.with_radps.back();
            }
        }
        r.rows.push_back(row);
    }
    if (keep_smooth) r.smooth = std::move(sm);
    return r;
}

}  // namespace tumble::rigeval
