// IMU preintegration (common/imu): closed-form motions, Monte-Carlo covariance, bias Jacobians.
#include "imu/preintegration.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "geometry/so3.hpp"
#include "imu/samples.hpp"

namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using tumble::imu::Biases;
using tumble::imu::ImuSample;
using tumble::imu::Mat9;
using tumble::imu::NavState;
using tumble::imu::NoiseParams;
using tumble::imu::Preintegrated;
using tumble::imu::Preintegrator;
namespace geo = tumble::geometry;

const Vector3d kGravity(0.0, 0.0, -9.80665);

double rot_dist(const Quaterniond& a, const Quaterniond& b) {
    return geo::log_quat(a.conjugate() * b).norm();
}

Quaterniond some_rotation() {
    return (Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()) *
            Eigen::AngleAxisd(-0.4, Vector3d::UnitX()));
}

TEST(Preintegration, ConstantRateGivesExpOfRateTimesTime) {
    const Vector3d omega(0.3, -1.2, 2.0);
    Preintegrator pre;
    for (int k = 0; k < 100; ++k) pre.integrate(omega, Vector3d::Zero(), 0.01);
    const Preintegrated& r = pre.result();
    EXPECT_NEAR(r.dt_s, 1.0, 1e-12);
    // Exp(w dt)^100 = Exp(100 w dt) exactly (commuting factors); 100 products of unit
    // quaternions accumulate ~100 eps of rounding: 1e-12 rad is generous.
    EXPECT_LT(rot_dist(r.dR, geo::exp_quat(omega * 1.0)), 1e-12);
}

TEST(Preintegration, ConstantWorldAccelerationMatchesClosedForm) {
    const Quaterniond q0 = some_rotation();
    const Vector3d a_w(1.0, -2.0, 0.5);
    const Vector3d f_b = q0.conjugate() * (a_w - kGravity);  // what the accelerometer senses
    const Biases bias{Vector3d(0.01, -0.02, 0.03), Vector3d(0.1, 0.2, -0.1)};
    Preintegrator pre(bias);
    const double dt = 0.005;
    for (int k = 0; k < 100; ++k) pre.integrate(bias.gyro_radps, f_b + bias.accel_mps2, dt);
    const double T = 0.5;
    const Preintegrated& r = pre.result();
    // With no rotation the held scheme is exact: only rounding (~1e-15 relative) remains.
    EXPECT_LT((r.dv_mps - f_b * T).norm(), 1e-12);
    EXPECT_LT((r.dp_m - 0.5 * f_b * T * T).norm(), 1e-12);
    EXPECT_LT(rot_dist(r.dR, Quaterniond::Identity()), 1e-15);

    NavState x0;
    x0.t_s = 12.0;
    x0.q_w_b = q0;
    x0.p_w_m = Vector3d(3, 4, 5);
    x0.v_w_mps = Vector3d(-1, 0.5, 2);
    const NavState x1 = tumble::imu::predict(x0, r, kGravity);
    EXPECT_NEAR(x1.t_s, 12.5, 1e-12);
    EXPECT_LT((x1.v_w_mps - (x0.v_w_mps + a_w * T)).norm(), 1e-12);
    EXPECT_LT((x1.p_w_m - (x0.p_w_m + x0.v_w_mps * T + 0.5 * a_w * T * T)).norm(), 1e-12);
}

// Circular motion of radius r at rate Omega about world z, the body tilted by a constant R_c:
// R(t) = Rz(Omega t) R_c, p(t) = r (cos, sin, 0). Body rate and specific force are constant:
// omega_b = R_c^T (0, 0, Omega), f_b = R_c^T ((-Omega^2 r, 0, 0) - g).
struct Circle {
    double r_m = 1.5;
    double Omega = 3.0;
    Quaterniond R_c = some_rotation();
    Quaterniond R(double t) const { return Eigen::AngleAxisd(Omega * t, Vector3d::UnitZ()) * R_c; }
    Vector3d p(double t) const {
        return r_m * Vector3d(std::cos(Omega * t), std::sin(Omega * t), 0);
    }
    Vector3d v(double t) const {
        return r_m * Omega * Vector3d(-std::sin(Omega * t), std::cos(Omega * t), 0);
    }
    Vector3d omega_b() const { return R_c.conjugate() * Vector3d(0, 0, Omega); }
    Vector3d f_b() const {
        return R_c.conjugate() * (Vector3d(-Omega * Omega * r_m, 0, 0) - kGravity);
    }
    NavState state(double t) const { return {t, R(t), p(t), v(t)}; }
};

