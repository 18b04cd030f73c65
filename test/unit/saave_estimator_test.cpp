// SAAVE estimator (paper §3.1, Eqs. 1-6), its rejection rules and options (a)-(c), and the
// flight/contact classifier.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "saave/estimator.hpp"
#include "saave/params.hpp"

namespace tumble::saave {
namespace {

const Eigen::Vector3d kLeverArm_m(-0.022, -0.085, 0.055);  // the prototype's rig (docs/method.md)
constexpr double kSat_radps = 10.5;
// MTi-30 noise at 100 Hz: σ = N·√f_s (params.hpp).
const double kSigmaAccel_mps2 =
    std::sqrt(discrete_variance_from_density(kMti30AccelDensity_mps2_sqrthz, 100.0));
const double kSigmaGyro_radps =
    std::sqrt(discrete_variance_from_density(kMti30GyroDensity_radps_sqrthz, 100.0));

ImuParams rig_imu() {
    ImuParams imu;
    imu.lever_arm_imu_m = {kLeverArm_m.x(), kLeverArm_m.y(), kLeverArm_m.z()};
    return imu;
}

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Free fall about a fixed axis through the COM at constant ω: ã = ω×(ω×t) (Eq. 3 with ω̇ = 0).
Eigen::Vector3d centripetal(const Eigen::Vector3d& w, const Eigen::Vector3d& t = kLeverArm_m) {
    return w.cross(w.cross(t));
}

// The clipped reading of ω: every axis beyond the saturation point reads ±10.5.
EstimatorInput clipped_input(const Eigen::Vector3d& w_true, const Eigen::Vector3d& accel) {
    EstimatorInput in;
    for (int i = 0; i < 3; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const bool clip = std::abs(w_true[i]) >= kSat_radps;
        in.saturated[u] = clip;
        in.gyro_radps[u] = clip ? std::copysign(kSat_radps, w_true[i]) : w_true[i];
    }
    in.accel_mps2 = arr(accel);
    return in;
}

// Expected error of Eq. 6 for saturated axis k (first order): ω_k² = a_c/|r| − Σ ω_j², so
// δω_k = (δa_c/|r| − 2 Σ ω_j δω_j)/(2 ω_k), with δa_c ~ N(0, σ_a²) (isotropic noise projected
// on r̂) and δω_j ~ N(0, σ_g²) on the unsaturated axes.
double predicted_sigma(const Eigen::Vector3d& w, int k) {
    const Eigen::Vector3d e = w.normalized();
    const double r = (kLeverArm_m - kLeverArm_m.dot(e) * e).norm();
    double others_sq = 0.0;
    for (int j = 0; j < 3; ++j) {
        if (j != k) others_sq += w[j] * w[j];
    }
    const double wk = std::abs(w[k]);
    const double accel_part = kSigmaAccel_mps2 / (2.0 * wk * r);
    const double gyro_part = std::sqrt(others_sq) * kSigmaGyro_radps / wk;
    return std::hypot(accel_part, gyro_part);
}

struct SpinCase {
    Eigen::Vector3d w_radps;
    int saturated_axis;
};

class SpinRecovery : public ::testing::TestWithParam<SpinCase> {};

// With the true axis (Assumption 3 exactly), the estimate's error is the accelerometer and
// gyro noise propagated through Eq. 6. 2000 samples: the RMS of a normal sample is within
// ±1/√(2N) = 1.6 % of σ per standard error, so [0.9, 1.1]·σ is a > 6-standard-error band; the
// largest of 2000 |z| exceeds 5 with probability ~1e-3 per test.
TEST_P(SpinRecovery, RecoversTrueRateToTheNoiseLevelWithTheTrueAxis) {
    const SpinCase c = GetParam();
    Estimator est(rig_imu(), EstimatorParams{});
    std::mt19937_64 rng(20240513);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double sigma = predicted_sigma(c.w_radps, c.saturated_axis);
    double sum_sq = 0.0, max_abs = 0.0;
    const int n = 2000;
    for (int s = 0; s < n; ++s) {
        Eigen::Vector3d a = centripetal(c.w_radps);
        for (int i = 0; i < 3; ++i) a[i] += kSigmaAccel_mps2 * n01(rng);
        EstimatorInput in = clipped_input(c.w_radps, a);
        for (std::size_t i = 0; i < 3; ++i) {
            if (!in.saturated[i]) in.gyro_radps[i] += kSigmaGyro_radps * n01(rng);
        }
        est.set_axis(c.w_radps);
        const EstimatorResult r = est.estimate(in);
        ASSERT_EQ(r.reason, RejectReason::kNone);
        const auto k = static_cast<std::size_t>(c.saturated_axis);
        ASSERT_EQ(r.source[k], AxisSource::kEstimate);
        const double err = r.omega_radps[k] - c.w_radps[c.saturated_axis];
        sum_sq += err * err;
        max_abs = std::max(max_abs, std::abs(err));
        for (std::size_t i = 0; i < 3; ++i) {
            if (i != k) {
                EXPECT_EQ(r.source[i], AxisSource::kGyro);
            }
        }
    }
    const double rms = std::sqrt(sum_sq / n);
    EXPECT_GT(rms, 0.9 * sigma);
    EXPECT_LT(rms, 1.1 * sigma);
    EXPECT_LT(max_abs, 5.0 * sigma);
    // The scale of the figure: a few mrad/s, against 1.5-8.5 rad/s of clipping error.
    EXPECT_LT(sigma, 0.01);
}

// The estimator's own axis (from its previous estimate): the axis error feeds back through
// |r| (first order: δ|r|/|r| = −(t·e)(r̂·δe)/|r|), which stays bounded. 5000 samples, bound
// 8 σ of the direct error and no drift of the mean (|mean| < 0.5 σ: its standard error with
// the correlated feedback is < 0.05 σ).
TEST_P(SpinRecovery, OwnAxisFeedbackStaysAtTheNoiseLevel) {
    const SpinCase c = GetParam();
    Estimator est(rig_imu(), EstimatorParams{});
    est.set_axis(c.w_radps);  // seeded once, then self-propagated
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double sigma = predicted_sigma(c.w_radps, c.saturated_axis);
    const auto k = static_cast<std::size_t>(c.saturated_axis);
    double sum = 0.0, max_abs = 0.0;
    const int n = 5000;
    for (int s = 0; s < n; ++s) {
        Eigen::Vector3d a = centripetal(c.w_radps);
        for (int i = 0; i < 3; ++i) a[i] += kSigmaAccel_mps2 * n01(rng);
        EstimatorInput in = clipped_input(c.w_radps, a);
        for (std::size_t i = 0; i < 3; ++i) {
            if (!in.saturated[i]) in.gyro_radps[i] += kSigmaGyro_radps * n01(rng);
        }
        const EstimatorResult r = est.estimate(in);
        ASSERT_EQ(r.reason, RejectReason::kNone) << "sample " << s;
        const double err = r.omega_radps[k] - c.w_radps[c.saturated_axis];
        sum += err;
        max_abs = std::max(max_abs, std::abs(err));
    }
    EXPECT_LT(max_abs, 8.0 * sigma);
    EXPECT_LT(std::abs(sum / n), 0.5 * sigma);
    EXPECT_LT((est.axis() - c.w_radps.normalized()).norm(), 0.01);
}

INSTANTIATE_TEST_SUITE_P(TumblingRates,
                         SpinRecovery,
                         ::testing::Values(SpinCase{{12.0, 3.0, -2.0}, 0},
                                           SpinCase{{15.0, 3.0, -2.0}, 0},
                                           SpinCase{{-19.0, -1.5, 4.0}, 0},
                                           SpinCase{{2.0, 16.0, -3.0}, 1},
                                           SpinCase{{-4.0, 2.5, -13.5}, 2}));

// A plain fixture for the rules: noise-free free fall unless the test says otherwise.
class EstimatorRules : public ::testing::Test {
  protected:
    EstimatorParams params;
    const Eigen::Vector3d w{15.0, 3.0, -2.0};
    EstimatorResult run(Estimator& est, const EstimatorInput& in) { return est.estimate(in); }
};

TEST_F(EstimatorRules, NoSaturationPassesTheGyroAndLearnsTheAxis) {
    Estimator est(rig_imu(), params);
    const Eigen::Vector3d w_low(3.0, -4.0, 1.0);
    const EstimatorResult r = est.estimate(clipped_input(w_low, centripetal(w_low)));
    EXPECT_EQ(r.reason, RejectReason::kNone);
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(r.source[i], AxisSource::kGyro);
        EXPECT_EQ(r.omega_radps[i], w_low[static_cast<Eigen::Index>(i)]);
    }
    ASSERT_TRUE(est.has_axis());
    EXPECT_NEAR((est.axis() - w_low.normalized()).norm(), 0.0, 1e-15);
}

TEST_F(EstimatorRules, SlowRatesDoNotSetTheAxis) {
    Estimator est(rig_imu(), params);
    const Eigen::Vector3d w_slow(0.1, -0.2, 0.1);  // |ω| = 0.24 < min_axis_rate 0.5
    est.estimate(clipped_input(w_slow, centripetal(w_slow)));
    EXPECT_FALSE(est.has_axis());
}

TEST_F(EstimatorRules, NoPreviousAxisIsRejected) {
    Estimator est(rig_imu(), params);
    const EstimatorResult r = est.estimate(clipped_input(w, centripetal(w)));
    EXPECT_EQ(r.reason, RejectReason::kNoAxis);
    EXPECT_EQ(r.source[0], AxisSource::kRejected);
    EXPECT_EQ(r.omega_radps[0], kSat_radps);  // the clipped reading is passed on
    EXPECT_EQ(r.source[1], AxisSource::kGyro);
    EXPECT_FALSE(est.has_axis());  // a rejected sample does not set the axis
}

TEST_F(EstimatorRules, AxisFromReadingWhenNoneOption) {
    params.options.axis_from_reading_when_none = true;
    Estimator est(rig_imu(), params);
    const EstimatorResult r = est.estimate(clipped_input(w, centripetal(w)));
    ASSERT_EQ(r.reason, RejectReason::kNone);
    // The clipped reading's direction (10.5, 3, −2) is 0.27 rad off the axis (15, 3, −2): the
    // estimate is rough (error well above the noise) but formed and above the clip.
    EXPECT_GE(r.omega_radps[0], kSat_radps);
    EXPECT_LT(std::abs(r.omega_radps[0] - 15.0), 3.0);
    EXPECT_TRUE(est.has_axis());
}

TEST_F(EstimatorRules, ZeroLeverArmIsDegenerate) {
    Estimator est(ImuParams{}, params);  // default: lever arm not configured (zero)
    est.set_axis(w);
    EXPECT_EQ(est.estimate(clipped_input(w, centripetal(w))).reason,
              RejectReason::kDegenerateLeverArm);
}

TEST_F(EstimatorRules, LeverArmParallelToTheAxisIsDegenerate) {
    ImuParams imu;
    const Eigen::Vector3d t = 0.1 * w.normalized();  // the IMU on the rotation axis
    imu.lever_arm_imu_m = arr(t);
    Estimator est(imu, params);
    est.set_axis(w);
    EXPECT_EQ(est.estimate(clipped_input(w, centripetal(w, t))).reason,
              RejectReason::kDegenerateLeverArm);
    // Just off the axis by more than min_lever_arm_m (0.01 m): accepted and exact (noise-free).
    const Eigen::Vector3d perp = w.normalized().cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d t2 = t + 0.012 * perp;
    imu.lever_arm_imu_m = arr(t2);
    Estimator est2(imu, params);
    est2.set_axis(w);
    const EstimatorResult r = est2.estimate(clipped_input(w, centripetal(w, t2)));
    ASSERT_EQ(r.reason, RejectReason::kNone);
    EXPECT_NEAR(r.omega_radps[0], 15.0, 1e-9);
}

TEST_F(EstimatorRules, AccelerometerClippingIsRejected) {
    Estimator est(rig_imu(), params);
    est.set_axis(w);
    EstimatorInput in = clipped_input(w, centripetal(w));
    in.accel_clipped = true;
    EXPECT_EQ(est.estimate(in).reason, RejectReason::kAccelClipped);
}

TEST_F(EstimatorRules, NegativeRadicandIsRejectedAndKeepsTheAxis) {
    Estimator est(rig_imu(), params);
    est.set_axis(w);
    // Unsaturated axes larger than the centripetal |ω|²: 0 − 3² − 2² < 0.
    EstimatorInput in = clipped_input(w, Eigen::Vector3d::Zero());
    const EstimatorResult r = est.estimate(in);
    EXPECT_EQ(r.reason, RejectReason::kNegativeRadicand);
    EXPECT_EQ(r.source[0], AxisSource::kRejected);
    EXPECT_NEAR((est.axis() - w.normalized()).norm(), 0.0, 1e-15);
    // An accelerometer pointing away from the axis (ã·−r̂ < 0) is negative too.
    EXPECT_EQ(est.estimate(clipped_input(w, -centripetal(w))).reason,
              RejectReason::kNegativeRadicand);
}

TEST_F(EstimatorRules, EstimateIsFlooredAtTheSaturationPointWithTheReadingsSign) {
    Estimator est(rig_imu(), params);
    // True rate −10.2 rad/s but the device flags clipping: Eq. 6 gives 10.2 < 10.5.
    const Eigen::Vector3d w_true(-10.2, 3.0, -2.0);
    est.set_axis(w_true);
    EstimatorInput in = clipped_input(w_true, centripetal(w_true));
    in.saturated[0] = true;
    in.gyro_radps[0] = -kSat_radps;
    const EstimatorResult r = est.estimate(in);
    ASSERT_EQ(r.reason, RejectReason::kNone);
    EXPECT_EQ(r.omega_radps[0], -kSat_radps);
}

TEST_F(EstimatorRules, NegativeReadingGivesNegativeEstimate) {
    Estimator est(rig_imu(), params);
    const Eigen::Vector3d w_neg(-17.0, 3.0, -2.0);
    est.set_axis(w_neg);
    const EstimatorResult r = est.estimate(clipped_input(w_neg, centripetal(w_neg)));
    ASSERT_EQ(r.reason, RejectReason::kNone);
    EXPECT_NEAR(r.omega_radps[0], -17.0, 1e-9);  // noise-free: exact to rounding
    EXPECT_NEAR(r.omega_sq_rad2ps2, w_neg.squaredNorm(), 1e-9);
}

TEST_F(EstimatorRules, TwoAxesWithoutAndWithOptionA) {
    const Eigen::Vector3d w2(14.0, -12.0, 3.0);
    {
        Estimator est(rig_imu(), params);
        est.set_axis(w2);
        EXPECT_EQ(est.estimate(clipped_input(w2, centripetal(w2))).reason,
                  RejectReason::kTwoAxesSaturated);
    }
    params.options.multi_axis_from_prior = true;
    Estimator est(rig_imu(), params);
    est.set_axis(w2);
    const EstimatorResult r = est.estimate(clipped_input(w2, centripetal(w2)));
    ASSERT_EQ(r.reason, RejectReason::kNone);
    // Noise-free with the true axis, the split along e is exact.
    EXPECT_NEAR(r.omega_radps[0], 14.0, 1e-9);
    EXPECT_NEAR(r.omega_radps[1], -12.0, 1e-9);
    EXPECT_EQ(r.omega_radps[2], 3.0);
    EXPECT_EQ(r.source[0], AxisSource::kEstimate);
    EXPECT_EQ(r.source[1], AxisSource::kEstimate);
    EXPECT_EQ(r.source[2], AxisSource::kGyro);
}

TEST_F(EstimatorRules, AllAxesWithoutAndWithOptionA) {
    const Eigen::Vector3d w3(15.0, -13.0, 12.0);
    {
        Estimator est(rig_imu(), params);
        est.set_axis(w3);
        EXPECT_EQ(est.estimate(clipped_input(w3, centripetal(w3))).reason,
                  RejectReason::kAllAxesSaturated);
    }
    params.options.multi_axis_from_prior = true;
    Estimator est(rig_imu(), params);
    est.set_axis(w3);
    const EstimatorResult r = est.estimate(clipped_input(w3, centripetal(w3)));
    ASSERT_EQ(r.reason, RejectReason::kNone);
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_NEAR(r.omega_radps[i], w3[static_cast<Eigen::Index>(i)], 1e-9);
    }
}

