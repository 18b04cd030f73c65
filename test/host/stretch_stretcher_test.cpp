// The Data Stretcher (paper §4.4): no stretch at the IMU prediction, the end pose met to
// ~sigma_S with the start pose exact, smooth corrections, sigma_S sweep, timing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "geometry/so3.hpp"
#include "stretch/data_stretcher.hpp"

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using tumble::imu::ImuSample;
using tumble::imu::NavState;
namespace geo = tumble::geometry;
namespace st = tumble::stretch;

const Vector3d kGravity(0.0, 0.0, -9.80665);

// A tumbling rig: 3-9 rad/s, 10-30 m/s^2 of specific force, sampled at rate_hz from t = 9.9 s.
std::vector<ImuSample> tumbling_samples(double rate_hz) {
    std::vector<ImuSample> s;
    for (int k = 0;; ++k) {
        const double t = 9.9 + k / rate_hz;
        if (t > 10.25) break;
        ImuSample x;
        x.t_s = t;
        x.omega_radps =
            Vector3d(3.0 * std::sin(4 * t), 9.0 * std::cos(2 * t), -2.0 + std::sin(9 * t));
        x.accel_mps2 = Vector3d(10.0 * std::cos(5 * t), 4.0, 9.8 + 10.0 * std::sin(3 * t));
        s.push_back(x);
    }
    return s;
}

NavState prev_end() {
    NavState x;
    x.t_s = 10.0037;  // between samples, as a scan boundary is
    x.q_w_b = Quaterniond(Eigen::AngleAxisd(1.1, Vector3d(0.3, -1, 0.2).normalized()));
    x.p_w_m = Vector3d(12.5, -3.25, 0.8);
    x.v_w_mps = Vector3d(2.0, -1.0, 0.5);
    return x;
}

constexpr double kScanEnd = 10.1037;  // 100 ms scan (RS-16 at 10 Hz)

double rot_dist(const Quaterniond& a, const Quaterniond& b) {
    return geo::log_quat(a.conjugate() * b).norm();
}

st::BodyPose corrected(const st::BodyPose& T, const Vector3d& dphi, const Vector3d& dp) {
    const st::BodyPose Lambda{geo::exp_quat(dphi), dp};
    return Lambda * T;  // world-frame ICP correction Lambda_i applied to T-check_{t+s}
}

void expect_first_state_is_prev_end(const st::DataStretcher& ds, const NavState& x) {
    const st::NodeState& f = ds.states().front();
    EXPECT_EQ(f.t_s, x.t_s);  // exact time equality
    for (int i = 0; i < 4; ++i) EXPECT_EQ(f.q_w_b.coeffs()[i], x.q_w_b.coeffs()[i]);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(f.p_w_m[i], x.p_w_m[i]);
    const st::BodyPose T0 = ds.pose_at(x.t_s);
    EXPECT_LT(rot_dist(T0.q_w_b, x.q_w_b), 1e-9);
    EXPECT_LT((T0.p_w_m - x.p_w_m).norm(), 1e-9);
}

TEST(DataStretcher, NodesAtScanBoundsAndEverySampleInside) {
    const auto s = tumbling_samples(100.0);
    st::DataStretcher ds;
    ds.begin_scan(prev_end(), s, kScanEnd, kGravity);
    // Samples at 10.01 .. 10.10 (10 of them) plus start and end.
    ASSERT_EQ(ds.node_count(), 12u);
    EXPECT_EQ(ds.states().back().t_s, kScanEnd);
    for (std::size_t k = 1; k + 1 < ds.node_count(); ++k) {
        EXPECT_NEAR(ds.states()[k].t_s, 10.0 + 0.01 * static_cast<double>(k), 1e-9);
    }
    // omega is the held sample's rate (zero bias here).
    EXPECT_EQ(ds.states()[3].omega_b_radps, s[13].omega_radps);
}

