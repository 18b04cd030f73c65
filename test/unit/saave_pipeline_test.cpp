// The per-sample SAAVE pipeline rigd runs (detector + estimator + causal filter): end to end on
// a synthetic tumble through saturation, its counters, option (d), and zero allocation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "saave/pipeline.hpp"

namespace tumble::saave {
namespace {

const Eigen::Vector3d kLeverArm_m(-0.022, -0.085, 0.055);

PipelineParams rig_params() {
    PipelineParams p;
    p.imu.lever_arm_imu_m = {kLeverArm_m.x(), kLeverArm_m.y(), kLeverArm_m.z()};
    return p;
}

struct Truth {
    std::vector<PipelineInput> in;
    std::vector<Eigen::Vector3d> omega;
};

// 100 Hz, 3 s, free fall about a fixed axis: |ω| ramps 2 → 17 rad/s over 1 s, holds 1 s, ramps
// down. ã = ω×(ω×t) + ω̇×t plus MTi-30 noise; the x gyro clips at 10.5 rad/s.
Truth tumble(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double sa =
        std::sqrt(discrete_variance_from_density(kMti30AccelDensity_mps2_sqrthz, 100.0));
    const double sg =
        std::sqrt(discrete_variance_from_density(kMti30GyroDensity_radps_sqrthz, 100.0));
    const Eigen::Vector3d e = Eigen::Vector3d(5.0, 1.0, -0.7).normalized();
    Truth tr;
    for (int k = 0; k < 300; ++k) {
        const double t = 0.01 * k;
        double mag = 17.0, mag_dot = 0.0;
        if (t < 1.0) {
            mag = 2.0 + 15.0 * t;
            mag_dot = 15.0;
        } else if (t >= 2.0) {
            mag = 17.0 - 15.0 * (t - 2.0);
            mag_dot = -15.0;
        }
        const Eigen::Vector3d w = mag * e;
        const Eigen::Vector3d a = w.cross(w.cross(kLeverArm_m)) + (mag_dot * e).cross(kLeverArm_m);
        PipelineInput in;
        in.t_s = 1000.0 + t;
        for (std::size_t i = 0; i < 3; ++i) {
            const auto ii = static_cast<Eigen::Index>(i);
            in.accel_mps2[i] = a[ii] + sa * n01(rng);
            const double g = w[ii] + sg * n01(rng);
            in.gyro_radps[i] = std::clamp(g, -10.5, 10.5);
            in.gyro_clip[i] = std::abs(g) >= 10.5;
        }
        tr.in.push_back(in);
        tr.omega.push_back(w);
    }
    return tr;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

TEST(SaavePipeline, RecoversTheSaturatedAxisThroughATumble) {
    const Truth tr = tumble(1);
    Pipeline pipe(rig_params());
    std::vector<double> err_saave, err_clipped;
    for (std::size_t k = 0; k < tr.in.size(); ++k) {
        PipelineOutput out;
        ASSERT_EQ(pipe.step(tr.in[k], out), PipelineStatus::kOk);
        if (!out.saturated[0]) continue;
        EXPECT_EQ(out.reason, RejectReason::kNone) << k;
        EXPECT_EQ(out.source[0], AxisSource::kEstimate);
        err_saave.push_back(std::abs(out.omega_radps[0] - tr.omega[k].x()));
        err_clipped.push_back(std::abs(tr.in[k].gyro_radps[0] - tr.omega[k].x()));
        // The filter's own σ (≥ 0.3 rad/s with an estimate variance of 3.65) covers its error.
        EXPECT_LT(std::abs(out.omega_radps[0] - tr.omega[k].x()),
                  3.0 * std::sqrt(out.cov_rad2ps2[0]))
            << k;
    }
    ASSERT_GT(err_saave.size(), 100U);
    // The paper's figure of merit (§6.2): median error over saturated samples, here ~1e-2
    // against ~5 rad/s of clipping (a > 95 % reduction; the paper measured 83.4 % on real
    // tumbles with collisions).
    EXPECT_LT(median(err_saave), 0.05 * median(err_clipped));
    const PipelineCounters& c = pipe.counters();
    EXPECT_EQ(c.samples, 300U);
    EXPECT_EQ(c.saturated_samples, err_saave.size());
    EXPECT_EQ(c.estimates, err_saave.size());
    EXPECT_EQ(pipe.episodes().episodes(0), 1U);
}

TEST(SaavePipeline, CountsEveryFailureClass) {
    Truth tr = tumble(2);
    Pipeline pipe(rig_params());
    tr.in[150].accel_clip[1] = true;                                      // saturated and clipped
    tr.in[160].gyro_radps[2] = std::numeric_limits<double>::quiet_NaN();  // dropped
    tr.in[170].t_s = tr.in[168].t_s;                                      // back in time: dropped
    PipelineOutput out;
    for (std::size_t k = 0; k < tr.in.size(); ++k) {
        const PipelineStatus st = pipe.step(tr.in[k], out);
        if (k == 150) {
            EXPECT_EQ(st, PipelineStatus::kOk);
            EXPECT_EQ(out.reason, RejectReason::kAccelClipped);
            EXPECT_EQ(out.source[0], AxisSource::kRejected);
        }
        if (k == 160) {
            EXPECT_EQ(st, PipelineStatus::kNonFinite);
        }
        if (k == 170) {
            EXPECT_EQ(st, PipelineStatus::kTimeNotIncreasing);
        }
    }
    const PipelineCounters& c = pipe.counters();
    EXPECT_EQ(c.samples, 298U);
    EXPECT_EQ(c.nonfinite_inputs, 1U);
    EXPECT_EQ(c.time_errors, 1U);
    EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kAccelClipped)], 1U);
    EXPECT_EQ(c.estimates + 1U, c.saturated_samples);
}

