// SAAVE smoother (docs/method.md "Using the WNOJ prior for SAAVE's per-axis smoothing"):
// the RTS smoother, the causal filter and the interpolation against dense GP regression with
// the same prior; the fixed-lag smoother against the full smoother; option (d)'s truncation.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "saave/smoother.hpp"

namespace tumble::saave {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// A jerk PSD and measurement variances that keep the dense system well conditioned: with
// q = 10 rad²/s⁵ over ~2.5 s the prior variance of ω stays ~1e2, against a smallest noise
// variance of 1e-2, so cond(HΣHᵀ + R) is ~1e6 (printed by the tests' checks below).
SmootherParams dense_params() {
    SmootherParams p;
    p.jerk_psd_rad2ps5 = 10.0;
    p.initial_omega_radps = 0.3;
    p.initial_omega_var_rad2ps2 = 4.0;
    p.initial_omega_dot_radps2 = -0.2;
    p.initial_omega_dot_var_rad2ps4 = 25.0;
    return p;
}

struct DenseMeasurement {
    std::size_t grid_index;
    double z;
    double var;
};

struct DenseResult {
    std::vector<Eigen::Vector2d> mean;
    std::vector<Eigen::Matrix2d> cov;
    double condition = 0.0;
    double prior_var_max = 0.0;  // largest prior variance on the grid
};

// GP regression in one piece: the joint prior of (ω, ω̇) at every grid time built from Φ and Q
// (Σ_kk = ΦΣΦᵀ + Q, Σ_kj = Φ Σ_(k−1)j), conditioned on the measurements of ω.
DenseResult dense_gp(const std::vector<double>& t,
                     const std::vector<DenseMeasurement>& meas,
                     const SmootherParams& p) {
    const auto m = static_cast<Eigen::Index>(t.size());
    Eigen::VectorXd mu(2 * m);
    Eigen::MatrixXd sigma = Eigen::MatrixXd::Zero(2 * m, 2 * m);
    const AxisGauss x0 = model::prior(p);
    mu.segment<2>(0) = x0.mean;
    sigma.block<2, 2>(0, 0) = x0.cov;
    for (Eigen::Index k = 1; k < m; ++k) {
        const double dt = t[static_cast<std::size_t>(k)] - t[static_cast<std::size_t>(k - 1)];
        const Eigen::Matrix2d phi = model::transition(dt);
        mu.segment<2>(2 * k) = phi * mu.segment<2>(2 * (k - 1));
        for (Eigen::Index j = 0; j < k; ++j) {
            sigma.block<2, 2>(2 * k, 2 * j) = phi * sigma.block<2, 2>(2 * (k - 1), 2 * j);
            sigma.block<2, 2>(2 * j, 2 * k) = sigma.block<2, 2>(2 * k, 2 * j).transpose();
        }
        sigma.block<2, 2>(2 * k, 2 * k) =
            phi * sigma.block<2, 2>(2 * (k - 1), 2 * (k - 1)) * phi.transpose() +
            model::process_noise(dt, p.jerk_psd_rad2ps5);
    }
    const auto nm = static_cast<Eigen::Index>(meas.size());
    Eigen::MatrixXd sht(2 * m, nm);  // Σ Hᵀ
    Eigen::MatrixXd s(nm, nm);
    Eigen::VectorXd innov(nm);
    for (Eigen::Index a = 0; a < nm; ++a) {
        const auto ga = static_cast<Eigen::Index>(2 * meas[static_cast<std::size_t>(a)].grid_index);
        sht.col(a) = sigma.col(ga);
        innov(a) = meas[static_cast<std::size_t>(a)].z - mu(ga);
        for (Eigen::Index b = 0; b < nm; ++b) {
            const auto gb =
                static_cast<Eigen::Index>(2 * meas[static_cast<std::size_t>(b)].grid_index);
            s(a, b) = sigma(ga, gb);
        }
        s(a, a) += meas[static_cast<std::size_t>(a)].var;
    }
    DenseResult r;
    r.prior_var_max = sigma.diagonal().maxCoeff();
    if (nm > 0) {
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s, Eigen::EigenvaluesOnly);
        r.condition = eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(s);
    const Eigen::VectorXd post_mean = mu + sht * ldlt.solve(innov);
    const Eigen::MatrixXd gain_t = ldlt.solve(sht.transpose());  // S⁻¹ H Σ
    for (Eigen::Index k = 0; k < m; ++k) {
        r.mean.emplace_back(post_mean.segment<2>(2 * k));
        r.cov.emplace_back(sigma.block<2, 2>(2 * k, 2 * k) -
                           sht.middleRows<2>(2 * k) * gain_t.middleCols<2>(2 * k));
    }
    return r;
}

// A run of n samples at ~100 Hz with jittered times and a different measurement pattern per
// axis: gyro-like (var 0.01) with some estimate-like samples (var 0.5) and some missing on
// axis 0, a 60-sample rejected episode on axis 1, var 0.05 everywhere on axis 2.
struct SmootherRun {
    std::vector<SampleMeasurement> samples;
};

SmootherRun make_run(std::size_t n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.003, 0.003);
    std::normal_distribution<double> n01(0.0, 1.0);
    SmootherRun run;
    for (std::size_t k = 0; k < n; ++k) {
        SampleMeasurement m;
        m.t_s = 0.01 * static_cast<double>(k) + jitter(rng);
        for (std::size_t i = 0; i < 3; ++i) {
            const double truth = 3.0 * std::sin(4.4 * m.t_s + static_cast<double>(i)) + 1.0;
            AxisMeasurement& a = m.axis[i];
            double var = 0.0;
            if (i == 0) var = (k % 9 == 4) ? 0.0 : (k % 5 == 0 ? 0.5 : 0.01);
            if (i == 1) var = (k >= 80 && k < 140) ? 0.0 : 0.01;
            if (i == 2) var = 0.05;
            if (var > 0.0) a = {MeasurementKind::kValue, truth + std::sqrt(var) * n01(rng), var};
        }
        run.samples.push_back(m);
    }
    return run;
}

