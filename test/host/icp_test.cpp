// Scan-to-map ICP on simulated scans: known transforms recovered, outliers, a degenerate scene,
// the variable trimmed distance ratio in closed form, the time weights, the Data Stretcher hook,
// and a printed cost figure.
#include "icp/icp.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <random>

#include "filters/filters.hpp"
#include "icp/point_to_plane.hpp"
#include "icp/var_trimmed.hpp"
#include "map/voxel_map.hpp"
#include "synthetic_scene.hpp"

namespace tumble::icp {
namespace {

using testing::pose;
constexpr double kDeg = std::numbers::pi / 180.0;

double rot_err_rad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}
double trans_err_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return (a.translation() - b.translation()).norm();
}

filters::Scan filtered_scan(const testing::Scene& scene,
                            const Eigen::Isometry3d& T,
                            unsigned seed,
                            double noise_m = 0.02) {
    testing::LidarPattern pat;
    pat.range_noise_m = noise_m;
    filters::Scan raw = testing::scan_from(scene, T, pat, seed);
    filters::Scan out;
    filters::VoxelScratch scratch;
    filters::preprocess(raw, filters::PreprocessParams{}, out, scratch);
    return out;
}

// A map from scans at a few poses near the origin, each placed with its true pose.
map::VoxelMap build_map(const testing::Scene& scene, int scans) {
    map::VoxelMap m;
    for (int i = 0; i < scans; ++i) {
        const Eigen::Isometry3d T = pose(-1.0 + 0.8 * i, 0.3 * i, 1.0, 0.0, 0.0, 0.35 * i);
        const filters::Scan s = filtered_scan(scene, T, 100U + static_cast<unsigned>(i));
        std::vector<Eigen::Vector3d> pts;
        for (const auto& p : s) pts.push_back(T * p.p_m);
        m.insert(pts, T.translation());
    }
    return m;
}

// 0.3 m and 5 deg off the truth, on all axes.
Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T_true) {
    const Eigen::Isometry3d dT = pose(0.3 / std::sqrt(3.0),
                                      -0.3 / std::sqrt(3.0),
                                      0.3 / std::sqrt(3.0),
                                      2.0 * kDeg,
                                      -3.0 * kDeg,
                                      3.4 * kDeg);
    return dT * T_true;
}

class IcpYard : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        scene_ = new testing::Scene(testing::yard_scene());
        map_ = new map::VoxelMap(build_map(*scene_, 3));
    }
    static void TearDownTestSuite() {
        delete map_;
        delete scene_;
    }
    static testing::Scene* scene_;
    static map::VoxelMap* map_;
    const Eigen::Isometry3d T_true_ = pose(0.7, -0.4, 1.05, 0.03, -0.02, 0.6);
};
testing::Scene* IcpYard::scene_ = nullptr;
map::VoxelMap* IcpYard::map_ = nullptr;

