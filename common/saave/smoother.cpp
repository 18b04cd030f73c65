#include "saave/smoother.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace tumble::saave {

RateEstimate to_rate_estimate(double t_s, const State3& state) {
    RateEstimate r;
    r.t_s = t_s;
    for (std::size_t i = 0; i < 3; ++i) {
        r.omega_radps[i] = state[i].mean(0);
        r.omega_dot_radps2[i] = state[i].mean(1);
        r.omega_var_rad2ps2[i] = state[i].cov(0, 0);
        r.omega_dot_var_rad2ps4[i] = state[i].cov(1, 1);
        r.cov_rad2ps2[i * 4] = state[i].cov(0, 0);  // diagonal of the row-major 3×3
    }
    return r;
}

namespace model {

Eigen::Matrix2d transition(double dt_s) {
    Eigen::Matrix2d phi;
    phi << 1.0, dt_s, 0.0, 1.0;
    return phi;
}

Eigen::Matrix2d process_noise(double dt_s, double q_rad2ps5) {
    const double dt2 = dt_s * dt_s;
    Eigen::Matrix2d q;
    q << dt2 * dt_s / 3.0, dt2 / 2.0, dt2 / 2.0, dt_s;
    return q_rad2ps5 * q;
}

AxisGauss prior(const SmootherParams& p) {
    AxisGauss x;
    x.mean << p.initial_omega_radps, p.initial_omega_dot_radps2;
    x.cov << p.initial_omega_var_rad2ps2, 0.0, 0.0, p.initial_omega_dot_var_rad2ps4;
    return x;
}

AxisGauss predict(const AxisGauss& x, double dt_s, double q_rad2ps5) {
    const Eigen::Matrix2d phi = transition(dt_s);
    AxisGauss y;
    y.mean = phi * x.mean;
    y.cov = phi * x.cov * phi.transpose() + process_noise(dt_s, q_rad2ps5);
    return y;
}

AxisGauss update(const AxisGauss& x, double z_radps, double var_rad2ps2) {
    // H = [1 0]: the gain is the first column of P over the innovation variance.
    const double s = x.cov(0, 0) + var_rad2ps2;
    const Eigen::Vector2d k = x.cov.col(0) / s;
    AxisGauss y;
    y.mean = x.mean + k * (z_radps - x.mean(0));
    // Joseph-free form kept symmetric: P − k kᵀ s.
    y.cov = x.cov - k * k.transpose() * s;
    return y;
}

namespace {
constexpr double kInvSqrt2Pi = 0.39894228040143267794;
constexpr double kInvSqrt2 = 0.70710678118654752440;
}  // namespace

AxisGauss truncate_lower(const AxisGauss& x, double signed_bound_radps) {
    const double s = signed_bound_radps < 0.0 ? -1.0 : 1.0;
    const double p00 = x.cov(0, 0);
    if (!(p00 > 0.0)) return x;
    const double sigma = std::sqrt(p00);
    const double mu_y = s * x.mean(0);  // y = s·ω ≥ L
    const double alpha = (std::abs(signed_bound_radps) - mu_y) / sigma;
    if (alpha < -30.0) return x;  // the bound is 30 σ below: nothing to cut
    double lambda = 0.0;          // inverse Mills ratio φ(α)/(1 − Φ(α))
    double var_factor = 0.0;      // Var(y | y ≥ L) / σ²
    if (alpha <= 30.0) {
        const double tail = 0.5 * std::erfc(alpha * kInvSqrt2);
        lambda = kInvSqrt2Pi * std::exp(-0.5 * alpha * alpha) / tail;
        var_factor = 1.0 - lambda * (lambda - alpha);
    } else {
        // Asymptotic series: λ = α + 1/α − 2/α³, 1 − λ(λ − α) = 1/α² − 6/α⁴ (error ~50/α⁶).
        const double a2 = alpha * alpha;
        lambda = alpha + 1.0 / alpha - 2.0 / (a2 * alpha);
        var_factor = 1.0 / a2 - 6.0 / (a2 * a2);
    }
    var_factor = std::clamp(var_factor, 1e-12, 1.0);
    const double mean_w = s * (mu_y + sigma * lambda);
    const double var_w = p00 * var_factor;
    // Carry the change of the ω marginal to ω̇ through the regression on ω.
    const Eigen::Vector2d c = x.cov.col(0);
    AxisGauss y;
    y.mean = x.mean + c / p00 * (mean_w - x.mean(0));
    y.cov = x.cov + c * c.transpose() * ((var_w - p00) / (p00 * p00));
    return y;
}

AxisGauss apply(const AxisGauss& predicted, const AxisMeasurement& m) {
    switch (m.kind) {
        case MeasurementKind::kValue: return update(predicted, m.z_radps, m.var_rad2ps2);
        case MeasurementKind::kLowerBound: return truncate_lower(predicted, m.z_radps);
        case MeasurementKind::kNone: break;
    }
    return predicted;
}

AxisGauss rts(const AxisGauss& filtered,
              const AxisGauss& predicted_next,
              const AxisGauss& smoothed_next,
              double dt_s) {
    const Eigen::Matrix2d gain =
        filtered.cov * transition(dt_s).transpose() * predicted_next.cov.inverse();
    AxisGauss y;
    y.mean = filtered.mean + gain * (smoothed_next.mean - predicted_next.mean);
    y.cov = filtered.cov + gain * (smoothed_next.cov - predicted_next.cov) * gain.transpose();
    y.cov = 0.5 * (y.cov + y.cov.transpose());
    return y;
}

AxisGauss interpolate(const AxisGauss& filtered_k,
                      const AxisGauss& smoothed_next,
                      double tau_minus_tk_s,
                      double tnext_minus_tau_s,
                      double q_rad2ps5) {
    const AxisGauss at_tau = predict(filtered_k, tau_minus_tk_s, q_rad2ps5);
    if (tnext_minus_tau_s <= 0.0) return smoothed_next;
    const AxisGauss next_pred = predict(at_tau, tnext_minus_tau_s, q_rad2ps5);
    return rts(at_tau, next_pred, smoothed_next, tnext_minus_tau_s);
}

}  // namespace model

