#include "saave/estimator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace tumble::saave {

const char* reject_reason_name(RejectReason reason) {
    switch (reason) {
        case RejectReason::kNone: return "none";
        case RejectReason::kNoAxis: return "no_axis";
        case RejectReason::kDegenerateLeverArm: return "degenerate_lever_arm";
        case RejectReason::kAccelClipped: return "accel_clipped";
        case RejectReason::kTwoAxesSaturated: return "two_axes_saturated";
        case RejectReason::kAllAxesSaturated: return "all_axes_saturated";
        case RejectReason::kNegativeRadicand: return "negative_radicand";
        case RejectReason::kContact: return "contact";
        case RejectReason::kTangentialInconsistent: return "tangential_inconsistent";
        case RejectReason::kDegenerateAxis: return "degenerate_axis";
    }
    return "unknown";
}

bool FlightClassifier::update(double com_specific_force_mps2) {
    if (com_specific_force_mps2 < params_.flight_below_mps2) {
        ++below_run_;
        above_run_ = 0;
    } else if (com_specific_force_mps2 > params_.contact_above_mps2) {
        ++above_run_;
        below_run_ = 0;
    } else {
        // The dead band between the thresholds holds the state and breaks both runs.
        below_run_ = 0;
        above_run_ = 0;
    }
    if (!in_flight_ && below_run_ >= params_.flight_enter_samples) in_flight_ = true;
    if (in_flight_ && above_run_ >= params_.contact_enter_samples) in_flight_ = false;
    return in_flight_;
}

Estimator::Estimator(const ImuParams& imu, const EstimatorParams& params)
    : imu_(imu),
      params_(params),
      lever_arm_m_(imu.lever_arm_imu_m[0], imu.lever_arm_imu_m[1], imu.lever_arm_imu_m[2]),
      lever_arm_cov_m2_(Eigen::Matrix3d::Identity() * imu.lever_arm_sigma_m *
                        imu.lever_arm_sigma_m),
      flight_(params.flight) {}

void Estimator::set_lever_arm(const Eigen::Vector3d& t_m, const Eigen::Matrix3d& cov_m2) {
    lever_arm_m_ = t_m;
    lever_arm_cov_m2_ = cov_m2;
}

void Estimator::set_axis(const Eigen::Vector3d& axis) {
    const double n = axis.norm();
    if (!(n > 1e-12)) return;
    axis_ = axis / n;
    has_axis_ = true;
}

void Estimator::reset() {
    has_axis_ = false;
    axis_ = Eigen::Vector3d(0.0, 0.0, 1.0);
    last_omega_radps_.setZero();
    has_last_omega_ = false;
    axis_rate_rad_per_sample_ = 0.0;
    samples_since_axis_ = 0;
    flight_.reset();
}

namespace {
double sign_of(double x) { return x < 0.0 ? -1.0 : 1.0; }
}  // namespace

// Eqs. 5 and 6, with options (a) and (c). Fills out.omega_radps on success.
RejectReason Estimator::solve(const EstimatorInput& in,
                              const Eigen::Vector3d& e,
                              EstimatorResult& out,
                              std::uint8_t n_saturated) const {
    // Eq. 5: r = t − (t·e)e, the lever arm orthogonal to the axis (Assumption 4).
    const Eigen::Vector3d r = lever_arm_m_ - lever_arm_m_.dot(e) * e;
    const double r_norm = r.norm();
    if (r_norm < params_.min_lever_arm_m) return RejectReason::kDegenerateLeverArm;
    const Eigen::Vector3d r_hat = r / r_norm;
    const Eigen::Vector3d a(in.accel_mps2[0], in.accel_mps2[1], in.accel_mps2[2]);
    // Eq. 4: in free fall ã = −ω²r + ω̇×r; the x axis of frame R is −r̂, its y axis ∓ e×r̂.
    out.centripetal_mps2 = -a.dot(r_hat);
    out.tangential_mps2 = a.dot(e.cross(r_hat));
    out.omega_sq_rad2ps2 = out.centripetal_mps2 / r_norm;
    out.axial_mps2 = a.dot(e);
    if (params_.options.tangential_check &&
        std::abs(out.tangential_mps2) >
            params_.max_tangential_ratio * std::max(out.centripetal_mps2, 0.0) +
                params_.tangential_slack_mps2) {
        return RejectReason::kTangentialInconsistent;
    }
    // Eq. 6: what |ω|² leaves after the unsaturated axes.
    double radicand = out.omega_sq_rad2ps2;
    double share_sq = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
        if (in.saturated[i]) {
            share_sq += e[static_cast<Eigen::Index>(i)] * e[static_cast<Eigen::Index>(i)];
        } else {
            radicand -= in.gyro_radps[i] * in.gyro_radps[i];
        }
    }
    if (radicand < 0.0) return RejectReason::kNegativeRadicand;
    const double clipped_norm = std::sqrt(radicand);
    double share = 1.0;
    if (n_saturated > 1) {
        // Option (a): the clipped components keep the proportions of the previous axis.
        share = std::sqrt(share_sq);
        if (share < params_.min_axis_share) return RejectReason::kDegenerateAxis;
    }
    if (params_.options.per_sample_variance)
        fill_variance(in, e, r, radicand, share, n_saturated, out);
    for (std::size_t i = 0; i < 3; ++i) {
        if (!in.saturated[i]) continue;
        const double part = n_saturated > 1
                                ? clipped_norm * std::abs(e[static_cast<Eigen::Index>(i)]) / share
                                : clipped_norm;
        // The true rate is at least the clipping point; the sign is the clipped reading's.
        out.omega_radps[i] =
            sign_of(in.gyro_radps[i]) * std::max(part, imu_.gyro_saturation_radps[i]);
    }
    return RejectReason::kNone;
}