TEST(DataStretcher, TargetAtThePredictionLeavesThePrior) {
    const auto s = tumbling_samples(100.0);
    st::DataStretcher ds;
    ds.begin_scan(prev_end(), s, kScanEnd, kGravity);
    const st::StretchReport rep = ds.stretch(ds.prior_end_pose());
    EXPECT_TRUE(rep.usable);
    for (std::size_t k = 0; k < ds.node_count(); ++k) {
        // The prior zeroes every residual: the solver has nothing to move (rounding of the
        // whitened residuals ~1e-9 at weights 1e7 moves states by < 1e-12).
        EXPECT_LT(rot_dist(ds.states()[k].q_w_b, ds.prior().states[k].q_w_b), 1e-9);
        EXPECT_LT((ds.states()[k].p_w_m - ds.prior().states[k].p_w_m).norm(), 1e-9);
        EXPECT_LT((ds.states()[k].v_w_mps - ds.prior().states[k].v_w_mps).norm(), 1e-8);
    }
    expect_first_state_is_prev_end(ds, prev_end());
}

TEST(DataStretcher, MeetsACorrectedEndPoseWithTheStartHeld) {
    const auto s = tumbling_samples(100.0);
    st::DataStretcher ds;  // sigma_S = 1e-6
    ds.begin_scan(prev_end(), s, kScanEnd, kGravity);
    const st::BodyPose target = corrected(
        ds.prior_end_pose(), Vector3d(0.004, -0.006, 0.003), Vector3d(0.02, -0.01, 0.015));
    const st::StretchReport rep = ds.stretch(target);
    EXPECT_TRUE(rep.converged);
    // Spring model (docs/stretch.md): the end misses by ~ k sigma_S^2 c, c the correction,
    // k the stiffness of the rest of the graph; here ~1e-7 rad and ~1e-9 m. 5 sigma_S bounds it.
    EXPECT_LT(rep.end_rotation_error_rad, 5e-6);
    EXPECT_LT(rep.end_translation_error_m, 5e-6);
    expect_first_state_is_prev_end(ds, prev_end());

    // Corrections grow from exactly 0 at the start, monotonically and without kinks.
    const std::size_t n = ds.node_count();
    std::vector<double> c_p(n), c_r(n);
    for (std::size_t k = 0; k < n; ++k) {
        c_p[k] = (ds.states()[k].p_w_m - ds.prior().states[k].p_w_m).norm();
        c_r[k] = rot_dist(ds.states()[k].q_w_b, ds.prior().states[k].q_w_b);
    }
    EXPECT_EQ(c_p[0], 0.0);
    EXPECT_EQ(c_r[0], 0.0);
    const double T = kScanEnd - prev_end().t_s;
    for (std::size_t k = 1; k < n; ++k) {
        const double dt = ds.states()[k].t_s - ds.states()[k - 1].t_s;
        // Non-decreasing (1e-9 of slack for rounding) ...
        EXPECT_GE(c_p[k], c_p[k - 1] - 1e-9) << k;
        EXPECT_GE(c_r[k], c_r[k - 1] - 1e-9) << k;
        // ... and no step faster than 3x the mean rate: no jump concentrated at one node.
        EXPECT_LE(c_p[k] - c_p[k - 1], 3.0 * c_p[n - 1] * dt / T) << k;
        EXPECT_LE(c_r[k] - c_r[k - 1], 3.0 * c_r[n - 1] * dt / T) << k;
    }
    // Warm start: the same target again needs no real work.
    const st::StretchReport again = ds.stretch(target);
    EXPECT_LE(again.iterations, 1);
    expect_first_state_is_prev_end(ds, prev_end());
}

