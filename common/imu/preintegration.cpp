#include "imu/preintegration.hpp"

#include "geometry/so3.hpp"

namespace tumble::imu {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Preintegrator::Preintegrator(const Biases& bias, const NoiseParams& noise) : noise_(noise) {
    pim_.bias = bias;
}

void Preintegrator::reset() {
    const Biases bias = pim_.bias;
    pim_ = Preintegrated{};
    pim_.bias = bias;
}

void Preintegrator::integrate(const Vector3d& omega_radps,
                              const Vector3d& accel_mps2,
                              double dt_s) {
    integrate(omega_radps, accel_mps2, dt_s, noise_.gyro_psd_rad2ps * Matrix3d::Identity());
}

// One step of the midpoint scheme described in the header. Every term uses the values at the
// start of the step, so the covariance and the Jacobians are updated before the means.
void Preintegrator::integrate(const Vector3d& omega_radps,
                              const Vector3d& accel_mps2,
                              double dt_s,
                              const Matrix3d& gyro_psd_rad2ps) {
    if (!(dt_s > 0.0)) return;  // a zero-length piece adds nothing (and Sigma/dt would blow up)
    const double dt = dt_s;
    const double dt2 = dt * dt;
    const Vector3d theta = (omega_radps - pim_.bias.gyro_radps) * dt;
    const Vector3d f = accel_mps2 - pim_.bias.accel_mps2;
    const Matrix3d E = geometry::exp_quat(theta).toRotationMatrix();
    const Matrix3d H = geometry::exp_quat(0.5 * theta).toRotationMatrix();
    const Matrix3d Jr = geometry::right_jacobian(theta);
    const Matrix3d Jr_half = geometry::right_jacobian(0.5 * theta);
    const Matrix3d R_k = pim_.dR.toRotationMatrix();
    const Matrix3d R_m = R_k * H;  // midpoint attitude in frame i
    const Matrix3d Rm_fx = R_m * geometry::hat(f);

    // Covariance: Sigma_{k+1} = A Sigma_k A^T + B Sigma_eta B^T (docs/method.md), Sigma_eta =
    // Sigma/dt.
    Mat9 A = Mat9::Identity();
    A.block<3, 3>(0, 0) = E.transpose();
    A.block<3, 3>(3, 0) = -Rm_fx * H.transpose() * dt;
    A.block<3, 3>(6, 0) = -0.5 * Rm_fx * H.transpose() * dt2;
    A.block<3, 3>(6, 3) = Matrix3d::Identity() * dt;
    Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
    B.block<3, 3>(0, 0) = Jr * dt;
    B.block<3, 3>(3, 0) = -Rm_fx * Jr_half * (0.5 * dt2);  // gyro noise tilts the midpoint
    B.block<3, 3>(6, 0) = -Rm_fx * Jr_half * (0.25 * dt2 * dt);
    B.block<3, 3>(3, 3) = R_m * dt;
    B.block<3, 3>(6, 3) = 0.5 * R_m * dt2;
    Eigen::Matrix<double, 6, 6> S_eta = Eigen::Matrix<double, 6, 6>::Zero();
    S_eta.block<3, 3>(0, 0) = gyro_psd_rad2ps / dt;
    S_eta.block<3, 3>(3, 3) = Matrix3d::Identity() * (noise_.accel_psd_m2ps3 / dt);
    pim_.cov = A * pim_.cov * A.transpose() + B * S_eta * B.transpose();
    pim_.cov.block<3, 3>(6, 6) += Matrix3d::Identity() * (noise_.integration_psd_m2ps * dt);
    pim_.cov = 0.5 * (pim_.cov + pim_.cov.transpose()).eval();

    // Bias Jacobians (docs/method.md recursion, for this scheme).
    const Matrix3d JRm = H.transpose() * pim_.dR_dbg - Jr_half * (0.5 * dt);
    pim_.dp_dba += pim_.dv_dba * dt - 0.5 * R_m * dt2;
    pim_.dp_dbg += pim_.dv_dbg * dt - 0.5 * Rm_fx * JRm * dt2;
    pim_.dv_dba -= R_m * dt;
    pim_.dv_dbg -= Rm_fx * JRm * dt;
    pim_.dR_dbg = E.transpose() * pim_.dR_dbg - Jr * dt;

    // Means.
    const Vector3d dv_step = R_m * f * dt;
    pim_.dp_m += pim_.dv_mps * dt + 0.5 * dv_step * dt;
    pim_.dv_mps += dv_step;
    pim_.dR = (pim_.dR * geometry::exp_quat(theta)).normalized();
    pim_.dt_s += dt;
}

NavState predict(const NavState& x_i, const Preintegrated& pim, const Vector3d& g_w_mps2) {
    const double dt = pim.dt_s;
    NavState x_j;
    x_j.t_s = x_i.t_s + dt;
    x_j.q_w_b = (x_i.q_w_b * pim.dR).normalized();
    x_j.v_w_mps = x_i.v_w_mps + g_w_mps2 * dt + x_i.q_w_b * pim.dv_mps;
    x_j.p_w_m = x_i.p_w_m + x_i.v_w_mps * dt + 0.5 * g_w_mps2 * dt * dt + x_i.q_w_b * pim.dp_m;
    return x_j;
}

CorrectedDelta bias_corrected(const Preintegrated& pim, const Biases& bias) {
    const Vector3d dbg = bias.gyro_radps - pim.bias.gyro_radps;
    const Vector3d dba = bias.accel_mps2 - pim.bias.accel_mps2;
    CorrectedDelta out;
    out.dR = (pim.dR * geometry::exp_quat(pim.dR_dbg * dbg)).normalized();
    out.dv_mps = pim.dv_mps + pim.dv_dbg * dbg + pim.dv_dba * dba;
    out.dp_m = pim.dp_m + pim.dp_dbg * dbg + pim.dp_dba * dba;
    return out;
}

}  // namespace tumble::imu