double circle_position_error(const Circle& c, double T, int steps) {
    Preintegrator pre;
    for (int k = 0; k < steps; ++k) pre.integrate(c.omega_b(), c.f_b(), T / steps);
    const NavState x = tumble::imu::predict(c.state(0.0), pre.result(), kGravity);
    EXPECT_LT(rot_dist(x.q_w_b, c.R(T)), 1e-12);  // rotation is exact for a constant rate
    return (x.p_w_m - c.p(T)).norm();
}

TEST(Preintegration, CircularMotionConvergesAtSecondOrder) {
    const Circle c;
    const double T = 1.0;  // 3 rad of turn
    const double e100 = circle_position_error(c, T, 100);
    const double e200 = circle_position_error(c, T, 200);
    // Midpoint attitude: the local error is theta^2/24 of each increment, so halving dt divides
    // the global error by 4 (a start-of-step scheme would only halve it).
    EXPECT_GT(e100 / e200, 3.6);
    EXPECT_LT(e100 / e200, 4.4);
    // Bound at 100 Hz: |f| T^2 (Omega dt)^2 / 24 with |f| ~ 17 m/s^2 -> ~6e-4 m; the error is
    // far below it since the per-step errors rotate and partly cancel.
    EXPECT_LT(e100, 6e-4);
    EXPECT_GT(e100, 0.0);
}

// Monte-Carlo: 2000 noisy realisations of a varying motion (one sample with a full 3x3
// SAAVE-like covariance) against the propagated Sigma.
TEST(Preintegration, CovarianceMatchesMonteCarlo) {
    NoiseParams noise;
    noise.integration_psd_m2ps = 0.0;  // not simulated below
    noise.gyro_psd_rad2ps *= 1e4;      // larger noise so the cross terms are well above rounding
    noise.accel_psd_m2ps3 *= 1e4;
    const double dt = 0.01;
    const std::size_t steps = 20;
    std::vector<Vector3d> w(steps), f(steps);
    std::vector<Matrix3d> psd(steps, noise.gyro_psd_rad2ps * Matrix3d::Identity());
    for (std::size_t k = 0; k < steps; ++k) {
        const double t = static_cast<double>(k) * dt;
        w[k] = Vector3d(4.0 * std::sin(3 * t), 2.0 + t, -3.0 * std::cos(5 * t));
        f[k] = Vector3d(5.0 * std::cos(4 * t), 9.0, 2.0 * t);
    }
    Matrix3d saave_cov;
    saave_cov << 3.65, 0.5, 0.0, 0.5, 1.0, 0.2, 0.0, 0.2, 0.3;  // rad^2/s^2 (paper Table 3 scale)
    psd[7] = saave_cov * dt;

    Preintegrator truth(Biases{}, noise);
    for (std::size_t k = 0; k < steps; ++k) truth.integrate(w[k], f[k], dt, psd[k]);
    const Preintegrated& ref = truth.result();

    std::mt19937_64 rng(20240613);
    std::normal_distribution<double> n01;
    auto draw = [&](const Matrix3d& cov) {
        const Matrix3d L = cov.llt().matrixL();
        return Vector3d(L * Vector3d(n01(rng), n01(rng), n01(rng)));
    };
    const int N = 2000;
    Mat9 C = Mat9::Zero();
    for (int n = 0; n < N; ++n) {
        Preintegrator pre(Biases{}, noise);
        for (std::size_t k = 0; k < steps; ++k) {
            const Vector3d eg = draw(psd[k] / dt);  // discrete Sigma_d = Sigma / dt (method.md)
            const Vector3d ea = draw(noise.accel_psd_m2ps3 / dt * Matrix3d::Identity());
            pre.integrate(w[k] + eg, f[k] + ea, dt, psd[k]);
        }
        const Preintegrated& r = pre.result();
        Eigen::Matrix<double, 9, 1> e;
        e << geo::log_quat(ref.dR.conjugate() * r.dR), r.dv_mps - ref.dv_mps, r.dp_m - ref.dp_m;
        C += e * e.transpose();
    }
    C /= N;
    // Standard error of a sample covariance entry: sqrt((S_ii S_jj + S_ij^2) / N). 4.5 of them
    // bounds all 45 distinct entries at once with ~1e-4 false-alarm rate (fixed seed anyway).
    for (int i = 0; i < 9; ++i) {
        for (int j = 0; j < 9; ++j) {
            const double se =
                std::sqrt((ref.cov(i, i) * ref.cov(j, j) + ref.cov(i, j) * ref.cov(i, j)) / N);
            EXPECT_NEAR(C(i, j), ref.cov(i, j), 4.5 * se) << "entry " << i << "," << j;
        }
    }
}