// Tolerance 1 cm / 0.1 deg (the brief): the Differential checker stops once the mean step is
// below 1 mm-rad / 1 cm, and point-to-plane converges about quadratically on planes, so the
// residual error is far below the last step; ±2 cm range noise averages over ~8 k points.
TEST_F(IcpYard, RecoversAKnownTransform) {
    const filters::Scan reading = filtered_scan(*scene_, T_true_, 7);
    Icp icp;
    const IcpResult r = icp.register_scan({reading, 0.1}, *map_, perturbed(T_true_));
    EXPECT_TRUE(r.converged) << to_string(r.reason);
    EXPECT_LT(trans_err_m(r.T_map_reading, T_true_), 0.01);
    EXPECT_LT(rot_err_rad(r.T_map_reading, T_true_), 0.1 * kDeg);
    EXPECT_EQ(r.min_rank, 6);
    EXPECT_GE(r.trim_ratio, 0.5);
    EXPECT_LE(r.trim_ratio, 0.7);
    EXPECT_LT(r.rms_residual_m, 0.02);  // noise ±2 cm uniform: sigma 1.15 cm
    std::printf(
        "recovered in %zu iterations: %.2f mm, %.4f deg, trim %.2f, rms %.2f mm, eig %.2e\n",
        r.iterations,
        1e3 * trans_err_m(r.T_map_reading, T_true_),
        rot_err_rad(r.T_map_reading, T_true_) / kDeg,
        r.trim_ratio,
        1e3 * r.rms_residual_m,
        r.min_eigen_ratio);
    // The prototype's knn 8 also converges, less precisely: 8 neighbours spread ~0.3 m over
    // curved surfaces (trees) and edges, whose planes do not pass through the true match.
    IcpParams p8;
    p8.matcher.knn = 8;
    Icp icp8(p8);
    const IcpResult r8 = icp8.register_scan({reading, 0.1}, *map_, perturbed(T_true_));
    EXPECT_TRUE(r8.converged);
    std::printf("knn 8: %zu iterations: %.2f mm, %.4f deg\n",
                r8.iterations,
                1e3 * trans_err_m(r8.T_map_reading, T_true_),
                rot_err_rad(r8.T_map_reading, T_true_) / kDeg);
    EXPECT_LT(trans_err_m(r8.T_map_reading, T_true_), 0.01);
    EXPECT_LT(rot_err_rad(r8.T_map_reading, T_true_), 0.3 * kDeg);
}

// 30 % of the reading replaced by outliers 0.2-0.8 m off the surfaces (so they do find
// matches, with large residuals): VarTrimmedDist keeps at most 70 % and drops them.
TEST_F(IcpYard, VarTrimmedDistRejects30PercentOutliers) {
    filters::Scan reading = filtered_scan(*scene_, T_true_, 8);
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u(-1.0, 1.0), mag(0.2, 0.8);
    const std::size_t n_out = reading.size() * 3 / 7;  // 30 % of the final cloud
    for (std::size_t i = 0; i < n_out; ++i) {
        filters::LidarPoint p = reading[i * 2 % reading.size()];
        const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
        p.p_m += mag(rng) * dir;
        reading.push_back(p);
    }
    Icp icp;
    const IcpResult r = icp.register_scan({reading, 0.1}, *map_, perturbed(T_true_));
    EXPECT_TRUE(r.converged) << to_string(r.reason);
    EXPECT_LT(trans_err_m(r.T_map_reading, T_true_), 0.01);
    EXPECT_LT(rot_err_rad(r.T_map_reading, T_true_), 0.1 * kDeg);
    EXPECT_LE(r.trim_ratio, 0.7);
}

TEST_F(IcpYard, BoundCheckerStopsAnImplausibleCorrection) {
    const filters::Scan reading = filtered_scan(*scene_, T_true_, 9);
    IcpParams p;
    p.checks.max_translation_m = 0.05;  // the 0.3 m start error needs more than this
    Icp icp(p);
    const IcpResult r = icp.register_scan({reading, 0.1}, *map_, perturbed(T_true_));
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.reason, StopReason::kBoundExceeded);
}

TEST_F(IcpYard, EmptyInputsAreReportedNotCrashed) {
    Icp icp;
    const filters::Scan none;
    EXPECT_EQ(icp.register_scan({none, 0.1}, *map_, T_true_).reason, StopReason::kEmptyReading);
    const filters::Scan reading = filtered_scan(*scene_, T_true_, 9);
    map::VoxelMap empty;
    EXPECT_EQ(icp.register_scan({reading, 0.1}, empty, T_true_).reason, StopReason::kEmptyMap);
    // Far from everything: no match within max_dist.
    const IcpResult r = icp.register_scan({reading, 0.1}, *map_, pose(500, 0, 0, 0, 0, 0));
    EXPECT_EQ(r.reason, StopReason::kTooFewMatches);
    EXPECT_FALSE(r.converged);
}