TEST_F(EstimatorRules, OptionAWithNoAxisShareOnTheClippedAxesIsDegenerate) {
    params.options.multi_axis_from_prior = true;
    Estimator est(rig_imu(), params);
    const Eigen::Vector3d w_true(12.0, 11.0, 1.0);
    est.set_axis(Eigen::Vector3d::UnitZ());  // a stale axis with no x/y share
    EXPECT_EQ(est.estimate(clipped_input(w_true, centripetal(w_true))).reason,
              RejectReason::kDegenerateAxis);
}

TEST_F(EstimatorRules, OptionCRejectsLargeTangentialAcceleration) {
    // Angular acceleration about the axis adds ω̇×r, orthogonal to the centripetal part.
    const Eigen::Vector3d e = w.normalized();
    const Eigen::Vector3d r = kLeverArm_m - kLeverArm_m.dot(e) * e;
    const Eigen::Vector3d a = centripetal(w) + (400.0 * e).cross(r);  // 400 rad/s²
    {
        Estimator est(rig_imu(), params);  // off: accepted, and Eq. 5 ignores the tangential
        est.set_axis(w);
        const EstimatorResult res = est.estimate(clipped_input(w, a));
        ASSERT_EQ(res.reason, RejectReason::kNone);
        EXPECT_NEAR(res.omega_radps[0], 15.0, 1e-9);
        EXPECT_NEAR(std::abs(res.tangential_mps2), 400.0 * r.norm(), 1e-9);
    }
    params.options.tangential_check = true;
    Estimator est(rig_imu(), params);
    est.set_axis(w);
    EXPECT_EQ(est.estimate(clipped_input(w, a)).reason, RejectReason::kTangentialInconsistent);
    // Small angular acceleration (20 rad/s²: 1.9 m/s² against 22 m/s² centripetal) passes.
    const Eigen::Vector3d a_small = centripetal(w) + (20.0 * e).cross(r);
    EXPECT_EQ(est.estimate(clipped_input(w, a_small)).reason, RejectReason::kNone);
}

