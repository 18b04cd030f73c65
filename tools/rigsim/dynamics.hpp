// Rigid-body dynamics of the rig: Newton for the centre of mass, Euler's equations for the
// rotation (torque-free in flight), compliant spring-damper contacts with regularised Coulomb
// friction at the cage's contact points, integrated by classical RK4 at a fixed step.
// A body that stays slow while touching the ground is put to sleep (frozen exactly at rest,
// as physics engines do), so a run's static ends are truly static.
#pragma once

#include <vector>

#include "rig.hpp"
#include "world.hpp"

namespace tumble::rigsim {

struct BodyState {
    Vec3 p_m = Vec3::Zero();        // centre of mass in the world
    Vec3 v_mps = Vec3::Zero();      // its velocity, world frame
    Quat q = Quat::Identity();      // orientation of the rig frame in the world (R_world_rig)
    Vec3 w_radps = Vec3::Zero();    // angular velocity, rig frame
};

// The state at one physics instant with the accelerations the IMUs need.
struct Kinematics {
    double t_s = 0.0;
    BodyState s;
    Vec3 a_mps2 = Vec3::Zero();     // acceleration of the COM, world frame (gravity included)
    Vec3 dw_radps2 = Vec3::Zero();  // angular acceleration, rig frame
    int contacts = 0;               // contact points touching
};

struct ContactParams {
    double k_Npm = 4.0e4;       // normal stiffness per contact point [N/m]
    double c_Nspm = 160.0;      // normal damping per contact point [N s/m]
    double mu = 0.65;           // Coulomb friction coefficient
    double v_eps_mps = 0.02;    // friction regularisation speed [m/s]
    double damping_depth_m = 0.004;  // depth over which the damping fades in [m]
};

struct SleepParams {
    double v_mps = 0.03;        // below this speed ...
    double w_radps = 0.08;      // ... and this angular speed ...
    double hold_s = 0.25;       // ... for this long while touching: asleep
};

// A force applied by a hand: world force at a rig-frame point during [t0, t1].
struct Push {
    double t0_s = 0.0, t1_s = 0.0;
    Vec3 f_world_N = Vec3::Zero();
    Vec3 r_rig_m = Vec3::Zero();
};

inline constexpr double kGravity = 9.81;  // [m/s^2], world z up
inline Vec3 gravity_world() { return {0.0, 0.0, -kGravity}; }

class RigidBody {
public:
    RigidBody(const RigParams& rig, const World* world, const ContactParams& contact,
              double dt_s);

    void set_state(const BodyState& s, double t_s);
    void add_push(const Push& p) { pushes_.push_back(p); }
    void set_gravity(bool on) { gravity_on_ = on; }
    void set_sleep(const SleepParams& p, bool enabled) { sleep_ = p; sleep_enabled_ = enabled; }

    // Advances one step and returns the kinematics at the new instant.
    Kinematics step();
    const BodyState& state() const { return s_; }
    double t() const { return t_; }
    bool asleep() const { return asleep_; }
    const std::vector<Vec3>& contact_points_rig() const { return pts_; }

    // Kinetic energy [J] and world angular momentum about the COM [kg m^2/s].
    double rotational_energy() const;
    Vec3 angular_momentum_world() const;

private:
    struct Deriv {
        Vec3 dp, dv;
        Eigen::Vector4d dq;
        Vec3 dw;
        int contacts = 0;
    };
    Deriv derivative(double t, const BodyState& s) const;
    bool pushing(double t) const;

    RigParams rig_;
    const World* world_;
    ContactParams cp_;
    double dt_;
    Mat3 I_, I_inv_;
    std::vector<Vec3> pts_;  // contact points relative to the COM, rig frame
    std::vector<Push> pushes_;
    BodyState s_;
    double t_ = 0.0;
    bool gravity_on_ = true;
    SleepParams sleep_;
    bool sleep_enabled_ = true;
    bool asleep_ = false;
    double slow_s_ = 0.0;
};

}  // namespace tumble::rigsim