// The hook: called before the first matching and after each step, with Lambda_i T_init =
// T_i; a hook doing the rigid placement reproduces the built-in path bit for bit.
TEST_F(IcpYard, ReadingUpdateHookContract) {
    const filters::Scan reading = filtered_scan(*scene_, T_true_, 7);
    const Eigen::Isometry3d T0 = perturbed(T_true_);
    std::vector<std::size_t> seen;
    bool consistent = true;
    const ReadingUpdate rigid = [&](const IterationState& s, std::span<Eigen::Vector3d> out) {
        seen.push_back(s.iteration);
        consistent = consistent && (s.correction * T0).isApprox(s.T_map_reading, 1e-12);
        for (std::size_t j = 0; j < out.size(); ++j) out[j] = s.T_map_reading * reading[j].p_m;
        return true;
    };
    Icp icp;
    const IcpResult a = icp.register_scan({reading, 0.1}, *map_, T0, rigid);
    const IcpResult b = Icp().register_scan({reading, 0.1}, *map_, T0);
    ASSERT_EQ(seen.size(), a.iterations + 1);
    for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], i);
    EXPECT_TRUE(consistent);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_TRUE(a.T_map_reading.isApprox(b.T_map_reading, 1e-15));
    EXPECT_TRUE(a.correction.isApprox(a.T_map_reading * T0.inverse(), 1e-12));
    // points_map() is the reading at the returned estimate.
    EXPECT_LT((icp.points_map()[5] - a.T_map_reading * reading[5].p_m).norm(), 1e-12);
    // A failing hook aborts.
    const ReadingUpdate fail_at_2 = [&](const IterationState& s, std::span<Eigen::Vector3d> out) {
        for (std::size_t j = 0; j < out.size(); ++j) out[j] = s.T_map_reading * reading[j].p_m;
        return s.iteration < 2;
    };
    const IcpResult c = Icp().register_scan({reading, 0.1}, *map_, T0, fail_at_2);
    EXPECT_EQ(c.reason, StopReason::kUpdateFailed);
    EXPECT_EQ(c.iterations, 2U);
}

// A single plane leaves x, y and yaw unobservable: the minimiser reports rank 3 and moves only
// in the observable directions (z, roll, pitch), leaving the rest at the initial guess.
TEST(IcpDegenerate, SinglePlaneReportsRankInsteadOfGarbage) {
    const auto scene = testing::floor_scene();
    map::VoxelMap m;
    {
        const Eigen::Isometry3d T = pose(0, 0, 1.0, 0, 0, 0);
        std::vector<Eigen::Vector3d> pts;
        for (const auto& p : filtered_scan(scene, T, 3)) pts.push_back(T * p.p_m);
        m.insert(pts, T.translation());
    }
    const Eigen::Isometry3d T_true = pose(0.2, 0.1, 1.0, 0.0, 0.0, 0.0);
    const filters::Scan reading = filtered_scan(scene, T_true, 4);
    const Eigen::Isometry3d T0 = pose(0.5, -0.2, 1.1, 0.02, -0.03, 0.05);
    Icp icp;
    const IcpResult r = icp.register_scan({reading, 0.1}, m, T0);
    std::printf("floor: rank %d, eigen ratio %.2e, %s\n",
                r.min_rank,
                r.min_eigen_ratio,
                to_string(r.reason));
    EXPECT_TRUE(r.rank_deficient());
    EXPECT_EQ(r.min_rank, 3);
    // Observable: height and tilt recovered (floor at z = 0 seen from 1.0 m).
    EXPECT_NEAR(r.T_map_reading.translation().z(), 1.0, 0.01);
    const Eigen::Vector3d up = r.T_map_reading.linear() * Eigen::Vector3d::UnitZ();
    EXPECT_LT(std::acos(std::min(1.0, up.z())), 0.1 * kDeg);
    // Unobservable: not moved by more than the tilt coupling (the rotation about the tilted
    // axis moves x, y by ~|tilt| * height = 4 cm at most), certainly not drifting away.
    EXPECT_LT((r.T_map_reading.translation() - T0.translation()).head<2>().norm(), 0.05);
    const double yaw0 = std::atan2(T0.linear()(1, 0), T0.linear()(0, 0));
    const double yaw = std::atan2(r.T_map_reading.linear()(1, 0), r.T_map_reading.linear()(0, 0));
    EXPECT_NEAR(yaw, yaw0, 0.2 * kDeg);
}