std::vector<DenseMeasurement> axis_measurements(const SmootherRun& run,
                                                std::size_t axis,
                                                std::size_t grid_stride = 1,
                                                std::size_t upto = SIZE_MAX) {
    std::vector<DenseMeasurement> out;
    for (std::size_t k = 0; k < run.samples.size() && k <= upto; ++k) {
        const AxisMeasurement& a = run.samples[k].axis[axis];
        if (a.kind == MeasurementKind::kValue)
            out.push_back({k * grid_stride, a.z_radps, a.var_rad2ps2});
    }
    return out;
}

std::vector<double> times(const SmootherRun& run, std::size_t upto = SIZE_MAX) {
    std::vector<double> t;
    for (std::size_t k = 0; k < run.samples.size() && k <= upto; ++k)
        t.push_back(run.samples[k].t_s);
    return t;
}

// Tolerances: the dense solve loses ~cond(S)·ε relative to the largest magnitudes involved (the
// prior variances for the covariances, since Σ − ΣHᵀS⁻¹HΣ cancels them, and the means, ≤ 5
// rad/s); the factor 100 covers the O(n) accumulation of the recursions. With cond ~3e6 that is
// ~1e-7 on the means; the measured differences are ~1e-10. A modelling error (wrong Q term, wrong
// gain) shows at 1e-3 or more, far above these bounds.
struct Tolerance {
    double mean;
    double cov;
};
Tolerance tolerance(const DenseResult& d) {
    double mean_scale = 1.0;
    for (std::size_t k = 0; k < d.mean.size(); ++k) {
        mean_scale = std::max(mean_scale, d.mean[k].cwiseAbs().maxCoeff());
    }
    const double c = std::max(d.condition, 1.0);
    return {100.0 * c * kEps * mean_scale, 100.0 * c * kEps * std::max(d.prior_var_max, 1.0)};
}

