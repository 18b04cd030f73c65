// IMU samples on a time line and their zero-order-hold integration over arbitrary intervals
// (scan boundaries fall between samples). The sample k is held over [t_k, t_{k+1}).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <span>

#include "imu/preintegration.hpp"

namespace tumble::imu {

struct ImuSample {
    double t_s = 0.0;
    Eigen::Vector3d omega_radps = Eigen::Vector3d::Zero();  // gyro reading or SAAVE estimate
    Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();   // specific force
    // Discrete covariance of this sample's rate [rad^2/s^2] as SAAVE outputs it (paper §4.4:
    // "the gyroscope covariances ... are the covariances outputted by SAAVE"). Empty: the
    // datasheet density of NoiseParams.
    std::optional<Eigen::Matrix3d> gyro_cov_rad2ps2;
};

// Index of the sample held at t: the last with t_k <= t; 0 when t precedes every sample (the
// first sample is then held backwards). Samples must be sorted by time; empty span -> 0.
std::size_t held_sample(std::span<const ImuSample> samples, double t_s);

// Continuous gyro density of sample k [rad^2/s]: its discrete covariance times its own sample
// period (method.md: sigma^2 = N^2 f_s), so a sample split across two factors keeps its total
// variance. The period is t_{k+1} - t_k (the previous spacing for the last sample).
Eigen::Matrix3d gyro_psd_of(std::span<const ImuSample> samples,
                            std::size_t k,
                            const NoiseParams& noise);

// Appends [t_a, t_b] to `pre`, one integrate() call per held piece, cut at sample times.
void integrate_interval(Preintegrator& pre,
                        std::span<const ImuSample> samples,
                        double t_a_s,
                        double t_b_s);

// State at t_s (>= x.t_s) from x by preintegrating the held samples (S1 of paper §4.4, and
// the predicted state at any time inside an interval, e.g. for deskewing a point).
NavState propagate(const NavState& x,
                   std::span<const ImuSample> samples,
                   double t_s,
                   const Eigen::Vector3d& g_w_mps2,
                   const Biases& bias,
                   const NoiseParams& noise = {});

}  // namespace tumble::imu