// ---- VarTrimmedDist in closed form ----

// n_in inliers at squared distance a, the rest at b >> a. For k <= n_in, FRMS(k) = a / f^(2 lambda)
// decreases; past n_in the mean jumps by (b - a)/k, so the optimum is k = n_in exactly.
TEST(VarTrimmed, StepDistributionPicksTheInlierFraction) {
    std::vector<double> d2(1000, 1e-4);
    for (std::size_t i = 620; i < d2.size(); ++i) d2[i] = 0.25;
    std::vector<double> scratch;
    TrimResult t;
    ASSERT_TRUE(var_trimmed_threshold(d2, VarTrimmedParams{}, scratch, t));
    EXPECT_DOUBLE_EQ(t.ratio, 0.62);
    EXPECT_DOUBLE_EQ(t.threshold_dist2_m2, 1e-4);
    EXPECT_EQ(t.candidates, 1000U);
}

// Sorted squared distances s(f) = a for f <= m, a + c (f - m) beyond. The continuous FRMS is
// g(f) / f^(1 + 2 lambda) with g(f) = a f + c (f - m)^2 / 2; its minimum solves
// g'(f) f = (1 + 2 lambda) g(f), a quadratic in f. The discrete pick is within 1/n of it
// (plus the O(1/n) difference of the discrete and continuous sums): 0.005.
TEST(VarTrimmed, PiecewiseLinearDistributionMatchesTheAnalyticOptimum) {
    const double a = 0.01, c = 1.0, m = 0.55, lambda = 2.35;
    const std::size_t n = 4000;
    std::vector<double> d2(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double f = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
        d2[i] = f <= m ? a : a + c * (f - m);
    }
    std::shuffle(d2.begin(), d2.end(), std::mt19937(4));
    // (a + c (f - m)) f = L (a f + c (f - m)^2 / 2), L = 1 + 2 lambda:
    // c (1 - L/2) f^2 + (a - c m - L a + L c m) f - L c m^2 / 2 = 0
    const double L = 1.0 + 2.0 * lambda;
    const double qa = c * (1.0 - L / 2.0), qb = a - c * m - L * a + L * c * m,
                 qc = -L * c * m * m / 2.0;
    const double disc = std::sqrt(qb * qb - 4.0 * qa * qc);
    // qa < 0: the two roots are the minimum (smaller) and a maximum of FRMS beyond m.
    const double f_star = std::min((-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa));
    ASSERT_GT(f_star, 0.5);
    ASSERT_LT(f_star, 0.7);  // inside the default clamp, so the clamp does not decide
    std::vector<double> scratch;
    TrimResult t;
    ASSERT_TRUE(var_trimmed_threshold(d2, VarTrimmedParams{}, scratch, t));
    EXPECT_NEAR(t.ratio, f_star, 0.005) << "analytic " << f_star;
}

