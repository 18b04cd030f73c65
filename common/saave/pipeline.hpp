#pragma once
// The per-sample SAAVE path that rigd runs (docs/design.md "SAAVE"): detector, estimator and
// causal filter. No allocation, no exceptions; every failure class is counted.

#include <array>
#include <cstdint>

#include "saave/detector.hpp"
#include "saave/estimator.hpp"
#include "saave/lever_arm.hpp"
#include "saave/params.hpp"
#include "saave/smoother.hpp"

namespace tumble::saave {

struct PipelineInput {
    /// Measurement instant [s] (CLOCK_MONOTONIC ns × 1e-9: double keeps 0.2 ns at 1e6 s).
    double t_s = 0.0;
    std::array<double, 3> gyro_radps{};
    std::array<double, 3> accel_mps2{};
    std::array<bool, 3> gyro_clip{false, false, false};   // device clipping flags
    std::array<bool, 3> accel_clip{false, false, false};  // device clipping flags
};

enum class PipelineStatus : std::uint8_t {
    kOk = 0,
    kTimeNotIncreasing = 1,  // sample dropped: earlier than the previous one
    kNonFinite = 2,          // sample dropped: NaN or infinity in the input
};

struct PipelineOutput {
    double t_s = 0.0;
    std::array<double, 3> omega_radps{};  // filtered
    std::array<double, 9> cov_rad2ps2{};  // row-major 3×3, diagonal
    std::array<double, 3> raw_radps{};    // the estimator's per-sample output
    std::array<bool, 3> saturated{false, false, false};
    std::array<AxisSource, 3> source{AxisSource::kGyro, AxisSource::kGyro, AxisSource::kGyro};
    RejectReason reason = RejectReason::kNone;
    /// The variance the estimator gave each estimated axis (0 elsewhere) [rad²/s²].
    std::array<double, 3> estimate_var_rad2ps2{0.0, 0.0, 0.0};
    /// The lever-arm filter fused a block with this sample (LeverArmMode::kAuto): its state
    /// is new (lever_arm_filter().state()).
    bool lever_arm_updated = false;
};

struct PipelineCounters {
    std::uint64_t samples = 0;            // accepted samples
    std::uint64_t saturated_samples = 0;  // samples with at least one saturated axis
    std::uint64_t estimates = 0;          // samples whose saturated axes were estimated
    std::uint64_t time_errors = 0;
    std::uint64_t nonfinite_inputs = 0;
    std::array<std::uint64_t, kRejectReasonCount> rejected{};  // by RejectReason (index 0 unused)
};

/// The smoother input for one estimator result: gyro axes with the gyro variance, estimates
/// with the estimate variance, rejected axes with nothing or (option d) the lower bound
/// sign(ω̃)·ω ≥ saturation point. Shared by rigd's path and rigmap's batch smoothing.
SampleMeasurement make_measurement(double t_s,
                                   const EstimatorResult& result,
                                   const std::array<double, 3>& gyro_radps,
                                   const PipelineParams& params);

/// The lever-arm filter's parameters of a set-up (its prior σ is the IMU's lever_arm_sigma_m).
LeverArmParams lever_arm_filter_params(const PipelineParams& p);

class Pipeline {
  public:
    explicit Pipeline(const PipelineParams& params);

    PipelineStatus step(const PipelineInput& in, PipelineOutput& out);
    void reset();

    const PipelineCounters& counters() const { return counters_; }
    const EpisodeTracker& episodes() const { return episodes_; }
    EpisodeTracker& episodes() { return episodes_; }
    const Estimator& estimator() const { return estimator_; }
    Estimator& estimator() { return estimator_; }
    const CausalFilter& filter() const { return filter_; }
    const PipelineParams& params() const { return params_; }
    const LeverArmFilter& lever_arm_filter() const { return lever_arm_; }
    /// The calibration's lever arm: the filter's prior, and the estimator's t when fixed.
    Eigen::Vector3d prior_lever_arm_m() const;

  private:
    PipelineParams params_;
    Detector detector_;
    Estimator estimator_;
    CausalFilter filter_;
    LeverArmFilter lever_arm_;
    EpisodeTracker episodes_;
    PipelineCounters counters_;
};

}  // namespace tumble::saave
