// The SAAVE rate-error metric of rigeval (tools/rigeval/saave_metrics.hpp; paper §6.2):
// median, reduction, reference interpolation, frame invariance of the speed error.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "../../tools/rigeval/saave_metrics.hpp"

namespace tumble::rigeval {
namespace {

TEST(SaaveEvalMetrics, MedianOfOddAndEvenCounts) {
    EXPECT_DOUBLE_EQ(median({3.0, 1.0, 2.0}), 2.0);
    EXPECT_DOUBLE_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);  // mean of the two middle values
    EXPECT_DOUBLE_EQ(median({7.0}), 7.0);
    EXPECT_TRUE(std::isnan(median({})));
}

TEST(SaaveEvalMetrics, ReductionIsThePapersPercentage) {
    // The paper's 83.4 %: a median error cut from 1 to 0.166.
    EXPECT_NEAR(reduction_pct(1.0, 0.166), 83.4, 1e-9);
    EXPECT_DOUBLE_EQ(reduction_pct(2.0, 3.0), -50.0);  // worse is negative, not clamped
    EXPECT_TRUE(std::isnan(reduction_pct(0.0, 0.1)));
}

TEST(SaaveEvalMetrics, InterpolationIsLinearExactAtSamplesAndStopsAtGapsAndBadSamples) {
    Series s;
    s.push(0, Eigen::Vector3d(0, 0, 0));
    s.push(10, Eigen::Vector3d(10, -10, 1));
    s.push(20, Eigen::Vector3d(20, -20, 2), /*bad=*/true);
    s.push(100, Eigen::Vector3d(0, 0, 0));
    s.push(110, Eigen::Vector3d(1, 1, 1));
    const auto mid = interpolate(s, 4, 15);
    ASSERT_TRUE(mid);
    EXPECT_TRUE(mid->isApprox(Eigen::Vector3d(4, -4, 0.4), 1e-15));
    ASSERT_TRUE(interpolate(s, 10, 15));
    EXPECT_EQ(*interpolate(s, 10, 15), Eigen::Vector3d(10, -10, 1));
    EXPECT_FALSE(interpolate(s, 15, 15));   // next to an invalid (clipped) reference sample
    EXPECT_FALSE(interpolate(s, 20, 15));   // at it
    EXPECT_FALSE(interpolate(s, 50, 15));   // across an 80 ns gap, longer than 15
    EXPECT_FALSE(interpolate(s, -1, 15));   // before the series
    EXPECT_FALSE(interpolate(s, 111, 15));  // after it
    ASSERT_TRUE(interpolate(s, 105, 15));
    EXPECT_TRUE(interpolate(s, 105, 15)->isApprox(Eigen::Vector3d(0.5, 0.5, 0.5), 1e-15));
}

// Speed is frame-invariant (paper §6.2 compares the two IMUs each in its own frame): rotating
// the reference by any rotation changes no error. Tolerance: a few ulps of |ω| ~ 15 rad/s.
TEST(SaaveEvalMetrics, SpeedErrorIgnoresTheReferenceFrame) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n(0.0, 8.0);
    for (int i = 0; i < 100; ++i) {
        const Eigen::Vector3d w(n(rng), n(rng), n(rng)), ref(n(rng), n(rng), n(rng));
        const Eigen::Quaterniond q =
            Eigen::Quaterniond(Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng))).normalized();
        EXPECT_NEAR(speed_error(w, q * ref), speed_error(w, ref), 1e-13);
        EXPECT_NEAR(speed_error(w, ref), std::abs(w.norm() - ref.norm()), 0.0);
    }
}

// A clipped reading loses speed: for ω = (14, 3, 2) clipped at 10.5 on x the error without
// SAAVE is |ω| − |(10.5, 3, 2)|; a perfect estimate has none. Summaries pool both.
TEST(SaaveEvalMetrics, ErrorSetsPoolAndSummarize) {
    Series ref;
    for (int k = 0; k <= 10; ++k) ref.push(k * 10, Eigen::Vector3d(14, 3, 2));
    ErrorSet e;
    const Eigen::Vector3d clipped(10.5, 3, 2), exact(14, 3, 2), off(14.2, 3, 2);
    add_sample(e, ref, 15, clipped, exact, 30);
    add_sample(e, ref, 25, clipped, off, 30);
    add_sample(e, ref, 500, clipped, exact, 30);  // outside the reference: counted, not scored
    EXPECT_EQ(e.no_reference, 1u);
    ASSERT_EQ(e.with_radps.size(), 2u);
    const double lost = Eigen::Vector3d(14, 3, 2).norm() - clipped.norm();
    EXPECT_NEAR(e.without_radps[0], lost, 1e-12);
    EXPECT_NEAR(e.with_radps[0], 0.0, 1e-12);
    ErrorSet all;
    all.append(e);
    all.append(e);
    const ErrorSummary s = summarize(all);
    EXPECT_EQ(s.samples, 4u);
    EXPECT_NEAR(s.median_without_radps, lost, 1e-12);
    // with: {0, d, 0, d}: median (0 + d)/2 with d = |(14.2,3,2)| − |(14,3,2)|.
    const double d = off.norm() - exact.norm();
    EXPECT_NEAR(s.median_with_radps, 0.5 * d, 1e-12);
    EXPECT_NEAR(s.reduction_pct, 100.0 * (1.0 - 0.5 * d / lost), 1e-9);
}

// The impact window is inclusive at both ends and empty lists are never near.
TEST(SaaveEvalMetrics, NearAnyWindowIsInclusive) {
    const std::vector<std::int64_t> impacts = {100, 500};
    EXPECT_FALSE(near_any({}, 100, 20));
    EXPECT_TRUE(near_any(impacts, 80, 20));
    EXPECT_TRUE(near_any(impacts, 520, 20));
    EXPECT_FALSE(near_any(impacts, 79, 20));
    EXPECT_FALSE(near_any(impacts, 300, 20));
    EXPECT_FALSE(near_any(impacts, 521, 20));
}

}  // namespace
}  // namespace tumble::rigeval
