// SAAVE's lever arm from the data (common/saave/lever_arm.hpp): t and the accelerometer bias
// recovered from a torque-free tumble to the filter's own covariance (Monte Carlo over seeds),
// the unobservable axis of a steady spin left at the prior, contact forces rejected by the
// block's own fit, and the discrepancy test against the calibration.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "../support/torque_free.hpp"
#include "saave/lever_arm.hpp"

namespace tumble::saave {
namespace {

const Eigen::Vector3d kTrueLeverArm_m(-0.022, -0.085, 0.055);  // the prototype's rig
const Eigen::Vector3d kTrueBias_mps2(0.03, -0.02, 0.05);
constexpr double kRate_hz = 100.0;
constexpr double kSigmaAccel = 5.9e-3, kSigmaGyro = 5.2e-3;  // MTi-30 at 100 Hz

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

struct TrueSample {
    double t_s;
    Eigen::Vector3d w, w_dot;
};

// Torque-free rigid body (test/support/torque_free.hpp, RK4 at 1 kHz), principal axes = IMU
// axes. Inertia of an unbalanced cage: ω wanders, so M = [ω̇]× + [ω]×² varies and every
// component of t is observable.
std::vector<TrueSample> tumble(const Eigen::Vector3d& w0,
                               double duration_s,
                               const Eigen::Vector3d& inertia = {0.05, 0.07, 0.09}) {
    const auto n = static_cast<std::size_t>(std::lround(duration_s * kRate_hz)) + 1;
    std::vector<TrueSample> out;
    for (const test::RigidBodyRate& r : test::torque_free_rates(w0, inertia, n, kRate_hz, 10))
        out.push_back({r.t_s, r.omega_radps, r.omega_dot_radps2});
    return out;
}

// The IMU's reading: ã = ω̇×t + ω×(ω×t) + b + noise, plus `contact(t)` where given.
template <typename Contact>
std::vector<LeverArmSample> read(const std::vector<TrueSample>& truth,
                                 std::mt19937& rng,
                                 Contact contact) {
    std::normal_distribution<double> na(0.0, kSigmaAccel), ng(0.0, kSigmaGyro);
    std::vector<LeverArmSample> out;
    for (const TrueSample& s : truth) {
        const Eigen::Vector3d a = s.w_dot.cross(kTrueLeverArm_m) +
                                  s.w.cross(s.w.cross(kTrueLeverArm_m)) + kTrueBias_mps2 +
                                  contact(s) + Eigen::Vector3d(na(rng), na(rng), na(rng));
        const Eigen::Vector3d g = s.w + Eigen::Vector3d(ng(rng), ng(rng), ng(rng));
        out.push_back({s.t_s, arr(g), arr(a), false, false});
    }
    return out;
}
std::vector<LeverArmSample> read(const std::vector<TrueSample>& truth, std::mt19937& rng) {
    return read(truth, rng, [](const TrueSample&) { return Eigen::Vector3d::Zero(); });
}

LeverArmParams noise_only() {
    LeverArmParams p;
    p.unmodelled_sigma_mps2 = 0.0;  // the synthetic reading has nothing but white noise
    return p;
}

LeverArmFilter run(const std::vector<LeverArmSample>& samples,
                   const LeverArmParams& p,
                   const Eigen::Vector3d& prior) {
    LeverArmFilter f(p, prior);
    for (const LeverArmSample& s : samples) f.push(s);
    return f;
}

TEST(SaaveLeverArm, MapIsTheSpecificForceOfRotationAboutTheCom) {
    const Eigen::Vector3d w(3.0, -7.0, 2.0), wd(40.0, 5.0, -12.0), t(0.1, -0.02, 0.04);
    const Eigen::Vector3d expect = wd.cross(t) + w.cross(w.cross(t));
    EXPECT_LT((rotation_specific_force_map(w, wd) * t - expect).norm(), 1e-12);
}

// Monte Carlo over 40 seeds of a 3 s tumble from a prior 1 cm off on every axis: the error of
// t matches the filter's covariance (NEES of the 3-vector ≈ 3), and the error is sub-millimetre.
TEST(SaaveLeverArm, RecoversTheLeverArmToItsPredictedCovariance) {
    const auto truth = tumble({6.0, 3.0, 8.0}, 3.0);
    const Eigen::Vector3d prior = kTrueLeverArm_m + Eigen::Vector3d(0.01, -0.01, 0.01);
    double nees = 0.0, nees_bias = 0.0, worst_mm = 0.0;
    const int seeds = 40;
    for (int seed = 0; seed < seeds; ++seed) {
        std::mt19937 rng(static_cast<unsigned>(seed));
        const LeverArmFilter f = run(read(truth, rng), noise_only(), prior);
        const LeverArmState s = f.state();
        const Eigen::Vector3d e = s.lever_arm_m - kTrueLeverArm_m;
        nees += e.dot(s.lever_arm_cov_m2.ldlt().solve(e));
        const Eigen::Vector3d eb = s.bias_mps2 - kTrueBias_mps2;
        nees_bias += eb.dot(s.bias_cov_m2ps4.ldlt().solve(eb));
        worst_mm = std::max(worst_mm, 1e3 * e.norm());
        EXPECT_GT(f.counters().blocks_fused, 20u);
    }
    nees /= seeds;
    nees_bias /= seeds;
    // The mean of 40 χ²(3) draws is 3 ± 0.39 (1σ) for an exact covariance. The filter's is
    // within a factor of 2 of it, not exact: the central difference's noise neither fully
    // telescopes over a block nor is white (lever_arm.cpp, white_variance).
    EXPECT_GT(nees, 1.5);
    EXPECT_LT(nees, 6.0);
    EXPECT_GT(nees_bias, 1.5);
    EXPECT_LT(nees_bias, 6.0);
    std::printf("lever arm NEES %.2f, bias NEES %.2f (3 for an exact covariance), worst %.3f mm\n",
                nees,
                nees_bias,
                worst_mm);
    EXPECT_LT(worst_mm, 1.0);
}

// A steady spin about the z principal axis: ω constant, M = [ω]×², so t_z gives no specific
// force at all (the component SAAVE does not need), and M·t cannot be told from the bias.
TEST(SaaveLeverArm, SteadySpinLeavesTheAxisComponentAtThePrior) {
    const auto truth = tumble({0.0, 0.0, 9.0}, 3.0);
    std::mt19937 rng(7);
    LeverArmParams p = noise_only();
    const Eigen::Vector3d prior = kTrueLeverArm_m + Eigen::Vector3d(0.0, 0.0, 0.01);
    const LeverArmState s = run(read(truth, rng), p, prior).state();
    // Only the gyro's noise speaks of t_z. The filter corrects the noisy regressors' Gram in
    // expectation and projects out of each block the directions where the signal does not
    // dominate that noise (here the block's mean axis), so t_z and its σ stay the prior's.
    // Taking the chance excess as information had put t_z 3.7 cm off with σ 6.7 mm under the
    // sanitizers' build; over 41 seeds t_z now stays within 1.5 mm of the prior.
    EXPECT_GT(std::sqrt(s.lever_arm_cov_m2(2, 2)), 0.95 * p.prior_sigma_m);
    EXPECT_LT(std::abs(s.lever_arm_m.z() - prior.z()), 3e-3);
    // M constant: t_x, t_y and the bias are told apart only by the bias prior (0.1 m/s² over
    // ω² = 81 is 1.2 mm); the error stays within the filter's 3σ.
    for (int i = 0; i < 2; ++i) {
        const double sd = std::sqrt(s.lever_arm_cov_m2(i, i));
        EXPECT_LT(std::abs(s.lever_arm_m[i] - kTrueLeverArm_m[i]), 3.0 * sd) << "axis " << i;
        EXPECT_LT(sd, 2e-3) << "axis " << i;
    }
}

// Ground contact: the rig rolls on the ground for 0.6 s (a normal force of ≈ g fixed in the
// world, so turning in the IMU frame) and takes two impacts of 40 g for 20 ms. Every block
// touching them fails its own fit (its residual variance, or one sample's residual), and the
// blocks on either side are dropped with it; the estimate stays within 3σ of the truth. With the
// gate off the same data pull t away by many σ: the gate is what keeps it.
TEST(SaaveLeverArm, ContactForcesAreRejectedByTheBlockFit) {
    const auto truth = tumble({6.0, 3.0, 8.0}, 3.0);
    // The world-fixed direction "up" seen from the body: integrate R with ω (first order).
    std::vector<Eigen::Vector3d> up_body;
    Eigen::Vector3d up(0.0, 0.0, 1.0);
    for (std::size_t k = 0; k < truth.size(); ++k) {
        up_body.push_back(up);
        const Eigen::Vector3d w = truth[k].w;
        const double dt = 1.0 / kRate_hz;
        const double angle = w.norm() * dt;
        const Eigen::Vector3d axis = w.normalized();
        // Rotation of a world-fixed vector in the body frame: by −ω·dt (Rodrigues).
        up = up * std::cos(angle) - axis.cross(up) * std::sin(angle) +
             axis * axis.dot(up) * (1.0 - std::cos(angle));
    }
    auto contact = [&](const TrueSample& s) -> Eigen::Vector3d {
        const auto k = static_cast<std::size_t>(std::lround(s.t_s * kRate_hz));
        if (s.t_s >= 1.0 && s.t_s < 1.6) return 9.81 * up_body[k];
        if ((s.t_s >= 2.2 && s.t_s < 2.22) || (s.t_s >= 2.6 && s.t_s < 2.62))
            return 40.0 * 9.81 * up_body[k];
        return Eigen::Vector3d::Zero();
    };
    std::mt19937 rng(11);
    const auto samples = read(truth, rng, contact);
    const LeverArmParams p;  // defaults: the unmodelled force floor of a real rig
    const Eigen::Vector3d prior = kTrueLeverArm_m + Eigen::Vector3d(0.01, 0.01, -0.01);
    const LeverArmFilter gated = run(samples, p, prior);
    const LeverArmState s = gated.state();
    // 0.6 s of rolling and 2×20 ms of impact: at least 60 + 2 samples fail (whole blocks).
    EXPECT_GE(gated.counters().rejected[static_cast<std::size_t>(LeverArmReject::kResidual)], 62u);
    EXPECT_GT(gated.counters().rejected[static_cast<std::size_t>(LeverArmReject::kNearContact)],
              0u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_LT(std::abs(s.lever_arm_m[i] - kTrueLeverArm_m[i]),
                  3.0 * std::sqrt(s.lever_arm_cov_m2(i, i)))
            << "axis " << i;
    }
    EXPECT_LT((s.lever_arm_m - kTrueLeverArm_m).norm(), 1e-3);

    LeverArmParams open = p;
    open.max_residual_ratio = 1e12;
    open.max_sample_residual_ratio = 1e12;
    const LeverArmState bad = run(samples, open, prior).state();
    const Eigen::Vector3d e = bad.lever_arm_m - kTrueLeverArm_m;
    // Even ungated, a block that fits badly is weighted by its own residual; what gets through
    // still moves t by more than 3σ (χ²(3) > 9: p < 0.03) and several times the gated error.
    EXPECT_GT(e.dot(bad.lever_arm_cov_m2.ldlt().solve(e)), 9.0);
    EXPECT_GT(e.norm(), 3.0 * (s.lever_arm_m - kTrueLeverArm_m).norm());
}

// At rest (|ω| ≈ 0) the reading is gravity: nothing enters the filter (it would go into b).
TEST(SaaveLeverArm, RestAndSaturationGiveNothing) {
    LeverArmFilter f(LeverArmParams{}, kTrueLeverArm_m);
    for (int k = 0; k < 200; ++k) {
        LeverArmSample s{k / kRate_hz, {0.001, 0.0, -0.002}, {0.0, 0.0, 9.81}, false, false};
        f.push(s);
    }
    EXPECT_EQ(f.counters().blocks_fused, 0u);
    EXPECT_GE(f.counters().rejected[static_cast<std::size_t>(LeverArmReject::kSlow)], 190u);
    for (int k = 200; k < 300; ++k) {
        LeverArmSample s{k / kRate_hz, {10.5, 3.0, 1.0}, {-2.0, 1.0, 0.5}, true, false};
        f.push(s);
    }
    EXPECT_EQ(f.counters().blocks_fused, 0u);
    EXPECT_GE(f.counters().rejected[static_cast<std::size_t>(LeverArmReject::kSaturated)], 99u);
    EXPECT_EQ(f.state().lever_arm_m, kTrueLeverArm_m);
}

// The same data backwards give the same estimate to within its σ (rigsaave's smoothing pass).
TEST(SaaveLeverArm, BackwardPassAgrees) {
    const auto truth = tumble({6.0, 3.0, 8.0}, 3.0);
    std::mt19937 rng(3);
    auto samples = read(truth, rng);
    const Eigen::Vector3d prior = kTrueLeverArm_m + Eigen::Vector3d(0.01, 0.0, 0.0);
    const LeverArmState fwd = run(samples, noise_only(), prior).state();
    std::reverse(samples.begin(), samples.end());
    const LeverArmState bwd = run(samples, noise_only(), prior).state();
    for (int i = 0; i < 3; ++i)
        EXPECT_LT(std::abs(fwd.lever_arm_m[i] - bwd.lever_arm_m[i]),
                  3.0 * std::sqrt(fwd.lever_arm_cov_m2(i, i) + bwd.lever_arm_cov_m2(i, i)));
}

// The check against the calibration: a prior 3 cm off is flagged (≫ 3σ) on the axes the data
// see; a right prior is not.
TEST(SaaveLeverArm, DiscrepancyWithTheCalibrationIsMeasuredInItsOwnSigma) {
    const auto truth = tumble({6.0, 3.0, 8.0}, 3.0);
    std::mt19937 rng(5);
    const auto samples = read(truth, rng);
    LeverArmParams p = noise_only();
    p.prior_sigma_m = 0.01;
    const Eigen::Vector3d off = kTrueLeverArm_m + Eigen::Vector3d(0.03, 0.0, 0.0);
    const Eigen::Vector3d d_off =
        lever_arm_discrepancy_sigmas(off, p.prior_sigma_m, run(samples, p, off).state());
    EXPECT_GT(d_off.x(), 2.5);
    const Eigen::Vector3d d_ok = lever_arm_discrepancy_sigmas(
        kTrueLeverArm_m, p.prior_sigma_m, run(samples, p, kTrueLeverArm_m).state());
    EXPECT_LT(d_ok.maxCoeff(), 3.0);
}

}  // namespace
}  // namespace tumble::saave
