// rigsim's rigid-body dynamics: conservation in flight (to RK4's order) and contacts.
#include <gtest/gtest.h>

#include <cmath>

#include "dynamics.hpp"

using namespace tumble::rigsim;

namespace {

struct FlightError {
    double energy_rel, momentum_rel;
};

// Torque-free tumble for 1 s about a mostly intermediate axis (unstable: a hard case).
FlightError flight(double dt) {
    const RigParams rig = RigParams::tigs();
    RigidBody b(rig, nullptr, ContactParams{}, dt);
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
    RigidBody b(RigParams::tigs(), nullptr, ContactParams{}, 1e-4);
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

TEST(Dynamics, DroppedRigContactsLast5To20msAndComesToRest) {
    const World w = flat_ground();
    const RigParams rig = RigParams::tigs();
    RigidBody b(rig, &w, ContactParams{}, 1e-4);
    BodyState s;
    // flat on a face, 0.3 m above the ground
    s.p_m = Vec3(0, 0, rig.cage_half_m * 0.5 * (1 + rig.corner_inset) + 0.3) + rig.com_rig_m;
    b.set_state(s, 0.0);
    std::vector<double> durations;
    double start = -1;
    bool touching = false;
    double peak_a = 0;
    while (b.t() < 6.0 && !b.asleep()) {
        const Kinematics k = b.step();
        peak_a = std::max(peak_a, k.a_mps2.norm());
        if (k.contacts > 0 && !touching) start = k.t_s;
        if (k.contacts == 0 && touching) durations.push_back(k.t_s - start);
        touching = k.contacts > 0;
    }
    ASSERT_FALSE(durations.empty());
    // first impact: compliant, neither an impulse (< 5 ms) nor a mattress (> 20 ms)
    EXPECT_GE(durations[0], 5e-3);
    EXPECT_LE(durations[0], 20e-3);
    EXPECT_TRUE(b.asleep()) << "still moving after 6 s";
    EXPECT_LT(peak_a, 1000.0);  // a 0.3 m drop: finite, no 1e4 m/s^2 spike
    // at rest on a face: the cage's lowest points are just under the surface
    EXPECT_NEAR(b.state().p_m.z(), rig.cage_half_m * 0.5 * (1 + rig.corner_inset) + rig.com_rig_m.z(), 0.01);
}
