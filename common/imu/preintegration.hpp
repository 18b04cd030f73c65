// IMU preintegration on manifold (Forster et al., T-RO 2017; docs/method.md "IMU
// preintegration on manifold"). Eigen only: no Ceres, no I/O. Used by the Data Stretcher
// (host/stretch, paper §4.4 S1/S2), by rigsim tests, and usable by the daemon.
//
// Measurement model (docs/method.md): omega_meas = omega + b_g + eta_g,
//                                accel_meas = R_wb^T (a_w - g_w) + b_a + eta_a.
// Error ordering everywhere: [dphi, dv, dp] (rotation, velocity, position), as docs/method.md.
//
// Integration between samples (documented choice): a sample is held (zero-order hold) over
// its step dt. Within the step the rotation is integrated exactly, Exp((omega - b_g) dt), and
// the specific force is rotated into frame i with the MIDPOINT attitude
// dR_ik Exp(theta/2), theta = (omega - b_g) dt. At 15 rad/s and 100 Hz theta = 0.15 rad, where
// Forster's start-of-step attitude makes a first-order error of theta/2 = 7.5 % of each
// velocity increment; the midpoint leaves theta^2/24 ~ 0.1 %. A_k, B_k and the bias Jacobians
// below are the exact linearisation of this scheme; they reduce to docs/method.md's when
// theta -> 0.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tumble::imu {

using Mat9 = Eigen::Matrix<double, 9, 9>;

// Noise of the IMU as continuous-time densities (what Forster and GTSAM take). Defaults are the
// MTi-30 datasheet (docs/protocols/xbus.md §1.6): gyro 0.03 deg/s/sqrt(Hz) -> N^2 = 2.7416e-7
// rad^2/s; accel 60 ug/sqrt(Hz) -> (60e-6 * 9.80665)^2 = 3.4621e-7 (m/s^2)^2/s. Discrete variances
// at rate f_s are N^2 * f_s (docs/method.md; the paper's 2.74e-5 rad^2/s^2 at 100 Hz).
struct NoiseParams {
    double gyro_psd_rad2ps = 2.7416e-7;
    double accel_psd_m2ps3 = 3.4621e-7;
    // "Integration covariance" (paper §4.4: "assigned a very low value"), added to the position
    // block as psd * dt. Not zero: with one sample per factor, dv and dp come from the same
    // accel noise and the 9x9 covariance would be singular. 1e-12 m^2/s gives 1e-7 m over
    // 10 ms, of the order of the accel-driven 3e-7 m, so the whitening stays well conditioned.
    double integration_psd_m2ps = 1e-12;
};

// Discrete variance of one sample at rate f_s from a continuous density (docs/method.md).
inline double discrete_variance(double psd, double rate_hz) { return psd * rate_hz; }

// Gyro and accel biases, held fixed over a scan (as the authors' prototype did).
struct Biases {
    Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
};

// Navigation state of the IMU body in the world (map) frame at time t_s.
struct NavState {
    double t_s = 0.0;
    Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_w_mps = Eigen::Vector3d::Zero();
};

// Preintegrated measurements between t_i and t_j = t_i + dt_s, linearised at bias `bias`.
struct Preintegrated {
    double dt_s = 0.0;
    Eigen::Quaterniond dR = Eigen::Quaterniond::Identity();  // R_i^T R_j
    Eigen::Vector3d dv_mps = Eigen::Vector3d::Zero();        // R_i^T (v_j - v_i - g dt)
    Eigen::Vector3d dp_m = Eigen::Vector3d::Zero();  // R_i^T (p_j - p_i - v_i dt - g dt^2/2)
    Mat9 cov = Mat9::Zero();                         // of [dphi, dv, dp]
    // Bias Jacobians (dR(b + db) ~= dR Exp(dR_dbg db_g), dv(b + db) ~= dv + dv_dbg db_g + ...).
    Eigen::Matrix3d dR_dbg = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dv_dbg = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dv_dba = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dp_dbg = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dp_dba = Eigen::Matrix3d::Zero();
    Biases bias;  // linearisation point b-bar
};

class Preintegrator {
  public:
    explicit Preintegrator(const Biases& bias = {}, const NoiseParams& noise = {});

    // Restarts at the identity (Sigma_i = 0), keeping bias and noise.
    void reset();

    // One held sample over dt_s, with the gyro density of THIS sample (3x3, rad^2/s): SAAVE
    // gives an inflated covariance while the gyro saturates (paper §4.4).
    void integrate(const Eigen::Vector3d& omega_radps,
                   const Eigen::Vector3d& accel_mps2,
                   double dt_s,
                   const Eigen::Matrix3d& gyro_psd_rad2ps);
    // Same, with the datasheet gyro density of NoiseParams.
    void integrate(const Eigen::Vector3d& omega_radps,
                   const Eigen::Vector3d& accel_mps2,
                   double dt_s);

    const Preintegrated& result() const { return pim_; }
    const NoiseParams& noise() const { return noise_; }

  private:
    Preintegrated pim_;
    NoiseParams noise_;
};

// State at j from the state at i (docs/method.md relations, solved for j). t_s advances by dt.
NavState predict(const NavState& x_i, const Preintegrated& pim, const Eigen::Vector3d& g_w_mps2);

// Preintegrated terms re-evaluated at bias b = b-bar + db to first order (docs/method.md
// residuals).
struct CorrectedDelta {
    Eigen::Quaterniond dR;
    Eigen::Vector3d dv_mps;
    Eigen::Vector3d dp_m;
};
CorrectedDelta bias_corrected(const Preintegrated& pim, const Biases& bias);

}  // namespace tumble::imu