TEST(VarTrimmed, ClampsToMinAndMaxRatio) {
    std::vector<double> scratch;
    TrimResult t;
    // All inliers (equal distances): FRMS decreases all the way, the max ratio wins.
    std::vector<double> same(500, 0.01);
    ASSERT_TRUE(var_trimmed_threshold(same, VarTrimmedParams{}, scratch, t));
    EXPECT_DOUBLE_EQ(t.ratio, 0.7);
    // 48 % inliers at 1e-6, then s(f) = f - 0.48: FRMS ~ (f - m)^2 / f^(1 + 2 lambda) rises
    // for f < 2 (1 + 2 lambda) m / (2 lambda - 1) = 0.74, so over the whole window: min wins.
    std::vector<double> few(1000);
    for (std::size_t i = 0; i < few.size(); ++i) {
        const double f = (static_cast<double>(i) + 0.5) / 1000.0;
        few[i] = f <= 0.48 ? 1e-6 : f - 0.48;
    }
    ASSERT_TRUE(var_trimmed_threshold(few, VarTrimmedParams{}, scratch, t));
    EXPECT_DOUBLE_EQ(t.ratio, 0.5);
    // Non-finite distances (no match) are not candidates; nothing finite: no threshold.
    std::vector<double> none(10, std::numeric_limits<double>::infinity());
    EXPECT_FALSE(var_trimmed_threshold(none, VarTrimmedParams{}, scratch, t));
    std::vector<double> some = {0.01, std::numeric_limits<double>::infinity(), 0.01, 0.01};
    ASSERT_TRUE(var_trimmed_threshold(some, VarTrimmedParams{0.5, 1.0, 2.35}, scratch, t));
    EXPECT_EQ(t.candidates, 3U);
    EXPECT_DOUBLE_EQ(t.ratio, 1.0);
}

// ---- time weights ----

// Point-to-plane pairs on the plane x = 3 (normals +x). Points at t_i = (i + 0.5)/N T; those
// with t < T/2 sit d off their plane, the late ones on it. Least squares moves the plane's
// points by -d * sum_early w / sum w: with w = 1 that is -d/2; with w = (t/T)^2 it is
// -d * (1/24)/(1/3) = -d/8 in the continuum (the discrete sums are used below).
TEST(TimeWeights, MinimiserClosedForm) {
    const double d = 0.05;
    const int N = 2000;
    PlaneSystem uniform, quadratic;
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-5.0, 5.0);
    for (int i = 0; i < N; ++i) {
        const double f = (i + 0.5) / N;
        const Eigen::Vector3d q(3.0, u(rng), u(rng));  // on the plane x = 3 (normal +x)
        const Eigen::Vector3d p = q + Eigen::Vector3d(f < 0.5 ? d : 0.0, 0, 0);
        uniform.add(p, q, Eigen::Vector3d::UnitX(), 1.0);
        quadratic.add(p, q, Eigen::Vector3d::UnitX(), f * f);
    }
    // x, and the rotations about y and z (lever arms in the plane), are constrained; y, z and
    // the rotation about x are not (rank 3, truncated solve). The offsets do not depend on y, z,
    // so the optimum is a pure shift along x: read it at the plane's centre (3, 0, 0).
    const PlaneStep su = solve_point_to_plane(uniform, 1e-5);
    const PlaneStep sq = solve_point_to_plane(quadratic, 1e-5);
    const double shift_u = (su.dT * Eigen::Vector3d(3, 0, 0)).x() - 3.0;
    const double shift_q = (sq.dT * Eigen::Vector3d(3, 0, 0)).x() - 3.0;
    double sum_w = 0, sum_w_early = 0;
    for (int i = 0; i < N; ++i) {
        const double f = (i + 0.5) / N;
        sum_w += f * f;
        if (f < 0.5) sum_w_early += f * f;
    }
    EXPECT_NEAR(shift_u, -d / 2.0, 1e-3 * d);
    EXPECT_NEAR(shift_q, -d * sum_w_early / sum_w, 1e-3 * d);  // ~ -d/8
    EXPECT_GT(shift_q, shift_u);  // the late (exact) points pull harder
}