TEST(SaavePipeline, OptionDKeepsRejectedAxesAboveTheSaturationPoint) {
    const Truth tr = tumble(3);
    PipelineParams p;  // lever arm not configured and fixed: every estimate is rejected
    p.lever_arm_mode = LeverArmMode::kFixed;
    Pipeline without(p);
    p.lower_bound_when_rejected = true;
    Pipeline with(p);
    double worst_with = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < tr.in.size(); ++k) {
        PipelineOutput a, b;
        with.step(tr.in[k], a);
        without.step(tr.in[k], b);
        if (!a.saturated[0]) continue;
        EXPECT_EQ(a.reason, RejectReason::kDegenerateLeverArm);
        worst_with = std::min(worst_with, a.omega_radps[0]);
        // Truncation never increases the covariance (P' = P + c cᵀ(v' − P₀₀)/P₀₀², v' ≤ P₀₀)
        // and the prediction is monotone in P, so by induction the variance with (d) is at most
        // the predict-only one. (A one-sided bound does not bound it: both grow in a long
        // rejected stretch.) Slack 1e-9 relative for rounding.
        EXPECT_LE(a.cov_rad2ps2[0], b.cov_rad2ps2[0] * (1.0 + 1e-9)) << k;
    }
    // Moment-matched truncation: the mean is strictly above the bound.
    EXPECT_GT(worst_with, 10.5);
    EXPECT_EQ(
        without.counters().rejected[static_cast<std::size_t>(RejectReason::kDegenerateLeverArm)],
        without.counters().saturated_samples);
}

TEST(SaavePipeline, MeasurementMapping) {
    PipelineParams p = rig_params();
    EstimatorResult r;
    r.omega_radps = {12.0, 3.0, -10.5};
    r.source = {AxisSource::kEstimate, AxisSource::kGyro, AxisSource::kRejected};
    r.var_rad2ps2 = {0.04, 0.0, 0.0};
    const SampleMeasurement m = make_measurement(2.0, r, {10.5, 3.0, -10.5}, p);
    EXPECT_EQ(m.t_s, 2.0);
    EXPECT_EQ(m.axis[0].kind, MeasurementKind::kValue);
    EXPECT_EQ(m.axis[0].var_rad2ps2, 0.04);  // the estimate's own variance
    p.estimator.options.per_sample_variance = false;
    EXPECT_EQ(make_measurement(2.0, r, {10.5, 3.0, -10.5}, p).axis[0].var_rad2ps2, 3.65);
    EXPECT_EQ(m.axis[1].var_rad2ps2, 2.74e-5);
    EXPECT_EQ(m.axis[2].kind, MeasurementKind::kNone);
    p.lower_bound_when_rejected = true;
    const SampleMeasurement m2 = make_measurement(2.0, r, {10.5, 3.0, -10.5}, p);
    EXPECT_EQ(m2.axis[2].kind, MeasurementKind::kLowerBound);
    EXPECT_EQ(m2.axis[2].z_radps, -10.5);
}

TEST(SaavePipeline, RealTimePathDoesNotAllocate) {
    const Truth tr = tumble(4);
    PipelineParams p = rig_params();
    p.estimator.options = {true, true, true, true};  // every option on: every branch runs
    p.lower_bound_when_rejected = true;
    Pipeline pipe(p);
    FixedLagSmoother lagged(p.smoother, 25);
    PipelineOutput out;
    RateEstimate lag_out;
    std::uint64_t steps = 0;
    const std::uint64_t before = tumble::test::allocations();
    for (int rep = 0; rep < 10; ++rep) {
        for (const PipelineInput& in0 : tr.in) {
            PipelineInput in = in0;
            in.t_s += 3.0 * rep;
            pipe.step(in, out);
            lagged.push(make_measurement(in.t_s, EstimatorResult{}, in.gyro_radps, p), lag_out);
            ++steps;
        }
    }
    const std::uint64_t after = tumble::test::allocations();
    EXPECT_EQ(after - before, 0U) << "over " << steps << " samples";
    EXPECT_EQ(pipe.counters().samples, steps);
    // The counter does see allocations (the check above could not pass vacuously).
    std::vector<int> probe(4, 1);
    EXPECT_EQ(probe.size(), 4U);
    EXPECT_GE(tumble::test::allocations() - after, 1U);
}

}  // namespace
}  // namespace tumble::saave
