#include "imu/samples.hpp"

#include <algorithm>

namespace tumble::imu {

namespace {

// Where the held sample changes from k to k + 1 (k + 1 must exist).
double hold_switch_s(std::span<const ImuSample> samples, std::size_t k, SampleHold hold) {
    if (hold == SampleHold::kCentred) return 0.5 * (samples[k].t_s + samples[k + 1].t_s);
    return samples[k + 1].t_s;
}

}  // namespace

std::size_t held_sample(std::span<const ImuSample> samples, double t_s, SampleHold hold) {
    const auto it =
        std::upper_bound(samples.begin(), samples.end(), t_s, [](double t, const ImuSample& s) {
            return t < s.t_s;
        });
    if (it == samples.begin()) return 0;
    const std::size_t k = static_cast<std::size_t>(it - samples.begin()) - 1;
    if (hold == SampleHold::kCentred && k + 1 < samples.size() &&
        t_s >= hold_switch_s(samples, k, hold)) {
        return k + 1;
    }
    return k;
}

Eigen::Matrix3d gyro_psd_of(std::span<const ImuSample> samples,
                            std::size_t k,
                            const NoiseParams& noise) {
    const ImuSample& s = samples[k];
    if (!s.gyro_cov_rad2ps2) return noise.gyro_psd_rad2ps * Eigen::Matrix3d::Identity();
    double period_s = 0.0;
    if (k + 1 < samples.size()) {
        period_s = samples[k + 1].t_s - s.t_s;
    } else if (k > 0) {
        period_s = s.t_s - samples[k - 1].t_s;
    }
    if (!(period_s > 0.0)) return noise.gyro_psd_rad2ps * Eigen::Matrix3d::Identity();
    return *s.gyro_cov_rad2ps2 * period_s;
}

void integrate_interval(Preintegrator& pre,
                        std::span<const ImuSample> samples,
                        double t_a_s,
                        double t_b_s,
                        SampleHold hold) {
    if (samples.empty() || !(t_b_s > t_a_s)) return;
    std::size_t k = held_sample(samples, t_a_s, hold);
    double t = t_a_s;
    while (t < t_b_s) {
        double t_end = t_b_s;
        if (k + 1 < samples.size()) t_end = std::min(t_b_s, hold_switch_s(samples, k, hold));
        if (t_end > t) {
            pre.integrate(samples[k].omega_radps,
                          samples[k].accel_mps2,
                          t_end - t,
                          gyro_psd_of(samples, k, pre.noise()));
            t = t_end;
        }
        if (t < t_b_s) ++k;  // reached the switch to k+1 (or skipped a duplicate time stamp)
    }
}

NavState propagate(const NavState& x,
                   std::span<const ImuSample> samples,
                   double t_s,
                   const Eigen::Vector3d& g_w_mps2,
                   const Biases& bias,
                   const NoiseParams& noise,
                   SampleHold hold) {
    Preintegrator pre(bias, noise);
    integrate_interval(pre, samples, x.t_s, t_s, hold);
    NavState out = predict(x, pre.result(), g_w_mps2);
    out.t_s = t_s;  // exact, not t_i + sum of pieces
    return out;
}

}  // namespace tumble::imu
