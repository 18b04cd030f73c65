#pragma once
// SAAVE estimator (paper §3.1, Eqs. 1-6): the saturated gyro axis from the centripetal part of
// the specific force under free fall, with the rotation axis of the previous estimate.
// Real-time safe: fixed-size Eigen only, no allocation.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>

#include "saave/params.hpp"

namespace tumble::saave {

/// Per-axis source of the estimator's output; values match rig::saave_state_t SOURCE_*.
enum class AxisSource : std::int8_t { kGyro = 0, kEstimate = 1, kRejected = 2 };

/// Why the saturated axes of a sample got no estimate (docs/saave.md "Rejection reasons").
/// kNone when nothing was saturated or the estimate was accepted. Values are on the wire
/// (saave_state_t.reject_reason): append only.
enum class RejectReason : std::int8_t {
    kNone = 0,
    kNoAxis = 1,                  // no previous rotation axis yet (Assumption 3 has nothing)
    kDegenerateLeverArm = 2,      // |r| < min_lever_arm_m (Assumption 1)
    kAccelClipped = 3,            // accelerometer clipping: ã is not the specific force
    kTwoAxesSaturated = 4,        // Assumption 5 broken, option (a) off
    kAllAxesSaturated = 5,        // three axes clipped, option (a) off
    kNegativeRadicand = 6,        // Eq. 6 radicand < 0 (noise, or not free fall)
    kContact = 7,                 // option (b): the classifier says contact
    kTangentialInconsistent = 8,  // option (c): tangential part too large
    kDegenerateAxis = 9,          // option (a): e has no share on the clipped axes
};
inline constexpr std::size_t kRejectReasonCount = 10;
const char* reject_reason_name(RejectReason reason);

struct EstimatorInput {
    std::array<double, 3> gyro_radps{};
    std::array<double, 3> accel_mps2{};
    std::array<bool, 3> saturated{false, false, false};  // from the Detector
    bool accel_clipped = false;                          // from the Detector
};

struct EstimatorResult {
    /// Gyro on unsaturated axes, the estimate on accepted saturated ones, the clipped reading
    /// on rejected ones (source kRejected: the smoother gets no value from them).
    std::array<double, 3> omega_radps{};
    std::array<AxisSource, 3> source{AxisSource::kGyro, AxisSource::kGyro, AxisSource::kGyro};
    std::array<bool, 3> saturated{false, false, false};
    RejectReason reason = RejectReason::kNone;
    /// |ω|² from Eq. 5 when it was formed, else 0 [rad²/s²].
    double omega_sq_rad2ps2 = 0.0;
    /// Centripetal and tangential parts of ã when formed: ã·(−r̂), ã·(e×r̂) [m/s²].
    double centripetal_mps2 = 0.0;
    double tangential_mps2 = 0.0;
    /// Option (b): the classifier's state after this sample.
    bool in_flight = false;
    /// Variance of each estimated axis [rad²/s²] (docs/saave.md "Variance per sample"); 0 on
    /// the others.
    std::array<double, 3> var_rad2ps2{0.0, 0.0, 0.0};
    /// The specific force along the axis, ã·e [m/s²]: what Eqs. 4-5 leave unexplained.
    double axial_mps2 = 0.0;
};

/// Option (b). Hysteresis on the specific force at the centre of mass: flight after
/// flight_enter_samples consecutive samples below flight_below_mps2, contact after
/// contact_enter_samples consecutive samples above contact_above_mps2; in between the state
/// holds. Starts in contact (nothing known yet).
class FlightClassifier {
  public:
    explicit FlightClassifier(const FlightClassifierParams& params) : params_(params) {}
    bool update(double com_specific_force_mps2);
    bool in_flight() const { return in_flight_; }
    void reset() { *this = FlightClassifier(params_); }

  private:
    FlightClassifierParams params_;
    bool in_flight_ = false;
    std::uint32_t below_run_ = 0;
    std::uint32_t above_run_ = 0;
};

class Estimator {
  public:
    Estimator(const ImuParams& imu, const EstimatorParams& params);

    /// One sample. Updates the previous axis from an output with no rejected axis whose
    /// |ω| ≥ min_axis_rate_radps, and the flight classifier (option b) every sample.
    EstimatorResult estimate(const EstimatorInput& in);

    bool has_axis() const { return has_axis_; }
    const Eigen::Vector3d& axis() const { return axis_; }
    /// Seed or override the previous rotation axis (normalised here; ignored if ~zero).
    void set_axis(const Eigen::Vector3d& axis);
    void clear_axis() { has_axis_ = false; }
    /// The lever arm t and its covariance for the next samples (the lever-arm filter's).
    void set_lever_arm(const Eigen::Vector3d& t_m, const Eigen::Matrix3d& cov_m2);
    bool in_flight() const { return flight_.in_flight(); }
    void reset();

  private:
    RejectReason solve(const EstimatorInput& in,
                       const Eigen::Vector3d& e,
                       EstimatorResult& out,
                       std::uint8_t n_saturated) const;
    void update_flight(const EstimatorInput& in,
                       const EstimatorResult& candidate,
                       std::uint8_t n_saturated);

    ImuParams imu_;
    EstimatorParams params_;
    void fill_variance(const EstimatorInput& in,
                       const Eigen::Vector3d& e,
                       const Eigen::Vector3d& r,
                       double radicand,
                       double share,
                       std::uint8_t n_saturated,
                       EstimatorResult& out) const;
    double axis_sigma_rad() const;

    Eigen::Vector3d lever_arm_m_;
    Eigen::Matrix3d lever_arm_cov_m2_;
    Eigen::Vector3d axis_{0.0, 0.0, 1.0};
    // The axis' drift: its last change per sample, and samples since it was last updated.
    double axis_rate_rad_per_sample_ = 0.0;
    std::uint32_t samples_since_axis_ = 0;
    Eigen::Vector3d last_omega_radps_{0.0, 0.0, 0.0};
    bool has_axis_ = false;
    bool has_last_omega_ = false;
    FlightClassifier flight_;
};

}  // namespace tumble::saave