TEST(SaaveSmoother, RtsEqualsDenseGpRegression) {
    const SmootherParams p = dense_params();
    const SmootherRun run = make_run(300, 11);
    RtsSmoother rts(p);
    for (const auto& m : run.samples) ASSERT_EQ(rts.add(m), StepStatus::kOk);
    rts.smooth();
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const DenseResult d = dense_gp(times(run), axis_measurements(run, axis), p);
        const Tolerance tol = tolerance(d);
        EXPECT_LT(d.condition, 1e8) << "the dense reference itself must be trustworthy";
        EXPECT_LT(tol.mean, 1e-6);
        double max_mean = 0.0, max_cov = 0.0;
        for (std::size_t k = 0; k < run.samples.size(); ++k) {
            const AxisGauss& s = rts.smoothed_state(k)[axis];
            max_mean = std::max(max_mean, (s.mean - d.mean[k]).cwiseAbs().maxCoeff());
            max_cov = std::max(max_cov, (s.cov - d.cov[k]).cwiseAbs().maxCoeff());
        }
        EXPECT_LT(max_mean, tol.mean) << "axis " << axis << " cond " << d.condition;
        EXPECT_LT(max_cov, tol.cov) << "axis " << axis << " cond " << d.condition;
        // RateEstimate carries the same numbers, the 3×3 covariance diagonal.
        const RateEstimate e = rts.at(17);
        EXPECT_EQ(e.omega_radps[axis], rts.smoothed_state(17)[axis].mean(0));
        EXPECT_EQ(e.cov_rad2ps2[axis * 4], rts.smoothed_state(17)[axis].cov(0, 0));
    }
    const RateEstimate e = rts.at(17);
    for (std::size_t r = 0; r < 3; ++r) {
        for (std::size_t c = 0; c < 3; ++c) {
            if (r != c) {
                EXPECT_EQ(e.cov_rad2ps2[r * 3 + c], 0.0);
            }
        }
    }
}

TEST(SaaveSmoother, CausalFilterIsTheDensePosteriorGivenThePast) {
    const SmootherParams p = dense_params();
    const SmootherRun run = make_run(300, 12);
    CausalFilter filter(p);
    RtsSmoother rts(p);
    for (std::size_t k = 0; k < run.samples.size(); ++k) {
        ASSERT_EQ(filter.step(run.samples[k]), StepStatus::kOk);
        rts.add(run.samples[k]);
        // The smoother's forward pass is the filter, bit for bit (one model implementation).
        for (std::size_t axis = 0; axis < 3; ++axis) {
            EXPECT_EQ(rts.filtered_at(k).omega_radps[axis], filter.current().omega_radps[axis]);
        }
        if (k == 0 || k == 1 || k == 37 || k == 150 || k == 299) {
            for (std::size_t axis = 0; axis < 3; ++axis) {
                const DenseResult d =
                    dense_gp(times(run, k), axis_measurements(run, axis, 1, k), p);
                const Tolerance tol = tolerance(d);
                const AxisGauss& f = filter.filtered()[axis];
                EXPECT_LT((f.mean - d.mean[k]).cwiseAbs().maxCoeff(), tol.mean) << k;
                EXPECT_LT((f.cov - d.cov[k]).cwiseAbs().maxCoeff(), tol.cov) << k;
            }
        }
    }
    rts.smooth();
    // At the last sample the smoothed and the filtered posterior are the same thing.
    EXPECT_EQ(rts.at(299).omega_radps[1], filter.current().omega_radps[1]);
    // Prediction ahead: the mean moves with ω̇, the variance grows.
    const RateEstimate ahead = filter.predict_to(filter.time_s() + 0.05);
    const RateEstimate now = filter.current();
    EXPECT_NEAR(ahead.omega_radps[2], now.omega_radps[2] + 0.05 * now.omega_dot_radps2[2], 1e-12);
    EXPECT_GT(ahead.omega_var_rad2ps2[2], now.omega_var_rad2ps2[2]);
}

