// rigsim's rigid-body dynamics: conservation in flight (to RK4's order) and contacts.
#include "dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "scenes.hpp"

using namespace tumble::rigsim;

namespace {

struct FlightError {
    double energy_rel, momentum_rel;
};

// Torque-free tumble for 1 s about a mostly intermediate axis (unstable: a hard case).
FlightError flight(double dt) {
    const RigParams rig = RigParams::tigs();
    RigidBody b(rig, nullptr, ContactParams{}, dt, AeroParams{.enabled = false});  // in vacuo
    b.set_gravity(false);
    b.set_sleep(SleepParams{}, false);
    BodyState s;
    s.w_radps = Vec3(0.3, 17.0, 1.2);
    b.set_state(s, 0.0);
    const double e0 = b.rotational_energy();
    const Vec3 L0 = b.angular_momentum_world();
    const int n = static_cast<int>(std::lround(1.0 / dt));
    for (int i = 0; i < n; ++i) b.step();
    return {std::abs(b.rotational_energy() - e0) / e0,
            (b.angular_momentum_world() - L0).norm() / L0.norm()};
}

}  // namespace

TEST(Dynamics, FlightConservesEnergyAndMomentumToFourthOrder) {
    const FlightError a = flight(2e-3), b = flight(1e-3);
    // RK4: halving the step divides the error by 2^4 = 16; allow 10 for the quaternion's
    // renormalisation and higher-order terms.
    EXPECT_GT(a.energy_rel / b.energy_rel, 10.0);
    EXPECT_GT(a.momentum_rel / b.momentum_rel, 10.0);
    // At the simulator's 0.1 ms the drift is negligible.
    const FlightError c = flight(1e-4);
    EXPECT_LT(c.energy_rel, 1e-9);
    EXPECT_LT(c.momentum_rel, 1e-9);
}

TEST(Dynamics, BallisticCentreOfMass) {
    RigidBody b(RigParams::tigs(), nullptr, ContactParams{}, 1e-4, AeroParams{.enabled = false});
    b.set_sleep(SleepParams{}, false);
    BodyState s;
    s.v_mps = Vec3(1.0, 0.0, 3.0);
    b.set_state(s, 0.0);
    for (int i = 0; i < 5000; ++i) b.step();
    const double t = 0.5;  // RK4 integrates a parabola exactly
    EXPECT_NEAR(b.state().p_m.z(), 3.0 * t - 0.5 * kGravity * t * t, 1e-9);
    EXPECT_NEAR(b.state().p_m.x(), 1.0 * t, 1e-12);
}

namespace {

// Speed after `t_s` of flight without gravity from v0 (translation) and w0 (rotation).
BodyState coast(const Vec3& v0, const Vec3& w0, double t_s) {
    RigidBody b(RigParams::tigs(), nullptr, ContactParams{}, 1e-4);
    b.set_gravity(false);
    b.set_sleep(SleepParams{}, false);
    BodyState s;
    s.v_mps = v0;
    s.w_radps = w0;
    b.set_state(s, 0.0);
    const int n = static_cast<int>(std::lround(t_s / 1e-4));
    for (int i = 0; i < n; ++i) b.step();
    return b.state();
}

}  // namespace

// Drag on the cage's bars: it opposes the motion and grows with the square of the speed;
// at a tumbling rig's 5 m/s it decelerates the 7 kg cage by a few tenths of m/s^2 (12 bars of
// 24 mm, most of them across the flow: 1/2 rho C_d d L v^2 / m with L of order 3-5 m).
TEST(Dynamics, AirDragOpposesMotionAsTheSquareOfSpeed) {
    const double t = 0.01;
    const Vec3 dv1 = coast(Vec3(5.0, 0, 0), Vec3::Zero(), t).v_mps - Vec3(5.0, 0, 0);
    const Vec3 dv2 = coast(Vec3(10.0, 0, 0), Vec3::Zero(), t).v_mps - Vec3(10.0, 0, 0);
    const double a1 = -dv1.x() / t, a2 = -dv2.x() / t;
    std::printf("drag deceleration at 5 m/s: %.3f m/s^2, at 10 m/s: %.3f m/s^2\n", a1, a2);
    EXPECT_GT(a1, 0.1);
    EXPECT_LT(a1, 1.0);
    EXPECT_NEAR(a2 / a1, 4.0, 0.05);
    EXPECT_LT(std::abs(dv1.y()) + std::abs(dv1.z()), 1e-3 * std::abs(dv1.x()) + 1e-12);
    // A spin slows down too (the bars move through the air), and nothing moves: no drag.
    const BodyState spun = coast(Vec3::Zero(), Vec3(0, 0, 15.0), 0.1);
    EXPECT_LT(spun.w_radps.norm(), 15.0);
    EXPECT_GT(spun.w_radps.norm(), 14.0);
    const BodyState still = coast(Vec3::Zero(), Vec3::Zero(), 0.01);
    EXPECT_EQ(still.v_mps, Vec3::Zero());
}

namespace {
World flat_ground() {
    World w;
    w.terrain.x0_m = -10;
    w.terrain.y0_m = -10;
    w.terrain.cell_m = 0.5;
    w.terrain.nx = w.terrain.ny = 41;
    w.terrain.h_m.assign(41 * 41, 0.0f);
    w.has_terrain = true;
    w.finalize();
    return w;
}
}  // namespace