// In the full ICP: the first half of the scan (in time) is displaced by 5 cm along x, as if
// badly deskewed; with (t/T)^2 weights the solution follows the late points (error well
// below the unweighted one), the expected direction of paper §5.2.
TEST_F(IcpYard, TimeWeightsFollowTheEndOfTheScan) {
    filters::Scan reading = filtered_scan(*scene_, T_true_, 7, 0.0);
    const Eigen::Vector3d skew_map(0.05, 0.0, 0.0);
    const Eigen::Vector3d skew_lidar = T_true_.linear().transpose() * skew_map;
    for (auto& p : reading)
        if (p.t_s < 0.05) p.p_m += skew_lidar;
    IcpParams p;
    p.trim = VarTrimmedParams{0.95, 1.0, 2.35};  // keep (nearly) everything: weights decide
    Icp plain(p);
    const IcpResult ru = plain.register_scan({reading, 0.1}, *map_, T_true_);
    p.quadratic_time_weights = true;
    Icp weighted(p);
    const IcpResult rw = weighted.register_scan({reading, 0.1}, *map_, T_true_);
    const double eu = trans_err_m(ru.T_map_reading, T_true_);
    const double ew = trans_err_m(rw.T_map_reading, T_true_);
    std::printf("half-scan skew 5 cm: error %.1f mm unweighted, %.1f mm with (t/T)^2\n",
                1e3 * eu,
                1e3 * ew);
    EXPECT_GT(eu, 0.01);      // the unweighted solution sits between the halves
    EXPECT_LT(ew, 0.5 * eu);  // the weighted one much nearer the late half (the truth)
}

// ---- cost ----

double thread_cpu_ms() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// One core: ICP of a ~15-20 k point scan (0.15 m voxel) against a map of 10 scans. Printed.
TEST(IcpCost, RegistrationTimePerScanAndIteration) {
    const auto scene = testing::big_yard_scene();
    map::VoxelMap m;
    for (int i = 0; i < 10; ++i) {
        const Eigen::Isometry3d T =
            pose(-4.0 + 0.9 * i, 0.5 * std::sin(i), 1.0, 0.02 * std::sin(i), 0.0, 0.3 * i);
        std::vector<Eigen::Vector3d> pts;
        for (const auto& p : filtered_scan(scene, T, 200U + static_cast<unsigned>(i)))
            pts.push_back(T * p.p_m);
        m.insert(pts, T.translation());
    }
    const Eigen::Isometry3d T_true = pose(1.2, 0.3, 1.02, 0.01, 0.02, 1.1);
    // A typical inter-scan prediction error: 5 cm, 1 deg.
    const Eigen::Isometry3d T0 =
        pose(0.03, -0.03, 0.02, 0.3 * kDeg, -0.5 * kDeg, 0.8 * kDeg) * T_true;
    // The scan keeps ~10 k points after the voxel grid in this yard; two scans of the same pose
    // (independent noise) make the ~20 k of a busier scene.
    filters::Scan reading = filtered_scan(scene, T_true, 300);
    for (int size = 0; size < 2; ++size) {
        if (size == 1) {
            const filters::Scan second = filtered_scan(scene, T_true, 301);
            reading.insert(reading.end(), second.begin(), second.end());
        }
        Icp icp;
        IcpResult r;
        const int reps = 5;
        std::size_t iters = 0;
        // Thread CPU time, not wall time: the build machine is shared, and one core is the unit.
        const double t0 = thread_cpu_ms();
        for (int k = 0; k < reps; ++k) {
            r = icp.register_scan({reading, 0.1}, m, T0);
            iters += r.iterations;
        }
        const double ms = (thread_cpu_ms() - t0) / reps;
        EXPECT_TRUE(r.converged);
        EXPECT_LT(trans_err_m(r.T_map_reading, T_true), 0.01);
        std::printf(
            "ICP cost: reading %zu pts, map %zu pts / %zu voxels: %.2f ms per registration, "
            "%.1f iterations, %.2f ms per iteration\n",
            reading.size(),
            m.size(),
            m.voxel_count(),
            ms,
            static_cast<double>(iters) / reps,
            ms * reps / static_cast<double>(iters));
    }
}

}  // namespace
}  // namespace tumble::icp
