// The Ceres factors of the Data Stretcher (paper §4.4, Fig. 6), autodiff. Parameter blocks per
// node: q_w_b (4, Eigen order x y z w, on ceres::EigenQuaternionManifold, whose tangent is a
// LEFT (world-frame) rotation vector), p_w_m (3), v_w_mps (3). Biases are constants of the
// factors (held fixed per scan, as the prototype did), so no bias blocks.
#pragma once

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "imu/preintegration.hpp"

namespace tumble::stretch {

// Rotation vector of a (unit) quaternion, templated for Jets. Ceres' conversion takes the
// short way round and has an exact derivative at the identity.
template <typename T>
Eigen::Matrix<T, 3, 1> quat_log(const Eigen::Quaternion<T>& q) {
    const T wxyz[4] = {q.w(), q.x(), q.y(), q.z()};
    Eigen::Matrix<T, 3, 1> aa;
    ceres::QuaternionToAngleAxis(wxyz, aa.data());
    return aa;
}

// S with S^T S = cov^-1 (S = L^-1, cov = L L^T), so |S r|^2 = r^T cov^-1 r.
Eigen::Matrix<double, 9, 9> sqrt_information(const imu::Mat9& cov);

// (I) IMU factor between consecutive nodes i, j (docs/method.md residuals, bias correction zero
// since the biases are the linearisation point): r = S [r_dR; r_dv; r_dp].
struct ImuFactor {
    ImuFactor(const imu::Preintegrated& pim, const Eigen::Vector3d& g_w_mps2);

    template <typename T>
    bool operator()(const T* q_i_,
                    const T* p_i_,
                    const T* v_i_,
                    const T* q_j_,
                    const T* p_j_,
                    const T* v_j_,
                    T* r_) const {
        using V3 = Eigen::Matrix<T, 3, 1>;
        const Eigen::Map<const Eigen::Quaternion<T>> q_i(q_i_), q_j(q_j_);
        const Eigen::Map<const V3> p_i(p_i_), v_i(v_i_), p_j(p_j_), v_j(v_j_);
        const V3 g = g_.cast<T>();
        const T dt(dt_);
        Eigen::Matrix<T, 9, 1> r;
        const Eigen::Quaternion<T> q_ij = q_i.conjugate() * q_j;
        r.template segment<3>(0) = quat_log(Eigen::Quaternion<T>(dR_.conjugate().cast<T>() * q_ij));
        r.template segment<3>(3) = q_i.conjugate() * V3(v_j - v_i - g * dt) - dv_.cast<T>();
        r.template segment<3>(6) =
            q_i.conjugate() * V3(p_j - p_i - v_i * dt - T(0.5) * g * dt * dt) - dp_.cast<T>();
        Eigen::Map<Eigen::Matrix<T, 9, 1>> out(r_);
        out = sqrt_info_.cast<T>() * r;
        return true;
    }

    static ceres::CostFunction* create(const imu::Preintegrated& pim,
                                       const Eigen::Vector3d& g_w_mps2);

    Eigen::Quaterniond dR_;
    Eigen::Vector3d dv_;
    Eigen::Vector3d dp_;
    double dt_;
    Eigen::Vector3d g_;
    Eigen::Matrix<double, 9, 9> sqrt_info_;
};

// Prior on the first velocity from the previous scan's last velocity (the authors' prototype,
// `linearVelocityNoise`): r = (v_0 - v_prev) / sigma.
struct VelocityPrior {
    VelocityPrior(const Eigen::Vector3d& v_prev_w_mps, double sigma_mps)
        : v_prev_(v_prev_w_mps), inv_sigma_(1.0 / sigma_mps) {}

    template <typename T>
    bool operator()(const T* v_, T* r_) const {
        using V3 = Eigen::Matrix<T, 3, 1>;
        Eigen::Map<V3> r(r_);
        r = (Eigen::Map<const V3>(v_) - v_prev_.cast<T>()) * T(inv_sigma_);
        return true;
    }

    static ceres::CostFunction* create(const Eigen::Vector3d& v_prev_w_mps, double sigma_mps);

    Eigen::Vector3d v_prev_;
    double inv_sigma_;
};

// The relative pose T_0^-1 T_N the stretching factor asks for. Owned by the caller and read at
// every evaluation, so a new ICP iteration changes it without rebuilding the problem.
struct RelativePoseTarget {
    Eigen::Quaterniond q_0_N = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_0_N = Eigen::Vector3d::Zero();  // in the first node's frame
};

// (S) stretching factor between the first and the last node (paper §4.4):
// r = [Log(q_0N^T q_0^T q_N); R_0^T (p_N - p_0) - p_0N] / sigma, sigma the same in m and rad.
struct StretchFactor {
    StretchFactor(const RelativePoseTarget* target, double sigma)
        : target_(target), inv_sigma_(1.0 / sigma) {}

    template <typename T>
    bool operator()(const T* q_0_, const T* p_0_, const T* q_n_, const T* p_n_, T* r_) const {
        using V3 = Eigen::Matrix<T, 3, 1>;
        const Eigen::Map<const Eigen::Quaternion<T>> q_0(q_0_), q_n(q_n_);
        const Eigen::Map<const V3> p_0(p_0_), p_n(p_n_);
        Eigen::Map<Eigen::Matrix<T, 6, 1>> r(r_);
        const Eigen::Quaternion<T> q_err =
            target_->q_0_N.conjugate().cast<T>() * (q_0.conjugate() * q_n);
        r.template head<3>() = quat_log(q_err) * T(inv_sigma_);
        r.template tail<3>() =
            (q_0.conjugate() * V3(p_n - p_0) - target_->p_0_N.cast<T>()) * T(inv_sigma_);
        return true;
    }

    static ceres::CostFunction* create(const RelativePoseTarget* target, double sigma);

    const RelativePoseTarget* target_;
    double inv_sigma_;
};

}  // namespace tumble::stretch