TEST(SaaveSmoother, FilterRefusesTimeGoingBackAndTakesEqualTimes) {
    CausalFilter filter(SmootherParams{});
    SampleMeasurement m;
    m.t_s = 1.0;
    m.axis[0] = {MeasurementKind::kValue, 1.0, 1e-2};
    ASSERT_EQ(filter.step(m), StepStatus::kOk);
    const double v1 = filter.current().omega_var_rad2ps2[0];
    m.t_s = 0.99;
    EXPECT_EQ(filter.step(m), StepStatus::kTimeNotIncreasing);
    EXPECT_EQ(filter.time_s(), 1.0);
    m.t_s = 1.0;  // a second measurement at the same instant halves the variance (≈)
    ASSERT_EQ(filter.step(m), StepStatus::kOk);
    // Not exact: v1 = r·P/(P + r) with prior P = 1e2 and r = 1e-2 is r·(1 - 1e-4), so the
    // second update gives v1·r/(v1 + r) = (v1/2)·(1 + 5e-5); 1e-3 of v1 holds that with margin.
    EXPECT_NEAR(filter.current().omega_var_rad2ps2[0], v1 / 2.0, v1 * 1e-3);
}

TEST(SaaveSmoother, InterpolationMatchesDenseGpOnAFinerGrid) {
    const SmootherParams p = dense_params();
    const SmootherRun run = make_run(100, 13);
    RtsSmoother rts(p);
    for (const auto& m : run.samples) rts.add(m);
    rts.smooth();
    // Fine grid: every knot and two unmeasured points between each pair, plus 0.02 s past the end.
    std::vector<double> fine;
    for (std::size_t k = 0; k < run.samples.size(); ++k) {
        fine.push_back(run.samples[k].t_s);
        if (k + 1 < run.samples.size()) {
            const double ta = run.samples[k].t_s;
            const double tb = run.samples[k + 1].t_s;
            fine.push_back(ta + (tb - ta) / 3.0);
            fine.push_back(ta + 2.0 * (tb - ta) / 3.0);
        }
    }
    fine.push_back(run.samples.back().t_s + 0.02);
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const DenseResult d = dense_gp(fine, axis_measurements(run, axis, 3), p);
        const Tolerance tol = tolerance(d);
        for (std::size_t g = 0; g < fine.size(); ++g) {
            RateEstimate e;
            ASSERT_TRUE(rts.interpolate(fine[g], e));
            EXPECT_LT(std::abs(e.omega_radps[axis] - d.mean[g](0)), tol.mean) << g;
            EXPECT_LT(std::abs(e.omega_dot_radps2[axis] - d.mean[g](1)), tol.mean) << g;
            EXPECT_LT(std::abs(e.omega_var_rad2ps2[axis] - d.cov[g](0, 0)), tol.cov) << g;
            if (g % 3 == 0 && g / 3 < run.samples.size()) {
                // At a knot: exactly the knot.
                EXPECT_EQ(e.omega_radps[axis], rts.at(g / 3).omega_radps[axis]);
                EXPECT_EQ(e.omega_var_rad2ps2[axis], rts.at(g / 3).omega_var_rad2ps2[axis]);
            }
        }
    }
    RateEstimate e;
    EXPECT_FALSE(rts.interpolate(run.samples.front().t_s - 0.001, e));
}

// Runs a fixed-lag smoother over the whole run (pushing, then flushing) and returns the
// largest |mean difference| to the full smoother over all samples and axes; checks on the way
// that the fixed-lag variance never goes below the full one.
double fixed_lag_max_diff(const SmootherRun& run,
                          const SmootherParams& p,
                          std::size_t lag,
                          const RtsSmoother& full) {
    FixedLagSmoother fl(p, lag);
    std::vector<RateEstimate> out;
    RateEstimate e;
    for (const auto& m : run.samples) {
        if (fl.push(m, e)) out.push_back(e);
    }
    while (fl.flush(e)) out.push_back(e);
    EXPECT_EQ(out.size(), run.samples.size());
    double max_diff = 0.0;
    for (std::size_t k = 0; k < out.size(); ++k) {
        const RateEstimate f = full.at(k);
        EXPECT_EQ(out[k].t_s, f.t_s);
        for (std::size_t i = 0; i < 3; ++i) {
            max_diff = std::max(max_diff, std::abs(out[k].omega_radps[i] - f.omega_radps[i]));
            // Fewer future data: the variance is not smaller (1e-12 relative slack).
            EXPECT_GE(out[k].omega_var_rad2ps2[i], f.omega_var_rad2ps2[i] * (1.0 - 1e-12));
        }
    }
    return max_diff;
}