// The defaults and the TIGS soil (damping faded in over 2 cm instead of 4 mm).
TEST(Dynamics, DroppedRigContactsLast5To20msAndComesToRest) {
    for (const ContactParams& cp : {ContactParams{}, tigs_params(0).contact}) {
        SCOPED_TRACE("damping_depth_m " + std::to_string(cp.damping_depth_m));
        const World w = flat_ground();
        const RigParams rig = RigParams::tigs();
        RigidBody b(rig, &w, cp, 1e-4);
        BodyState s;
        // flat on a face, 0.3 m above the ground
        s.p_m = Vec3(0, 0, rig.cage_half_m + 0.3) + rig.com_rig_m;
        b.set_state(s, 0.0);
        // The impact pulse: from the first touch until the contact force falls back below twice
        // the weight (a soil landing hardly rebounds, so the cage may stay in touch after it).
        double start = -1, end = -1;
        double peak_a = 0;
        while (b.t() < 6.0 && !b.asleep()) {
            const Kinematics k = b.step();
            const double sf = (k.a_mps2 - gravity_world()).norm();
            peak_a = std::max(peak_a, sf);
            if (k.contacts > 0 && start < 0) start = k.t_s;
            if (start >= 0 && end < 0 && peak_a > 2 * kGravity && sf < 2 * kGravity) end = k.t_s;
        }
        ASSERT_GT(end, start);
        // first impact: compliant, neither an impulse (< 5 ms) nor a mattress (> 20 ms)
        EXPECT_GE(end - start, 5e-3);
        EXPECT_LE(end - start, 20e-3);
        // a 0.3 m drop (2.4 m/s): finite, no 1e4 m/s^2 spike (the damper's c v / m is ~700)
        EXPECT_LT(peak_a, 1000.0);
        EXPECT_TRUE(b.asleep()) << "still moving after 6 s";
        // at rest on a face: the face centre just under the surface (static sink m g / k ~ 1 mm)
        EXPECT_NEAR(b.state().p_m.z(), rig.cage_half_m + rig.com_rig_m.z(), 0.01);
        std::printf("damping depth %.3f m: pulse %.1f ms, peak %.0f m/s^2\n",
                    cp.damping_depth_m,
                    (end - start) * 1e3,
                    peak_a);
    }
}

TEST(Dynamics, CageSupportMapIsTheFarthestPointOfAConvexEnvelope) {
    // The support point s(u) must maximise x . u over the envelope (so over all s(v)); that is
    // what makes one contact at s(-n) the deepest point against a plane.
    const RigParams rig = RigParams::tigs();
    uint64_t state = 12345;
    const auto rnd = [&state]() {  // LCG in [-1, 1): deterministic, no std distributions
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        return static_cast<double>(state >> 11) / static_cast<double>(1ULL << 52) - 1.0;
    };
    std::vector<Vec3> dirs;
    for (int i = 0; i < 400; ++i) dirs.emplace_back(rnd(), rnd(), rnd());
    for (const Vec3& u : dirs) {
        const double hu = cage_support_rig(rig, u).dot(u.normalized());
        for (const Vec3& v : dirs)
            EXPECT_LE(cage_support_rig(rig, v).dot(u.normalized()), hu + 1e-12);
    }
    // face centre at cage_half_m; rounded edges and corners well inside a box's (0.42, 0.52)
    EXPECT_NEAR(cage_support_rig(rig, Vec3(0, 0, -1)).z(), -rig.cage_half_m, 1e-12);
    EXPECT_LT(cage_support_rig(rig, Vec3(1, 1, 0)).dot(Vec3(1, 1, 0).normalized()), 0.37);
    EXPECT_LT(cage_bounding_radius_m(rig), 0.40);
    // the smooth map: a 1 deg tilt of the normal at the face centre moves the contact point by
    // the face's radius of curvature times 1 deg, a few cm, not across the face
    const double d = (cage_support_rig(rig, Vec3(std::sin(M_PI / 180), 0, -1)) -
                      cage_support_rig(rig, Vec3(0, 0, -1)))
                         .norm();
    EXPECT_LT(d, 0.05);
}

TEST(Dynamics, RollingCageMakesNoImpactSpikes) {
    // A cage rolled at 12 rad/s across flat ground: its rounded edges take it from face to face
    // without a slap, so the COM's specific force stays well below the 10^2 m/s^2 of an impact.
    const World w = flat_ground();
    const RigParams rig = RigParams::tigs();
    RigidBody b(rig, &w, ContactParams{}, 1e-4);
    b.set_sleep(SleepParams{}, false);
    BodyState s;
    s.p_m = Vec3(-5, 0, rig.cage_half_m - 0.001) + rig.com_rig_m;
    s.w_radps = Vec3(0, 6.0, 0);
    s.v_mps = Vec3(6.0 * rig.cage_half_m, 0, 0);
    b.set_state(s, 0.0);
    double peak = 0;
    for (int i = 0; i < 5000; ++i) {
        const Kinematics k = b.step();
        if (i > 500) peak = std::max(peak, (k.a_mps2 - gravity_world()).norm());
    }
    EXPECT_LT(peak, 60.0);
}