double Estimator::axis_sigma_rad() const {
    // The axis is the last one formed; it has turned since by about its last rate of turn
    // times the samples in between (Assumption 3 made a variance).
    const double drift = axis_rate_rad_per_sample_ *
                         static_cast<double>(std::max<std::uint32_t>(samples_since_axis_, 1));
    return std::max(drift, params_.min_axis_sigma_rad);
}

// First-order variance of Eq. 6 (docs/saave.md "Variance per sample"). With f = −ã·r/|r|²
// (Eq. 4) and F = f − Σ ω̃_j² over the unsaturated axes, ω_i = √F (times |e_i|/‖e_S‖ under
// option a), so var ω_i = var F / (4F). var F sums: the accelerometer noise on ã, the
// specific force along e that Eqs. 4-5 leave unexplained (beyond the noise: contact, drag,
// an axis that moved) taken as equally likely along r̂, the lever arm's covariance through
// r = (I − eeᵀ)t, the axis' drift through r, and the gyro noise on the unsaturated axes.
void Estimator::fill_variance(const EstimatorInput& in,
                              const Eigen::Vector3d& e,
                              const Eigen::Vector3d& r,
                              double radicand,
                              double share,
                              std::uint8_t n_saturated,
                              EstimatorResult& out) const {
    const Eigen::Vector3d a(in.accel_mps2[0], in.accel_mps2[1], in.accel_mps2[2]);
    const double rn2 = r.squaredNorm();
    const double f = out.omega_sq_rad2ps2;
    const double sa2 = params_.accel_sigma_mps2 * params_.accel_sigma_mps2;
    double var_f = sa2 / rn2;
    // In free flight ω̇ is gyroscopic, |ω̇| ≤ κ|ω|² (Euler's equations, κ from the inertia), so
    // a tangential part beyond κ·a_c is a contact force too (it adds along r̂ as much).
    const double t_excess =
        std::max(0.0,
                 std::abs(out.tangential_mps2) -
                     params_.flight_tangential_ratio * std::max(out.centripetal_mps2, 0.0));
    var_f += (std::max(0.0, out.axial_mps2 * out.axial_mps2 - sa2) + t_excess * t_excess) / rn2;
    const Eigen::Vector3d df_dr = -a / rn2 - 2.0 * f * r / rn2;
    const Eigen::Vector3d g = df_dr - df_dr.dot(e) * e;  // through r = (I − eeᵀ)t
    var_f += g.dot(lever_arm_cov_m2_ * g);
    // δr = −(t·δe)e − (t·e)δe for δe ⊥ e, each of its two directions with σ of the drift.
    const Eigen::Vector3d r_hat = r / std::sqrt(rn2), u2 = e.cross(r_hat);
    const double te = lever_arm_m_.dot(e), sd = axis_sigma_rad();
    for (const Eigen::Vector3d& u : {r_hat, u2}) {
        const double c = df_dr.dot(-lever_arm_m_.dot(u) * e - te * u);
        var_f += sd * sd * c * c;
    }
    double var_F = var_f;
    const double sg2 = params_.gyro_sigma_radps * params_.gyro_sigma_radps;
    for (std::size_t j = 0; j < 3; ++j)
        if (!in.saturated[j]) var_F += 4.0 * in.gyro_radps[j] * in.gyro_radps[j] * sg2;
    // Near F = 0 the linearisation fails; the estimate is clamped to the saturation point
    // there, so take F no smaller than the clipped axes' square.
    double F = radicand;
    for (std::size_t i = 0; i < 3; ++i)
        if (in.saturated[i])
            F = std::max(F, imu_.gyro_saturation_radps[i] * imu_.gyro_saturation_radps[i]);
    for (std::size_t i = 0; i < 3; ++i) {
        if (!in.saturated[i]) continue;
        const double part =
            n_saturated > 1 ? std::abs(e[static_cast<Eigen::Index>(i)]) / share : 1.0;
        out.var_rad2ps2[i] = part * part * var_F / (4.0 * F);
    }
}

