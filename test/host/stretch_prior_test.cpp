// The S1 prior (paper §4.4) on window-centred IMU samples: rigsim's MTi-30 and VN-100 output
// the boxcar mean of each period stamped at the window's centre (docs/rigsim.md), so the prior
// must hold a sample over its own window, not forward from its stamp (imu/samples.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "geometry/so3.hpp"
#include "stretch/trajectory.hpp"

namespace {

using Eigen::Vector3d;
using tumble::imu::ImuSample;
using tumble::imu::NavState;
using tumble::imu::SampleHold;
namespace st = tumble::stretch;

const Vector3d kGravity(0.0, 0.0, -9.80665);
constexpr double kRate = 100.0;
constexpr double kDt = 1.0 / kRate;
constexpr double kAlpha = 35.0;  // rad/s^2 about z: +3.5 rad/s over a 0.1 s scan
constexpr double kT0 = 5.0;      // rate zero here

// Boxcar means of omega_z(t) = kAlpha (t - kT0) over [t_k - dt/2, t_k + dt/2], stamped at t_k:
// for a linear rate the mean is the value at the centre. At rest otherwise (specific force
// -g), so only the rotation is exercised.
std::vector<ImuSample> centred_ramp() {
    std::vector<ImuSample> s;
    for (int k = -3; k <= 16; ++k) {
        ImuSample x;
        x.t_s = kT0 + k * kDt;
        x.omega_radps = Vector3d(0.0, 0.0, kAlpha * (x.t_s - kT0));
        x.accel_mps2 = -kGravity;
        s.push_back(x);
    }
    return s;
}

double yaw_of(const Eigen::Quaterniond& q) { return tumble::geometry::log_quat(q).z(); }

TEST(StretchPrior, CentredHoldIntegratesWindowMeansWithoutLag) {
    const std::vector<ImuSample> s = centred_ramp();
    NavState x0;
    x0.t_s = kT0 + 0.0037;  // a scan boundary falls between samples
    const double t_end = x0.t_s + 0.1;
    const double truth = 0.5 * kAlpha * ((t_end - kT0) * (t_end - kT0) - 0.0037 * 0.0037);

    st::PriorParams centred;
    centred.hold = SampleHold::kCentred;
    st::PriorParams forward = centred;
    forward.hold = SampleHold::kForward;
    const double e_centred =
        yaw_of(st::build_prior(x0, s, t_end, kGravity, centred).states.back().q_w_b) - truth;
    const double e_forward =
        yaw_of(st::build_prior(x0, s, t_end, kGravity, forward).states.back().q_w_b) - truth;
    // Centred: exact inside whole windows; each partial window at the two scan ends holds the
    // centre value over part of its window, at most kAlpha dt^2 / 8 = 4.4e-4 rad each.
    EXPECT_LT(std::abs(e_centred), 2.0 * kAlpha * kDt * kDt / 8.0);
    // Forward: the whole integration lags by dt/2, i.e. kAlpha (dt/2) T = 0.0175 rad (1 degree),
    // give or take the same partial-window terms.
    EXPECT_NEAR(e_forward, -kAlpha * 0.5 * kDt * 0.1, 2.0 * kAlpha * kDt * kDt / 8.0);
}

TEST(StretchPrior, NodeRatesAreTheSampleWhoseWindowHoldsTheNode) {
    const std::vector<ImuSample> s = centred_ramp();
    NavState x0;
    x0.t_s = kT0 + 0.0037;  // nearer t_k = kT0 than kT0 + dt: sample 3 (rate 0)
    const st::PriorTrajectory p = st::build_prior(x0, s, x0.t_s + 0.1, kGravity, {});
    EXPECT_EQ(p.states.front().omega_b_radps.z(), 0.0);
    // Nodes at sample times carry that sample; the last node (t = kT0 + 0.1037) is nearest
    // sample kT0 + 0.10, rate 3.5 rad/s.
    for (std::size_t k = 1; k + 1 < p.states.size(); ++k) {
        EXPECT_NEAR(p.states[k].omega_b_radps.z(), kAlpha * (p.states[k].t_s - kT0), 1e-9);
    }
    EXPECT_NEAR(p.states.back().omega_b_radps.z(), kAlpha * 0.10, 1e-9);
    EXPECT_EQ(tumble::imu::held_sample(s, kT0 + 0.0049, SampleHold::kCentred), 3u);
    EXPECT_EQ(tumble::imu::held_sample(s, kT0 + 0.00501, SampleHold::kCentred),
              4u);  // past the midpoint
    EXPECT_EQ(tumble::imu::held_sample(s, kT0 + 0.0099, SampleHold::kForward), 3u);
    EXPECT_EQ(tumble::imu::held_sample(s, 0.0, SampleHold::kCentred), 0u);
    EXPECT_EQ(tumble::imu::held_sample(s, 99.0, SampleHold::kCentred), s.size() - 1);
}

}  // namespace