// The physical case: the previous scan's end velocity was 0.3 m/s off. The prior drifts; the
// true end pose (what a perfect ICP returns) stretches it back onto the truth, where the
// rigid baseline (ICP-SLAM) moves the whole scan and jumps at its start.
TEST(DataStretcher, RecoversTheTrueTrajectoryWhereRigidCorrectionJumps) {
    const auto s = tumbling_samples(100.0);
    NavState truth0 = prev_end();
    truth0.v_w_mps += Vector3d(0.2, -0.2, 0.1);  // |dv| = 0.3 m/s
    st::PriorParams pp;
    const st::PriorTrajectory truth = st::build_prior(truth0, s, kScanEnd, kGravity, pp);

    st::DataStretcher ds;
    ds.begin_scan(prev_end(), s, kScanEnd, kGravity);
    const st::StretchReport rep = ds.stretch(truth.states.back().pose());
    EXPECT_TRUE(rep.converged);
    const st::BodyPose Lambda = truth.states.back().pose() * ds.prior_end_pose().inverse();
    const auto rigid = st::moved_rigidly(ds.prior().states, Lambda);
    double err_stretch = 0.0;
    for (std::size_t k = 0; k < ds.node_count(); ++k) {
        err_stretch = std::max(err_stretch, (ds.states()[k].p_w_m - truth.states[k].p_w_m).norm());
    }
    const double jump_rigid = (rigid.front().p_w_m - truth.states.front().p_w_m).norm();
    EXPECT_GT(jump_rigid, 0.025);  // 0.3 m/s over 0.1 s
    // The graph puts the correction into the first velocity (cheapest at sigma_v = 0.1 m/s
    // against 6 mm/s^2 of accel noise): the truth is met to well under a tenth of the jump.
    EXPECT_LT(err_stretch, 0.1 * jump_rigid);
    EXPECT_LT((ds.states().front().v_w_mps - truth0.v_w_mps).norm(), 0.03);
}

TEST(DataStretcher, StretchSigmaSetsTheEndError) {
    const auto s = tumbling_samples(100.0);
    std::vector<double> err;
    for (const double sigma : {1e-6, 1e-5, 1e-4}) {
        st::StretcherParams p;
        p.stretch_sigma = sigma;
        st::DataStretcher ds(p);
        ds.begin_scan(prev_end(), s, kScanEnd, kGravity);
        const st::BodyPose target = corrected(
            ds.prior_end_pose(), Vector3d(0.01, -0.01, 0.005), Vector3d(0.03, 0.0, -0.02));
        const st::StretchReport rep = ds.stretch(target);
        EXPECT_TRUE(rep.converged) << sigma;
        err.push_back(rep.end_rotation_error_rad);
        std::printf("sigma_S %.0e: end error %.3e rad, %.3e m, %d iterations\n",
                    sigma,
                    rep.end_rotation_error_rad,
                    rep.end_translation_error_m,
                    rep.iterations);
    }
    // e = c k sigma^2 / (1 + k sigma^2): grows with sigma, by up to sigma^2 ratios (100x per
    // decade) while k sigma^2 << 1; at least 10x per decade here.
    EXPECT_GT(err[1], 10.0 * err[0]);
    EXPECT_GT(err[2], 10.0 * err[1]);
    EXPECT_LT(err[0], 5e-6);
}

TEST(DataStretcher, SolveTimePerScan) {
    for (const double rate : {100.0, 400.0}) {
        for (const st::LinearSolver solver :
             {st::LinearSolver::kSparseNormalCholesky, st::LinearSolver::kDenseQr}) {
            const auto s = tumbling_samples(rate);
            st::StretcherParams p;
            p.solver = solver;
            st::DataStretcher ds(p);
            ds.begin_scan(prev_end(), s, kScanEnd, kGravity);
            // An ICP run: 10 iterations, the correction converging geometrically.
            double first = 0.0;
            double total = 0.0;
            for (int it = 0; it < 10; ++it) {
                const double f = 1.0 - std::pow(0.5, it + 1);
                const st::StretchReport rep = ds.stretch(corrected(ds.prior_end_pose(),
                                                                   f * Vector3d(0.01, -0.01, 0.005),
                                                                   f * Vector3d(0.03, 0.0, -0.02)));
                EXPECT_TRUE(rep.usable);
                if (it == 0) first = rep.solve_time_s;
                total += rep.solve_time_s;
            }
            std::printf(
                "[ timing ] %zu nodes (%g Hz), %s: first solve %.3f ms, warm mean %.3f ms\n",
                ds.node_count(),
                rate,
                solver == st::LinearSolver::kDenseQr ? "DENSE_QR" : "SPARSE_NORMAL_CHOLESKY",
                1e3 * first,
                1e3 * (total - first) / 9.0);
        }
    }
}

}  // namespace