TEST(FlightClassifier, HysteresisAndRunLengths) {
    FlightClassifierParams p;  // below 0.3 g for 3 samples: flight; above 0.6 g once: contact
    FlightClassifier fc(p);
    EXPECT_FALSE(fc.in_flight());
    EXPECT_FALSE(fc.update(0.5));
    EXPECT_FALSE(fc.update(0.5));
    EXPECT_FALSE(fc.update(4.0));  // dead band (0.3 g = 2.94, 0.6 g = 5.88) breaks the run
    EXPECT_FALSE(fc.update(0.5));
    EXPECT_FALSE(fc.update(0.5));
    EXPECT_TRUE(fc.update(0.5));
    EXPECT_TRUE(fc.update(4.0));   // dead band holds flight
    EXPECT_FALSE(fc.update(9.8));  // one sample above 0.6 g: contact
    EXPECT_FALSE(fc.update(4.0));
}

TEST_F(EstimatorRules, OptionBGatesOnContact) {
    const Eigen::Vector3d gravity_reaction(0.0, 0.0, 9.81);  // the ground pushes: ã ∋ −g
    params.options.flight_gate = true;
    Estimator est(rig_imu(), params);
    est.set_axis(w);
    // Starts in contact: the first free-fall samples are rejected until three in a row.
    EXPECT_EQ(est.estimate(clipped_input(w, centripetal(w))).reason, RejectReason::kContact);
    EXPECT_EQ(est.estimate(clipped_input(w, centripetal(w))).reason, RejectReason::kContact);
    EXPECT_EQ(est.estimate(clipped_input(w, centripetal(w))).reason, RejectReason::kNone);
    EXPECT_TRUE(est.in_flight());
    const EstimatorResult r = est.estimate(clipped_input(w, centripetal(w) + gravity_reaction));
    EXPECT_EQ(r.reason, RejectReason::kContact);
    EXPECT_FALSE(r.in_flight);
    // Off: the same contact sample is accepted (and biased by the gravity term).
    params.options.flight_gate = false;
    Estimator est_off(rig_imu(), params);
    est_off.set_axis(w);
    const EstimatorResult r_off =
        est_off.estimate(clipped_input(w, centripetal(w) + gravity_reaction));
    EXPECT_EQ(r_off.reason, RejectReason::kNone);
    EXPECT_GT(std::abs(r_off.omega_radps[0] - 15.0), 0.1);
}

