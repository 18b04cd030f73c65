// Minimal SO(3) helpers private to the IMU code (tumble::imu::detail), kept here so the
// preintegration does not depend on a geometry module that is still being written.
// Rotations act on column vectors (v_world = R_world_body v_body); Eigen quaternions,
// Hamilton convention.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace tumble::imu::detail {

// hat(a) b = a x b.
inline Eigen::Matrix3d hat(const Eigen::Vector3d& a) {
    Eigen::Matrix3d m;
    m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
    return m;
}

// Quaternion of the rotation vector phi [rad]; Taylor terms keep tiny steps exact.
inline Eigen::Quaterniond exp_quat(const Eigen::Vector3d& phi) {
    const double theta2 = phi.squaredNorm();
    double w = 0.0;
    double s = 0.0;  // sin(theta/2) / theta
    if (theta2 < 1e-12) {
        w = 1.0 - theta2 / 8.0;
        s = 0.5 - theta2 / 48.0;
    } else {
        const double theta = std::sqrt(theta2);
        w = std::cos(0.5 * theta);
        s = std::sin(0.5 * theta) / theta;
    }
    return {w, s * phi.x(), s * phi.y(), s * phi.z()};
}

// Rotation vector of a unit quaternion, angle in [0, pi] (the short way round).
inline Eigen::Vector3d log_quat(const Eigen::Quaterniond& q_in) {
    Eigen::Quaterniond q = q_in;
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d v(q.x(), q.y(), q.z());
    const double sn = v.norm();
    if (sn < 1e-9) return 2.0 * v / q.w();
    return 2.0 * std::atan2(sn, q.w()) / sn * v;
}

// Right Jacobian of SO(3) (Forster et al. 2017, Eq. 8).
inline Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi) {
    const double theta = phi.norm();
    const Eigen::Matrix3d W = hat(phi);
    if (theta < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
    const double t2 = theta * theta;
    return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / t2 * W +
           (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

// Spherical interpolation, u in [0, 1], along the shortest arc.
inline Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b,
                                double u) {
    Eigen::Quaterniond bb = b;
    if (a.dot(b) < 0.0) bb.coeffs() = -b.coeffs();
    return (a * exp_quat(u * log_quat(a.conjugate() * bb))).normalized();
}

}  // namespace tumble::imu::detail
