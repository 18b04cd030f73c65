// Small SO(3) / SE(3) helpers shared by rigsim and the mapper: hat, Exp/Log, quaternion
// integration and interpolation. Rotations act on column vectors: p_world = R_world_body p_body.
// Quaternions are Eigen's (w, x, y, z), Hamilton convention.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace tumble::geometry {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// Skew-symmetric matrix: hat(a) b = a x b.
inline Mat3 hat(const Vec3& a) {
    Mat3 m;
    m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
    return m;
}

inline Vec3 vee(const Mat3& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

// Quaternion of the rotation vector phi (axis * angle [rad]). Taylor terms near zero keep it
// accurate to machine precision for tiny angles (the integrator's per-step increments).
inline Quat exp_quat(const Vec3& phi) {
    const double theta2 = phi.squaredNorm();
    double w = 0.0;
    double s = 0.0;  // sin(theta/2)/theta
    if (theta2 < 1e-12) {
        w = 1.0 - theta2 / 8.0;
        s = 0.5 - theta2 / 48.0;
    } else {
        const double theta = std::sqrt(theta2);
        w = std::cos(0.5 * theta);
        s = std::sin(0.5 * theta) / theta;
    }
    return Quat(w, s * phi.x(), s * phi.y(), s * phi.z());
}

inline Mat3 Exp(const Vec3& phi) { return exp_quat(phi).toRotationMatrix(); }

// Rotation vector of a unit quaternion, angle in [0, pi].
inline Vec3 log_quat(const Quat& q_in) {
    Quat q = q_in;
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // the short way round
    const Vec3 v(q.x(), q.y(), q.z());
    const double sn = v.norm();
    if (sn < 1e-9) return 2.0 * v / q.w();
    const double theta = 2.0 * std::atan2(sn, q.w());
    return theta / sn * v;
}

inline Vec3 Log(const Mat3& R) { return log_quat(Quat(R)); }

// Right Jacobian of SO(3) (Forster et al. 2017, Eq. 8), for preintegration.
inline Mat3 right_jacobian(const Vec3& phi) {
    const double theta = phi.norm();
    const Mat3 W = hat(phi);
    if (theta < 1e-6) return Mat3::Identity() - 0.5 * W + W * W / 6.0;
    const double t2 = theta * theta;
    return Mat3::Identity() - (1.0 - std::cos(theta)) / t2 * W +
           (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

// Spherical interpolation, u in [0, 1], along the shortest arc.
inline Quat slerp(const Quat& a, const Quat& b, double u) {
    Quat bb = b;
    if (a.dot(b) < 0.0) bb.coeffs() = -b.coeffs();
    const Vec3 d = log_quat(a.conjugate() * bb);
    return (a * exp_quat(u * d)).normalized();
}

// Time derivative of q_world_body for body-frame angular velocity omega_b: q' = 1/2 q (0, w).
inline Eigen::Vector4d quat_derivative(const Quat& q, const Vec3& omega_b) {
    const Quat dq = q * Quat(0.0, omega_b.x(), omega_b.y(), omega_b.z());
    return 0.5 * dq.coeffs();  // (x, y, z, w) order, as Eigen stores it
}

// A rigid transform T_a_b: p_a = R p_b + t.
struct Pose {
    Quat q = Quat::Identity();
    Vec3 t = Vec3::Zero();

    Vec3 operator*(const Vec3& p) const { return q * p + t; }
    Pose operator*(const Pose& o) const { return {(q * o.q).normalized(), q * o.t + t}; }
    Pose inverse() const {
        const Quat qi = q.conjugate();
        return {qi, -(qi * t)};
    }
};

// Interpolates poses: slerp on rotation, linear on translation.
inline Pose interpolate(const Pose& a, const Pose& b, double u) {
    return {slerp(a.q, b.q, u), (1.0 - u) * a.t + u * b.t};
}

// SE(3) exponential of xi = (rho, phi) (translation first), with the left Jacobian V.
inline Pose exp_se3(const Eigen::Matrix<double, 6, 1>& xi) {
    const Vec3 rho = xi.head<3>();
    const Vec3 phi = xi.tail<3>();
    const double theta = phi.norm();
    const Mat3 W = hat(phi);
    Mat3 V = Mat3::Identity() + 0.5 * W + W * W / 6.0;
    if (theta > 1e-6) {
        const double t2 = theta * theta;
        V = Mat3::Identity() + (1.0 - std::cos(theta)) / t2 * W +
            (theta - std::sin(theta)) / (t2 * theta) * W * W;
    }
    return {exp_quat(phi), V * rho};
}

inline Eigen::Matrix<double, 6, 1> log_se3(const Pose& T) {
    const Vec3 phi = log_quat(T.q);
    const double theta = phi.norm();
    const Mat3 W = hat(phi);
    Mat3 Vinv = Mat3::Identity() - 0.5 * W + W * W / 12.0;
    if (theta > 1e-6) {
        const double t2 = theta * theta;
        const double c = (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) / t2;
        Vinv = Mat3::Identity() - 0.5 * W + c * W * W;
    }
    Eigen::Matrix<double, 6, 1> xi;
    xi.head<3>() = Vinv * T.t;
    xi.tail<3>() = phi;
    return xi;
}

}  // namespace tumble::geometry
