#pragma once
// Per-axis white-noise-on-jerk smoothing of the angular rate (paper §3.1, last paragraph;
// docs/method.md "Using the WNOJ prior for SAAVE's per-axis smoothing").
//
// Per axis the state is x = (ω, ω̇) with ω̈ white of PSD q: Φ(Δt) = [[1, Δt], [0, 1]],
// Q(Δt) = q·[[Δt³/3, Δt²/2], [Δt²/2, Δt]]. A Kalman filter plus RTS smoother on this linear
// model is exactly the GP posterior the paper computed in batch. The three axes are
// independent (diagonal Q_c, per-axis measurements), so every 3×3 covariance is diagonal.
//
// One model implementation (namespace model) serves the three forms:
//   CausalFilter       rigd: one update per sample, no allocation;
//   FixedLagSmoother   rigd (optional): fixed rings sized at construction;
//   RtsSmoother        rigmap: the whole run.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "saave/params.hpp"

namespace tumble::saave {

/// Gaussian over one axis' (ω [rad/s], ω̇ [rad/s²]).
struct AxisGauss {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
};
using State3 = std::array<AxisGauss, 3>;

enum class MeasurementKind : std::uint8_t {
    kNone = 0,        // no information: predict only
    kValue = 1,       // ω = z + v, v ~ N(0, var)
    kLowerBound = 2,  // option (d): sign(z)·ω ≥ |z|
};

struct AxisMeasurement {
    MeasurementKind kind = MeasurementKind::kNone;
    double z_radps = 0.0;
    double var_rad2ps2 = 0.0;
};

struct SampleMeasurement {
    double t_s = 0.0;
    std::array<AxisMeasurement, 3> axis{};
};

/// Mean and covariance of ω at one time. cov is row-major 3×3 and diagonal (axes independent).
struct RateEstimate {
    double t_s = 0.0;
    std::array<double, 3> omega_radps{};
    std::array<double, 3> omega_dot_radps2{};
    std::array<double, 3> omega_var_rad2ps2{};
    std::array<double, 3> omega_dot_var_rad2ps4{};
    std::array<double, 9> cov_rad2ps2{};
};

RateEstimate to_rate_estimate(double t_s, const State3& state);

namespace model {
Eigen::Matrix2d transition(double dt_s);
Eigen::Matrix2d process_noise(double dt_s, double q_rad2ps5);
AxisGauss prior(const SmootherParams& params);
AxisGauss predict(const AxisGauss& x, double dt_s, double q_rad2ps5);
/// Scalar update with a direct measurement of ω.
AxisGauss update(const AxisGauss& x, double z_radps, double var_rad2ps2);
/// Option (d): moment match of the Gaussian truncated to sign(b)·ω ≥ |b|; the ω̇ component
/// follows through its linear regression on ω (the usual truncated Kalman step).
AxisGauss truncate_lower(const AxisGauss& x, double signed_bound_radps);
AxisGauss apply(const AxisGauss& predicted, const AxisMeasurement& m);
/// RTS backward step from the smoothed next knot over dt_s.
AxisGauss rts(const AxisGauss& filtered,
              const AxisGauss& predicted_next,
              const AxisGauss& smoothed_next,
              double dt_s);
/// Posterior at τ between knot k and k+1: the filtered knot k predicted to τ, then one RTS step
/// from the smoothed knot k+1. Exact for this Markov model: a knot with no measurement at τ
/// changes no other posterior, and this is its RTS value.
AxisGauss interpolate(const AxisGauss& filtered_k,
                      const AxisGauss& smoothed_next,
                      double tau_minus_tk_s,
                      double tnext_minus_tau_s,
                      double q_rad2ps5);
}  // namespace model

enum class StepStatus : std::uint8_t { kOk = 0, kTimeNotIncreasing = 1 };

/// Causal Kalman filter over the three axes.
class CausalFilter {
  public:
    explicit CausalFilter(const SmootherParams& params) : params_(params) {}

    /// Predict to m.t_s (none for the first sample: the initial prior holds there) and apply
    /// the measurements. An earlier time than the last is refused; an equal one is a second
    /// update at the same instant.
    StepStatus step(const SampleMeasurement& m);
    void reset() { initialized_ = false; }

