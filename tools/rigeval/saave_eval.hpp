// rigeval saave: the SAAVE rate-error evaluation of docs/saave-evaluation.md over rigsim run
// folders (run.lcm, truth_omega.csv). SAAVE runs through rigsaave_core, the code of the
// rigsaave tool, with each variant given as the TOML text a user would pass with --config.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "rigsaave.hpp"
#include "saave_metrics.hpp"

namespace tumble::rigeval {

struct EvalRun {
    std::string name;  // folder name
    std::string dir;
    rigsaave::LogData log;
    Series vn100;  // VN-100 gyro in its own frame; invalid where it flags clipping
    Series truth;  // simulator's true rate in the MTi-30 frame (empty without truth_omega.csv)
    Eigen::Matrix3d R_mti_vn = Eigen::Matrix3d::Identity();  // VN-100 rates into the MTi frame
    Eigen::Vector3d com_rig_m = Eigen::Vector3d::Zero();     // from the calibration message
    /// MTi-30 sample times with |specific force| > kImpactAccel_mps2 or accel clipping: the
    /// impacts (diagnostic only; the headline metric uses every saturated sample).
    std::vector<std::int64_t> impact_t_ns;
};

/// Impact diagnostic: a saturated sample within ±kImpactWindow_ns of |a| > kImpactAccel_mps2
/// is "near an impact". In flight |a| is the centripetal ω²r (≲ 30 m/s² at 15 rad/s, r ≈ 0.1 m).
constexpr double kImpactAccel_mps2 = 50.0;
constexpr std::int64_t kImpactWindow_ns = 20'000'000;

/// Loads DIR/run.lcm and DIR/truth_omega.csv (optional). Throws std::runtime_error.
EvalRun load_run(const std::string& dir);

/// Run folders named by `args`: a folder with run.lcm is a run, otherwise its sub-folders
/// that are runs, sorted by name.
std::vector<std::string> find_runs(const std::vector<std::string>& args);

/// One variant of the evaluation: a config file's text on top of the log's calibration.
struct Variant {
    std::string name;
    std::string config;
};
/// The options beyond the paper (a-d, all) for both estimate variances (Table 3: 3.65;
/// prototype: 0.274); the first is the paper's set-up.
std::vector<Variant> option_variants();
/// The centre of mass moved by ±1 and ±2 cm along each rig axis from `com_rig_m`.
struct ComShift {
    int axis = 0;
    double shift_m = 0.0;
};
std::vector<ComShift> com_shifts();
std::string com_config(const Eigen::Vector3d& com_rig_m, const ComShift& s);

/// Per saturated sample of one run under one variant.
struct SampleRow {
    std::int64_t t_ns = 0;
    bool near_impact = false;
    double err_without_vn = std::nan(""), err_with_vn = std::nan("");
    double err_without_truth = std::nan(""), err_with_truth = std::nan("");
};

struct RunResult {
    ErrorSet vn100, truth;
    ErrorSet vn100_clear, truth_clear;  // the same, without samples near impacts (diagnostic)
    std::size_t samples = 0, saturated = 0, estimated = 0;
    std::vector<SampleRow> rows;
    rigsaave::SmoothResult smooth;  // kept only when asked (plots)
};

RunResult evaluate(const EvalRun& run, const std::string& config_text, bool keep_smooth);

}  // namespace tumble::rigeval