StepStatus CausalFilter::step(const SampleMeasurement& m) {
    if (!initialized_) {
        const AxisGauss p = model::prior(params_);
        for (std::size_t i = 0; i < 3; ++i) {
            predicted_[i] = p;
            filtered_[i] = model::apply(p, m.axis[i]);
        }
        t_s_ = m.t_s;
        last_dt_s_ = 0.0;
        initialized_ = true;
        return StepStatus::kOk;
    }
    const double dt = m.t_s - t_s_;
    if (!(dt >= 0.0)) return StepStatus::kTimeNotIncreasing;
    for (std::size_t i = 0; i < 3; ++i) {
        predicted_[i] = model::predict(filtered_[i], dt, params_.jerk_psd_rad2ps5);
        filtered_[i] = model::apply(predicted_[i], m.axis[i]);
    }
    t_s_ = m.t_s;
    last_dt_s_ = dt;
    return StepStatus::kOk;
}

RateEstimate CausalFilter::predict_to(double t_s) const {
    const double dt = t_s - t_s_;
    if (!(dt > 0.0)) return current();
    State3 s;
    for (std::size_t i = 0; i < 3; ++i) {
        s[i] = model::predict(filtered_[i], dt, params_.jerk_psd_rad2ps5);
    }
    return to_rate_estimate(t_s, s);
}

FixedLagSmoother::FixedLagSmoother(const SmootherParams& params, std::size_t lag_samples)
    : params_(params), lag_(lag_samples), filter_(params), ring_(lag_samples + 1) {}

const FixedLagSmoother::Slot& FixedLagSmoother::slot(std::size_t i_from_oldest) const {
    return ring_[(head_ + i_from_oldest) % ring_.size()];
}

void FixedLagSmoother::smooth_oldest(State3& oldest, State3& next) const {
    State3 s = slot(count_ - 1).filtered;
    for (std::size_t j = count_ - 1; j-- > 0;) {
        const Slot& later = slot(j + 1);
        if (j == 0) next = s;
        for (std::size_t i = 0; i < 3; ++i) {
            s[i] = model::rts(slot(j).filtered[i], later.predicted[i], s[i], later.dt_s);
        }
    }
    oldest = s;
}