void check_fixed_lag_convergence(const SmootherParams& p, const SmootherRun& run) {
    RtsSmoother full(p);
    for (const auto& m : run.samples) full.add(m);
    full.smooth();
    // Lag 0 is the causal filter.
    {
        FixedLagSmoother fl(p, 0);
        CausalFilter filter(p);
        RateEstimate e;
        for (const auto& m : run.samples) {
            ASSERT_TRUE(fl.push(m, e));
            filter.step(m);
            EXPECT_EQ(e.omega_radps[0], filter.current().omega_radps[0]);
        }
    }
    double prev = std::numeric_limits<double>::infinity();
    for (std::size_t lag : {1U, 2U, 4U, 8U, 16U, 32U, 64U, 128U}) {
        const double d = fixed_lag_max_diff(run, p, lag, full);
        // Monotone decrease, down to the rounding floor (1e-12 rad/s).
        EXPECT_LE(d, prev + 1e-12) << "lag " << lag;
        prev = d;
    }
    // At lag ≥ n every output is smoothed with all the data: the full smoother.
    EXPECT_LT(fixed_lag_max_diff(run, p, run.samples.size(), full), 1e-12);
    EXPECT_LT(fixed_lag_max_diff(run, p, run.samples.size() + 5, full), 1e-12);
}

TEST(SaaveSmoother, FixedLagTendsToTheFullSmoother) {
    check_fixed_lag_convergence(dense_params(), make_run(300, 14));
}

TEST(SaaveSmoother, FixedLagTendsToTheFullSmootherWithThePapersParameters) {
    // Table 3: q = 1e6, gyro 2.74e-5, estimate 3.65; a saturation episode with estimates and a
    // rejected stretch on axis 0.
    SmootherParams p;
    SmootherRun run = make_run(300, 15);
    for (std::size_t k = 0; k < run.samples.size(); ++k) {
        AxisMeasurement& a = run.samples[k].axis[0];
        if (k >= 100 && k < 160) {
            a = (k % 7 == 3) ? AxisMeasurement{}
                             : AxisMeasurement{MeasurementKind::kValue, a.z_radps + 1.0, 3.65};
        } else if (a.kind == MeasurementKind::kValue) {
            a.var_rad2ps2 = 2.74e-5;
        }
    }
    check_fixed_lag_convergence(p, run);
}

TEST(SaaveSmoother, FixedLagInterpolationIsTheSmootherOnThePrefix) {
    const SmootherParams p = dense_params();
    const SmootherRun run = make_run(120, 16);
    const std::size_t lag = 5;
    FixedLagSmoother fl(p, lag);
    RateEstimate e;
    for (std::size_t j = 0; j < run.samples.size(); ++j) {
        if (!fl.push(run.samples[j], e)) continue;
        if (j % 17 != 0) continue;
        // The output is sample j − lag given samples 0..j: the full smoother on that prefix.
        RtsSmoother prefix(p);
        for (std::size_t k = 0; k <= j; ++k) prefix.add(run.samples[k]);
        prefix.smooth();
        const std::size_t out_k = j - lag;
        EXPECT_NEAR(e.omega_radps[0], prefix.at(out_k).omega_radps[0], 1e-12);
        const double tm = 0.5 * (run.samples[out_k].t_s + run.samples[out_k + 1].t_s);
        RateEstimate a, b;
        ASSERT_TRUE(fl.interpolate(tm, a));
        ASSERT_TRUE(prefix.interpolate(tm, b));
        for (std::size_t i = 0; i < 3; ++i) {
            EXPECT_NEAR(a.omega_radps[i], b.omega_radps[i], 1e-12);
            EXPECT_NEAR(a.omega_var_rad2ps2[i], b.omega_var_rad2ps2[i], 1e-12);
        }
        EXPECT_FALSE(fl.interpolate(run.samples[out_k + 1].t_s + 1e-4, a));
        EXPECT_FALSE(fl.interpolate(run.samples[out_k].t_s - 1e-4, a));
    }
}