void Estimator::update_flight(const EstimatorInput& in,
                              const EstimatorResult& candidate,
                              std::uint8_t n_saturated) {
    // ω reference: the reading when nothing clips, this sample's estimate when it was formed,
    // else the previous output (docs/saave.md "Option (b)").
    Eigen::Vector3d w;
    if (n_saturated == 0 || candidate.reason == RejectReason::kNone) {
        w = Eigen::Vector3d(
            candidate.omega_radps[0], candidate.omega_radps[1], candidate.omega_radps[2]);
    } else if (has_last_omega_) {
        w = last_omega_radps_;
    } else {
        return;
    }
    const Eigen::Vector3d a(in.accel_mps2[0], in.accel_mps2[1], in.accel_mps2[2]);
    const Eigen::Vector3d a_com = a - w.cross(w.cross(lever_arm_m_));
    flight_.update(a_com.norm());
}

EstimatorResult Estimator::estimate(const EstimatorInput& in) {
    EstimatorResult out;
    out.omega_radps = in.gyro_radps;
    out.saturated = in.saturated;
    std::uint8_t n_saturated = 0;
    for (bool s : in.saturated) n_saturated = static_cast<std::uint8_t>(n_saturated + (s ? 1 : 0));

    if (n_saturated > 0) {
        Eigen::Vector3d e = axis_;
        bool have_e = has_axis_;
        if (!have_e && params_.options.axis_from_reading_when_none) {
            const Eigen::Vector3d g(in.gyro_radps[0], in.gyro_radps[1], in.gyro_radps[2]);
            if (g.norm() >= params_.min_axis_rate_radps) {
                e = g.normalized();
                have_e = true;
            }
        }
        const bool multi = params_.options.multi_axis_from_prior;
        if (in.accel_clipped) {
            out.reason = RejectReason::kAccelClipped;
        } else if (n_saturated == 3 && !multi) {
            out.reason = RejectReason::kAllAxesSaturated;
        } else if (n_saturated == 2 && !multi) {
            out.reason = RejectReason::kTwoAxesSaturated;
        } else if (!have_e) {
            out.reason = RejectReason::kNoAxis;
        } else {
            out.reason = solve(in, e, out, n_saturated);
        }
    }
    if (params_.options.flight_gate) {
        update_flight(in, out, n_saturated);
        if (n_saturated > 0 && out.reason == RejectReason::kNone && !flight_.in_flight()) {
            out.reason = RejectReason::kContact;
        }
    }
    out.in_flight = flight_.in_flight();
    ++samples_since_axis_;

    for (std::size_t i = 0; i < 3; ++i) {
        if (!in.saturated[i]) continue;
        if (out.reason == RejectReason::kNone) {
            out.source[i] = AxisSource::kEstimate;
        } else {
            out.source[i] = AxisSource::kRejected;
            out.omega_radps[i] = in.gyro_radps[i];
        }
    }
    if (out.reason == RejectReason::kNone) {
        const Eigen::Vector3d w(out.omega_radps[0], out.omega_radps[1], out.omega_radps[2]);
        last_omega_radps_ = w;
        has_last_omega_ = true;
        if (w.norm() >= params_.min_axis_rate_radps) {
            const Eigen::Vector3d next = w.normalized();
            if (has_axis_) {
                // The chord |e₁ − e₂| = 2 sin(θ/2) for the angle (no acos per sample): θ to
                // θ²/24 relative, 4e-5 at a step's usual 0.03 rad.
                axis_rate_rad_per_sample_ =
                    (next - axis_).norm() /
                    static_cast<double>(std::max<std::uint32_t>(samples_since_axis_, 1));
            }
            axis_ = next;
            has_axis_ = true;
            samples_since_axis_ = 0;
        }
    }
    return out;
}

}  // namespace tumble::saave