void FixedLagSmoother::pop_oldest(const State3& oldest_smoothed, const State3& next_smoothed) {
    last_out_ = slot(0);
    last_smoothed_ = oldest_smoothed;
    have_last_ = true;
    have_next_ = count_ >= 2;
    if (have_next_) {
        next_smoothed_ = next_smoothed;
        next_t_s_ = slot(1).t_s;
        next_dt_s_ = slot(1).dt_s;
    }
    head_ = (head_ + 1) % ring_.size();
    --count_;
}

bool FixedLagSmoother::push(const SampleMeasurement& m, RateEstimate& out, StepStatus* status) {
    const StepStatus st = filter_.step(m);
    if (status != nullptr) *status = st;
    if (st != StepStatus::kOk) return false;
    Slot& s = ring_[(head_ + count_) % ring_.size()];
    s.t_s = filter_.time_s();
    s.dt_s = filter_.last_dt_s();
    s.predicted = filter_.predicted();
    s.filtered = filter_.filtered();
    ++count_;
    if (count_ <= lag_) return false;
    return flush(out);
}

bool FixedLagSmoother::flush(RateEstimate& out) {
    if (count_ == 0) return false;
    State3 oldest;
    State3 next;
    smooth_oldest(oldest, next);
    out = to_rate_estimate(slot(0).t_s, oldest);
    pop_oldest(oldest, next);
    return true;
}

bool FixedLagSmoother::interpolate(double t_s, RateEstimate& out) const {
    if (!have_last_ || t_s < last_out_.t_s) return false;
    if (t_s == last_out_.t_s) {
        out = to_rate_estimate(t_s, last_smoothed_);
        return true;
    }
    if (!have_next_ || t_s > next_t_s_) return false;
    State3 s;
    for (std::size_t i = 0; i < 3; ++i) {
        s[i] = model::interpolate(last_out_.filtered[i],
                                  next_smoothed_[i],
                                  t_s - last_out_.t_s,
                                  next_t_s_ - t_s,
                                  params_.jerk_psd_rad2ps5);
    }
    out = to_rate_estimate(t_s, s);
    return true;
}

StepStatus RtsSmoother::add(const SampleMeasurement& m) {
    const StepStatus st = filter_.step(m);
    if (st != StepStatus::kOk) return st;
    Knot k;
    k.t_s = filter_.time_s();
    k.dt_s = filter_.last_dt_s();
    k.predicted = filter_.predicted();
    k.filtered = filter_.filtered();
    k.smoothed = k.filtered;
    knots_.push_back(k);
    return st;
}

void RtsSmoother::smooth() {
    if (knots_.empty()) return;
    knots_.back().smoothed = knots_.back().filtered;
    for (std::size_t k = knots_.size() - 1; k-- > 0;) {
        const Knot& next = knots_[k + 1];
        for (std::size_t i = 0; i < 3; ++i) {
            knots_[k].smoothed[i] =
                model::rts(knots_[k].filtered[i], next.predicted[i], next.smoothed[i], next.dt_s);
        }
    }
}

bool RtsSmoother::interpolate(double t_s, RateEstimate& out) const {
    if (knots_.empty() || t_s < knots_.front().t_s) return false;
    const double q = params_.jerk_psd_rad2ps5;
    State3 s;
    if (t_s >= knots_.back().t_s) {
        // No data after the last knot: the posterior there is its prediction.
        for (std::size_t i = 0; i < 3; ++i) {
            s[i] = model::predict(knots_.back().smoothed[i], t_s - knots_.back().t_s, q);
        }
        out = to_rate_estimate(t_s, s);
        return true;
    }
    // The last knot with t_k ≤ t_s; its successor exists since t_s < the last time.
    const auto it = std::upper_bound(
        knots_.begin(), knots_.end(), t_s, [](double t, const Knot& k) { return t < k.t_s; });
    const Knot& next = *it;
    const Knot& prev = *(it - 1);
    if (t_s == prev.t_s) {
        out = to_rate_estimate(t_s, prev.smoothed);
        return true;
    }
    for (std::size_t i = 0; i < 3; ++i) {
        s[i] = model::interpolate(
            prev.filtered[i], next.smoothed[i], t_s - prev.t_s, next.t_s - t_s, q);
    }
    out = to_rate_estimate(t_s, s);
    return true;
}

}  // namespace tumble::saave
