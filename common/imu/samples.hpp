// IMU samples on a time line and their zero-order-hold integration over arbitrary intervals
// (scan boundaries fall between samples). Which span a sample is held over is SampleHold.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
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

// The span of time a sample stands for.
//   kForward: sample k is held over [t_k, t_{k+1}): a stamp at the start of what it measures.
//   kCentred: over [(t_{k-1} + t_k)/2, (t_k + t_{k+1})/2): the stamp marks the centre of the
//             device's averaging window, as rigsim's MTi-30 and VN-100 do (docs/rigsim.md,
//             "the device time marks the centre of the averaging window"). Holding such a
//             sample forward lags the integration by half a period (5 ms at 100 Hz): 1 degree
//             over a scan in which the rate grows by 3.5 rad/s (docs/stretch.md).
// Before the first sample the first is held backwards, after the last the last forwards.
enum class SampleHold : std::uint8_t { kForward, kCentred };

// Index of the sample held at t. kForward: the last with t_k <= t; kCentred: the nearest
// (the later one at a midpoint). 0 when t precedes every sample. Samples sorted; empty -> 0.
std::size_t held_sample(std::span<const ImuSample> samples,
                        double t_s,
                        SampleHold hold = SampleHold::kForward);

// Continuous gyro density of sample k [rad^2/s]: its discrete covariance times its own sample
// period (docs/method.md: sigma^2 = N^2 f_s), so a sample split across two factors keeps its total
// variance. The period is t_{k+1} - t_k (the previous spacing for the last sample).
Eigen::Matrix3d gyro_psd_of(std::span<const ImuSample> samples,
                            std::size_t k,
                            const NoiseParams& noise);

// Appends [t_a, t_b] to `pre`, one integrate() call per held piece, cut where the held sample
// changes (sample times for kForward, midpoints between samples for kCentred).
void integrate_interval(Preintegrator& pre,
                        std::span<const ImuSample> samples,
                        double t_a_s,
                        double t_b_s,
                        SampleHold hold = SampleHold::kForward);

// State at t_s (>= x.t_s) from x by preintegrating the held samples (S1 of paper §4.4, and
// the predicted state at any time inside an interval, e.g. for deskewing a point).
NavState propagate(const NavState& x,
                   std::span<const ImuSample> samples,
                   double t_s,
                   const Eigen::Vector3d& g_w_mps2,
                   const Biases& bias,
                   const NoiseParams& noise = {},
                   SampleHold hold = SampleHold::kForward);

}  // namespace tumble::imu