TEST_F(EstimatorRules, OptionBLearnsFlightFromUnsaturatedSamples) {
    params.options.flight_gate = true;
    Estimator est(rig_imu(), params);
    const Eigen::Vector3d w_low(8.0, 2.0, -1.0);  // unsaturated spin-up in free fall
    for (int i = 0; i < 3; ++i) est.estimate(clipped_input(w_low, centripetal(w_low)));
    EXPECT_TRUE(est.in_flight());
    EXPECT_EQ(est.estimate(clipped_input(w, centripetal(w))).reason, RejectReason::kNone);
}

TEST(RejectReason, NamesAreDistinct) {
    for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
        for (std::size_t j = i + 1; j < kRejectReasonCount; ++j) {
            EXPECT_STRNE(reject_reason_name(static_cast<RejectReason>(i)),
                         reject_reason_name(static_cast<RejectReason>(j)));
        }
    }
}

// The per-sample variance against Monte Carlo on the centripetal model: the lever arm drawn
// from its stated covariance (2 mm per axis), accelerometer and gyro noise per sample; the
// spread of Eq. 6's output matches the variance the estimator gives (first order), and 3σ
// covers nearly every draw.
TEST(SaaveEstimator, PerSampleVarianceMatchesMonteCarlo) {
    const Eigen::Vector3d w(14.0, 3.0, -2.0);  // x clipped at 10.5
    const Eigen::Matrix3d cov_t = Eigen::Matrix3d::Identity() * 4e-6;
    std::mt19937 rng(17);
    std::normal_distribution<double> unit(0.0, 1.0);
    EstimatorParams p;
    p.accel_sigma_mps2 = kSigmaAccel_mps2;
    p.gyro_sigma_radps = kSigmaGyro_radps;
    double sum = 0.0, sum2 = 0.0, var_pred = 0.0;
    int covered = 0;
    const int n = 4000;
    for (int k = 0; k < n; ++k) {
        Estimator est(rig_imu(), p);
        est.set_axis(w);
        const Eigen::Vector3d t_used =
            kLeverArm_m + 2e-3 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
        est.set_lever_arm(t_used, cov_t);
        const Eigen::Vector3d noise_a =
            kSigmaAccel_mps2 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
        EstimatorInput in = clipped_input(w, centripetal(w) + noise_a);
        in.gyro_radps[1] += kSigmaGyro_radps * unit(rng);
        in.gyro_radps[2] += kSigmaGyro_radps * unit(rng);
        const EstimatorResult r = est.estimate(in);
        ASSERT_EQ(r.reason, RejectReason::kNone);
        const double err = r.omega_radps[0] - w.x();
        sum += err;
        sum2 += err * err;
        var_pred += r.var_rad2ps2[0];
        if (std::abs(err) <= 3.0 * std::sqrt(r.var_rad2ps2[0])) ++covered;
    }
    const double mean = sum / n, var_mc = sum2 / n - mean * mean;
    var_pred /= n;
    EXPECT_GT(var_mc / var_pred, 0.85);
    EXPECT_LT(var_mc / var_pred, 1.2);
    EXPECT_GT(static_cast<double>(covered) / n, 0.99);
    EXPECT_LT(std::abs(mean), 0.1 * std::sqrt(var_pred));  // first order: no bias to speak of
}

// A specific force along the axis (what a contact or a turned axis adds) raises the variance:
// the estimate says it is less sure where the model does not hold.
TEST(SaaveEstimator, UnexplainedAxialForceRaisesTheVariance) {
    const Eigen::Vector3d w(14.0, 3.0, -2.0);
    EstimatorParams p;
    Estimator clean(rig_imu(), p), pushed(rig_imu(), p);
    clean.set_axis(w);
    pushed.set_axis(w);
    const EstimatorResult a = clean.estimate(clipped_input(w, centripetal(w)));
    const EstimatorResult b =
        pushed.estimate(clipped_input(w, centripetal(w) + 5.0 * w.normalized()));
    ASSERT_EQ(a.reason, RejectReason::kNone);
    ASSERT_EQ(b.reason, RejectReason::kNone);
    EXPECT_NEAR(b.axial_mps2, 5.0, 1e-9);
    EXPECT_GT(b.var_rad2ps2[0], 3.0 * a.var_rad2ps2[0]);  // 1 cm lever-arm σ: 0.8 rad/s before
}

}  // namespace
}  // namespace tumble::saave