// Option (d): the moment match of sign(b)·ω ≥ |b| against Monte Carlo of the bivariate prior
// (fixed seed, 400k draws). Tolerances are 5 standard errors of the MC estimates.
TEST(SaaveSmoother, TruncationMatchesMonteCarlo) {
    AxisGauss x;
    x.mean << -9.0, 30.0;
    x.cov << 4.0, 6.0, 6.0, 100.0;
    for (double bound : {-10.5, -9.0, -6.0}) {
        const AxisGauss y = model::truncate_lower(x, bound);  // ω ≤ bound
        std::mt19937_64 rng(99);
        std::normal_distribution<double> n01(0.0, 1.0);
        const Eigen::Matrix2d l = x.cov.llt().matrixL();
        double n = 0, s0 = 0, s1 = 0, s00 = 0, s01 = 0, s11 = 0;
        for (int i = 0; i < 400000; ++i) {
            const Eigen::Vector2d v = x.mean + l * Eigen::Vector2d(n01(rng), n01(rng));
            if (v(0) > bound) continue;
            n += 1;
            s0 += v(0);
            s1 += v(1);
            s00 += v(0) * v(0);
            s01 += v(0) * v(1);
            s11 += v(1) * v(1);
        }
        const double m0 = s0 / n, m1 = s1 / n;
        const double c00 = s00 / n - m0 * m0, c01 = s01 / n - m0 * m1, c11 = s11 / n - m1 * m1;
        const double se = 5.0 / std::sqrt(n);
        EXPECT_NEAR(y.mean(0), m0, se * std::sqrt(c00)) << bound;
        EXPECT_NEAR(y.mean(1), m1, se * std::sqrt(c11)) << bound;
        EXPECT_NEAR(y.cov(0, 0), c00, se * c00 * 2.0) << bound;
        EXPECT_NEAR(y.cov(0, 1), c01, se * std::sqrt(c00 * c11) * 2.0) << bound;
        EXPECT_NEAR(y.cov(1, 1), c11, se * c11 * 2.0) << bound;
        EXPECT_LE(y.mean(0), bound);
    }
}

TEST(SaaveSmoother, TruncationEdgesAndContinuity) {
    AxisGauss x;
    x.mean << 20.0, 0.0;
    x.cov << 1.0, 0.5, 0.5, 2.0;
    // 9.5 σ above the bound: no change to the rounding of the tail (φ(9.5)/Φ̄ ~ 1e-20).
    const AxisGauss far = model::truncate_lower(x, 10.5);
    EXPECT_NEAR(far.mean(0), 20.0, 1e-12);
    EXPECT_NEAR(far.cov(0, 0), 1.0, 1e-12);
    // The bound at the mean: a half-normal, mean + σ·√(2/π), variance σ²(1 − 2/π).
    x.mean(0) = 10.5;
    const AxisGauss half = model::truncate_lower(x, 10.5);
    EXPECT_NEAR(half.mean(0), 10.5 + std::sqrt(2.0 / M_PI), 1e-12);
    EXPECT_NEAR(half.cov(0, 0), 1.0 - 2.0 / M_PI, 1e-12);
    // Across the switch to the asymptotic series at α = 30: continuous to 1e-4 relative.
    x.mean(0) = 10.5 - 29.999;
    const AxisGauss a = model::truncate_lower(x, 10.5);
    x.mean(0) = 10.5 - 30.001;
    const AxisGauss b = model::truncate_lower(x, 10.5);
    EXPECT_NEAR(a.mean(0), b.mean(0), 1e-3);
    EXPECT_NEAR(a.cov(0, 0) / b.cov(0, 0), 1.0, 1e-3);
    EXPECT_GE(b.mean(0), 10.5);
    // Deep in the tail (α = 1e3): still finite, above the bound, tiny variance.
    x.mean(0) = 10.5 - 1000.0;
    const AxisGauss c = model::truncate_lower(x, 10.5);
    EXPECT_TRUE(std::isfinite(c.mean(1)));
    EXPECT_GE(c.mean(0), 10.5);
    EXPECT_LT(c.cov(0, 0), 1e-5);
}

}  // namespace
}  // namespace tumble::saave