    bool initialized() const { return initialized_; }
    double time_s() const { return t_s_; }
    /// Time since the previous sample of the last step [s] (0 after the first).
    double last_dt_s() const { return last_dt_s_; }
    const State3& filtered() const { return filtered_; }
    /// The prediction to this sample before its update.
    const State3& predicted() const { return predicted_; }
    RateEstimate current() const { return to_rate_estimate(t_s_, filtered_); }
    /// The filtered state predicted to t_s ≥ time_s() (an earlier time gives current()).
    RateEstimate predict_to(double t_s) const;

  private:
    SmootherParams params_;
    State3 filtered_{};
    State3 predicted_{};
    double t_s_ = 0.0;
    double last_dt_s_ = 0.0;
    bool initialized_ = false;
};

/// Fixed-lag smoother: each push returns the sample lag_samples back smoothed with every
/// measurement up to the newest. Rings sized at construction; push does not allocate.
class FixedLagSmoother {
  public:
    FixedLagSmoother(const SmootherParams& params, std::size_t lag_samples);

    /// True (and out filled) when a sample leaves the window.
    bool push(const SampleMeasurement& m, RateEstimate& out, StepStatus* status = nullptr);
    /// After the last push: the remaining samples, oldest first, smoothed with all data.
    bool flush(RateEstimate& out);
    /// Posterior at t_s between the last output sample and the next one in the window, given
    /// the same data as that output (exact, see model::interpolate). False outside.
    bool interpolate(double t_s, RateEstimate& out) const;

    std::size_t lag() const { return lag_; }
    const CausalFilter& filter() const { return filter_; }

  private:
    struct Slot {
        double t_s = 0.0;
        double dt_s = 0.0;  // from the previous sample
        State3 predicted{};
        State3 filtered{};
    };
    const Slot& slot(std::size_t i_from_oldest) const;
    /// Smoothed state of the oldest sample in the window (and of the next one, if any).
    void smooth_oldest(State3& oldest, State3& next) const;
    void pop_oldest(const State3& oldest_smoothed, const State3& next_smoothed);

    SmootherParams params_;
    std::size_t lag_;
    CausalFilter filter_;
    std::vector<Slot> ring_;
    std::size_t head_ = 0;  // index of the oldest
    std::size_t count_ = 0;
    // The last output and the smoothed next knot, for interpolate().
    bool have_last_ = false;
    Slot last_out_{};
    State3 last_smoothed_{};
    State3 next_smoothed_{};
    double next_t_s_ = 0.0;
    double next_dt_s_ = 0.0;
    bool have_next_ = false;
};

/// Full RTS smoother over a whole run (host side; vectors grow).
class RtsSmoother {
  public:
    explicit RtsSmoother(const SmootherParams& params) : params_(params), filter_(params) {}

    void reserve(std::size_t n) { knots_.reserve(n); }
    StepStatus add(const SampleMeasurement& m);
    /// Backward pass; call after the last add (again after further adds).
    void smooth();

    std::size_t size() const { return knots_.size(); }
    double time_s(std::size_t k) const { return knots_[k].t_s; }
    RateEstimate at(std::size_t k) const {
        return to_rate_estimate(knots_[k].t_s, knots_[k].smoothed);
    }
    RateEstimate filtered_at(std::size_t k) const {
        return to_rate_estimate(knots_[k].t_s, knots_[k].filtered);
    }
    const State3& smoothed_state(std::size_t k) const { return knots_[k].smoothed; }
    /// Posterior at any t_s ≥ the first knot (after the last: predicted from it). False before
    /// the first knot or when empty.
    bool interpolate(double t_s, RateEstimate& out) const;

  private:
    struct Knot {
        double t_s = 0.0;
        double dt_s = 0.0;
        State3 predicted{};
        State3 filtered{};
        State3 smoothed{};
    };
    SmootherParams params_;
    CausalFilter filter_;
    std::vector<Knot> knots_;
};

}  // namespace tumble::saave
