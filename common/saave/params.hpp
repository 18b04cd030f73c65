#pragma once
// SAAVE parameters (paper §3.1, Table 3; docs/method.md "Prototype: SAAVE" and "Using the WNOJ
// prior for SAAVE's per-axis smoothing"). Plain structs with defaults; units in the names.

#include <array>
#include <cstdint>

#include "saave/correction.hpp"
#include "saave/lever_arm.hpp"

namespace tumble::saave {

inline constexpr double kStandardGravity_mps2 = 9.80665;

/// Discrete-time variance of white noise sampled at rate_hz from its density
/// N [unit/√Hz]: σ² = N²·f_s (docs/method.md §3). The MTi-30 gyro's 0.03 °/s/√Hz
/// (5.236e-4 rad/s/√Hz) gives 2.74e-5 rad²/s² at 100 Hz and 1.1e-4 at 400 Hz.
constexpr double discrete_variance_from_density(double density_per_sqrthz, double rate_hz) {
    return density_per_sqrthz * density_per_sqrthz * rate_hz;
}

/// MTi-30 gyro noise density [rad/s/√Hz] (0.03 °/s/√Hz).
inline constexpr double kMti30GyroDensity_radps_sqrthz = 0.03 * 3.14159265358979323846 / 180.0;
/// MTi-30 accelerometer noise density [m/s²/√Hz] (60 µg/√Hz).
inline constexpr double kMti30AccelDensity_mps2_sqrthz = 60e-6 * kStandardGravity_mps2;

/// The device and its mounting: from the calibration message or the config file.
struct ImuParams {
    /// Observed gyro clipping point per IMU axis [rad/s]. The MTi-30 clipped at 10.5 rad/s in
    /// the paper (§3.1), not at its datasheet 7.85 rad/s: this is configuration.
    std::array<double, 3> gyro_saturation_radps{10.5, 10.5, 10.5};
    /// Accelerometer full scale per axis [m/s²] (MTi-30: 200).
    double accel_range_mps2 = 200.0;
    /// Lever arm t from the centre of mass to the IMU, IMU frame [m] (paper Fig. 3).
    /// Zero by default: until it is configured every estimate is rejected with
    /// kDegenerateLeverArm. The prototype's rig used (−0.022, −0.085, 0.055).
    std::array<double, 3> lever_arm_imu_m{0.0, 0.0, 0.0};
    /// Its 1σ per axis [m]: the calibration's COM σ (hand balancing: about 3 mm; a user's COM
    /// is known to a centimetre at best). The prior of the lever-arm filter, and the lever
    /// arm's share of each estimate's variance when it is fixed.
    double lever_arm_sigma_m = 0.01;
    /// Scale factor and misalignment (saave/correction.hpp), applied after detection.
    Correction gyro_correction = kIdentityCorrection;
    Correction accel_correction = kIdentityCorrection;
};

/// Saturation detector (docs/design.md "SAAVE").
struct DetectorParams {
    /// An axis is saturated when |ω̃| ≥ saturation point − margin [rad/s] (or flagged).
    /// 0.05 rad/s is ~10 σ of the MTi-30 gyro noise at 100 Hz: a clipped reading that
    /// wobbles by noise or quantisation is still caught, a valid one is rarely taken.
    double gyro_margin_radps = 0.05;
    /// The accelerometer clips when |ã_i| ≥ range − margin [m/s²] (or flagged).
    double accel_margin_mps2 = 0.5;
};

/// Option (b): flight/contact classifier with hysteresis on the specific force at the centre
/// of mass, |ã − ω×(ω×t)| (zero in free fall, Assumption 2; ≈ g or more in contact).
struct FlightClassifierParams {
    /// Enter flight after flight_enter_samples consecutive samples below this [m/s²].
    double flight_below_mps2 = 0.3 * kStandardGravity_mps2;
    /// Enter contact after contact_enter_samples consecutive samples above this [m/s²].
    double contact_above_mps2 = 0.6 * kStandardGravity_mps2;
    std::uint32_t flight_enter_samples = 3;
    /// One sample: a contact lasts 5-20 ms, one or two samples at 100 Hz.
    std::uint32_t contact_enter_samples = 1;
};

/// Options beyond the paper, each off by default (paper behaviour).
struct EstimatorOptions {
    /// (a) Two or three axes saturated at once: split the remaining |ω|² among the clipped
    /// axes along the previous rotation axis e (paper Assumption 5 dropped).
    bool multi_axis_from_prior = false;
    /// (b) Gate the free-fall assumption with the flight/contact classifier.
    bool flight_gate = false;
    /// (c) Reject when the tangential part of ã (along e×r̂) is large against the centripetal.
    bool tangential_check = false;
    /// With no previous axis, take the current (clipped) reading's direction instead of
    /// rejecting with kNoAxis.
    bool axis_from_reading_when_none = false;
    /// Each estimate carries its own variance, propagated from the accelerometer and gyro
    /// noise, the lever arm's covariance, the axis' drift and the specific force the model
    /// leaves unexplained (docs/saave.md "Variance per sample"). Off: the smoother gets
    /// SmootherParams.estimate_var_rad2ps2 for every estimate (paper Table 3).
    bool per_sample_variance = true;
};

struct EstimatorParams {
    /// |r| below this is a degenerate lever arm (IMU on the rotation axis, Assumption 1) [m].
    double min_lever_arm_m = 0.01;
    /// The rotation axis is updated from an output ω only when |ω| is at least this [rad/s]:
    /// below it the direction of a noisy reading is meaningless.
    double min_axis_rate_radps = 0.5;
    /// (a) Reject with kDegenerateAxis when the clipped axes' share of e has a norm below this.
    double min_axis_share = 0.05;
    /// (c) Reject when |ã·(e×r̂)| > ratio·(ã·−r̂) + slack.
    double max_tangential_ratio = 0.5;
    double tangential_slack_mps2 = 0.5;
    /// Accelerometer and gyro white noise per sample, for the per-sample variance (MTi-30 at
    /// 100 Hz: 60 µg/√Hz and 0.03 °/s/√Hz; discrete_variance_from_density).
    double accel_sigma_mps2 = 5.9e-3;
    double gyro_sigma_radps = 5.2e-3;
    /// The axis of the previous sample is off by at least this [rad] (the gyro noise on a
    /// 10 rad/s reading: 5e-4).
    double min_axis_sigma_rad = 5e-4;
    /// Free flight's bound on the tangential part of ã against the centripetal: |ω̇| ≤ κ|ω|²
    /// by Euler's equations with κ = max|I_i − I_j| / min I_k (the TIGS-like cage of
    /// docs/rigsim.md, inertia 0.38-0.45 kg m²: 0.18). Beyond it the specific force is taken
    /// as unexplained (a contact) in the estimate's variance.
    double flight_tangential_ratio = 0.2;
    FlightClassifierParams flight;
    EstimatorOptions options;
};

/// Where the estimator's lever arm comes from (docs/saave.md "Lever arm from the data").
enum class LeverArmMode : std::uint8_t {
    kFixed = 0,  // the calibration's (or the config's) t, with σ ImuParams.lever_arm_sigma_m
    kAuto = 1,   // the lever-arm filter's estimate, the calibration's t its prior
};
const char* lever_arm_mode_name(LeverArmMode m);

/// The prototype's estimate variance (information 3.648, docs/method.md), a documented alternative
/// to the paper's Table 3 value 3.65 rad²/s².
inline constexpr double kPrototypeEstimateVar_rad2ps2 = 1.0 / 3.648;

/// Per-axis white-noise-on-jerk smoother (docs/method.md §3; paper Table 3).
struct SmootherParams {
    /// Angular jerk power spectral density q [rad²/s⁵] (Table 3: 1e6).
    double jerk_psd_rad2ps5 = 1e6;
    /// Gyro sample variance [rad²/s²] (Table 3: 2.74e-5 at 100 Hz; N²·f_s at other rates).
    double gyro_var_rad2ps2 = 2.74e-5;
    /// SAAVE estimate variance [rad²/s²] (Table 3: 3.65; prototype 0.274).
    double estimate_var_rad2ps2 = 3.65;
    /// Initial state prior per axis at the first sample: mean and variance of ω and ω̇.
    double initial_omega_radps = 0.0;
    double initial_omega_var_rad2ps2 = 1e2;
    double initial_omega_dot_radps2 = 0.0;
    double initial_omega_dot_var_rad2ps4 = 1e4;
};

struct PipelineParams {
    ImuParams imu;
    DetectorParams detector;
    EstimatorParams estimator;
    SmootherParams smoother;
    /// (d) A rejected saturated axis becomes the one-sided constraint sign(ω̃)·ω ≥ saturation
    /// point (truncated-Gaussian moment match) instead of no measurement.
    bool lower_bound_when_rejected = false;
    LeverArmMode lever_arm_mode = LeverArmMode::kAuto;
    /// The filter's own parameters; prior_sigma_m is set from ImuParams.lever_arm_sigma_m.
    LeverArmParams lever_arm;
};

}  // namespace tumble::saave