TEST(Preintegration, BiasJacobiansMatchCentralDifferences) {
    const double dt = 0.01;
    const int steps = 30;
    const Biases b0{Vector3d(0.02, -0.01, 0.03), Vector3d(0.1, -0.2, 0.05)};
    auto run = [&](const Biases& b) {
        Preintegrator pre(b);
        for (int k = 0; k < steps; ++k) {
            const double t = k * dt;
            pre.integrate(Vector3d(5.0 * std::sin(2 * t), 3.0, -4.0 + 10 * t),
                          Vector3d(3.0, 9.0 * std::cos(t), 20.0 * t),
                          dt);
        }
        return pre.result();
    };
    const Preintegrated ref = run(b0);
    const double h = 1e-6;
    for (int i = 0; i < 6; ++i) {
        Biases bp = b0;
        Biases bm = b0;
        (i < 3 ? bp.gyro_radps[i] : bp.accel_mps2[i - 3]) += h;
        (i < 3 ? bm.gyro_radps[i] : bm.accel_mps2[i - 3]) -= h;
        const Preintegrated p = run(bp);
        const Preintegrated m = run(bm);
        const Vector3d dR_col = geo::log_quat(m.dR.conjugate() * p.dR) / (2 * h);
        const Vector3d dv_col = (p.dv_mps - m.dv_mps) / (2 * h);
        const Vector3d dp_col = (p.dp_m - m.dp_m) / (2 * h);
        const Vector3d dR_an = i < 3 ? Vector3d(ref.dR_dbg.col(i)) : Vector3d::Zero();
        const Vector3d dv_an = i < 3 ? ref.dv_dbg.col(i) : ref.dv_dba.col(i - 3);
        const Vector3d dp_an = i < 3 ? ref.dp_dbg.col(i) : ref.dp_dba.col(i - 3);
        // The Jacobians are the exact derivatives of the discrete scheme, so only the
        // difference's truncation (h^2 ~ 1e-12) and rounding (eps/h ~ 1e-10, times the
        // magnitudes ~1) remain: 1e-7 absolute leaves a wide margin.
        EXPECT_LT((dR_col - dR_an).norm(), 1e-7) << "bias component " << i;
        EXPECT_LT((dv_col - dv_an).norm(), 1e-7) << "bias component " << i;
        EXPECT_LT((dp_col - dp_an).norm(), 1e-7) << "bias component " << i;
    }
    // First-order correction reproduces a re-integration at a nearby bias.
    Biases b1 = b0;
    b1.gyro_radps += Vector3d(1e-3, -2e-3, 1e-3);
    b1.accel_mps2 += Vector3d(-0.01, 0.02, 0.01);
    const auto corr = tumble::imu::bias_corrected(ref, b1);
    const Preintegrated again = run(b1);
    // Second-order remainder ~ |db_g|^2 * T^2 * |f| ~ 1e-5 * 0.09 * 20: 1e-4 bounds it.
    EXPECT_LT((corr.dv_mps - again.dv_mps).norm(), 1e-4);
    EXPECT_LT(rot_dist(corr.dR, again.dR), 1e-6);
}

TEST(Samples, IntervalsComposeAndCutAtSampleTimes) {
    std::vector<ImuSample> s;
    for (int k = 0; k < 30; ++k) {
        ImuSample x;
        x.t_s = 100.0 + 0.01 * k;
        x.omega_radps = Vector3d(std::sin(k), 2.0, -1.0 + 0.1 * k);
        x.accel_mps2 = Vector3d(1.0, std::cos(k), 9.8);
        s.push_back(x);
    }
    EXPECT_EQ(tumble::imu::held_sample(s, 99.0), 0u);
    EXPECT_EQ(tumble::imu::held_sample(s, 100.0), 0u);
    EXPECT_EQ(tumble::imu::held_sample(s, 100.0149), 1u);
    EXPECT_EQ(tumble::imu::held_sample(s, 100.02), 2u);
    EXPECT_EQ(tumble::imu::held_sample(s, 200.0), 29u);

    NavState x0{100.0037, some_rotation(), Vector3d(1, 2, 3), Vector3d(0.5, -1, 0.2)};
    const Biases b{};
    const NavState direct = tumble::imu::propagate(x0, s, 100.2213, kGravity, b);
    const NavState mid = tumble::imu::propagate(x0, s, s[10].t_s, kGravity, b);
    const NavState chained = tumble::imu::propagate(mid, s, 100.2213, kGravity, b);
    EXPECT_EQ(direct.t_s, 100.2213);  // time is set, not summed
    // Cut at a sample time, the pieces are the same: equal to rounding.
    EXPECT_LT(rot_dist(direct.q_w_b, chained.q_w_b), 1e-12);
    EXPECT_LT((direct.p_w_m - chained.p_w_m).norm(), 1e-12);
    EXPECT_LT((direct.v_w_mps - chained.v_w_mps).norm(), 1e-12);
    // Cut inside a held piece, the midpoint attitude of the two halves differs from the whole's
    // by the scheme's local error, theta^2/24 |f| dt ~ (0.03)^2/24 * 10 * 0.01 ~ 4e-6.
    const NavState mid2 = tumble::imu::propagate(x0, s, 100.1001, kGravity, b);
    const NavState chained2 = tumble::imu::propagate(mid2, s, 100.2213, kGravity, b);
    EXPECT_LT(rot_dist(direct.q_w_b, chained2.q_w_b), 1e-12);  // rotation exact either way
    EXPECT_LT((direct.v_w_mps - chained2.v_w_mps).norm(), 1e-5);
    EXPECT_LT((direct.p_w_m - chained2.p_w_m).norm(), 1e-5);

    // One piece by hand: [100.0037, 100.01) holds sample 0, [100.01, 100.0150) sample 1.
    Preintegrator a;
    tumble::imu::integrate_interval(a, s, 100.0037, 100.015);
    Preintegrator hand;
    hand.integrate(s[0].omega_radps, s[0].accel_mps2, 100.01 - 100.0037);
    hand.integrate(s[1].omega_radps, s[1].accel_mps2, 100.015 - 100.01);
    EXPECT_LT((a.result().dp_m - hand.result().dp_m).norm(), 1e-15);
    EXPECT_LT((a.result().cov - hand.result().cov).norm(), 1e-20);
}

TEST(Samples, DiscreteSaaveCovarianceBecomesDensity) {
    std::vector<ImuSample> s(3);
    s[0].t_s = 0.0;
    s[1].t_s = 0.01;
    s[2].t_s = 0.02;
    s[1].gyro_cov_rad2ps2 = 3.65 * Matrix3d::Identity();
    const NoiseParams noise;
    // Datasheet: N^2 = 2.7416e-7 rad^2/s, i.e. 2.74e-5 rad^2/s^2 at 100 Hz (docs/method.md).
    EXPECT_NEAR(tumble::imu::discrete_variance(noise.gyro_psd_rad2ps, 100.0), 2.7416e-5, 1e-9);
    EXPECT_NEAR(tumble::imu::gyro_psd_of(s, 0, noise)(0, 0), 2.7416e-7, 1e-15);
    EXPECT_NEAR(tumble::imu::gyro_psd_of(s, 1, noise)(1, 1), 3.65 * 0.01, 1e-12);
    // The MTi-30 accel: 60 ug/sqrt(Hz) -> 3.4621e-5 (m/s^2)^2 at 100 Hz (the prototype's value).
    EXPECT_NEAR(tumble::imu::discrete_variance(noise.accel_psd_m2ps3, 100.0), 3.4645e-5, 3e-8);
}

}  // namespace
