// Rigid-body dynamics of the rig: Newton for the centre of mass, Euler's equations for the
// rotation (torque-free in flight), compliant spring-damper contacts with regularised Coulomb
// friction and rolling resistance between the cage's convex envelope and the world (one
// contact per surface touched, at the envelope's deepest point), integrated by classical RK4
// at a fixed step.
// A body that stays slow while touching the ground is put to sleep (frozen exactly at rest,
// as physics engines do), so a run's static ends are truly static.
#pragma once

#include <vector>

#include "rig.hpp"
#include "world.hpp"

namespace tumble::rigsim {

struct BodyState {
    Vec3 p_m = Vec3::Zero();      // centre of mass in the world
    Vec3 v_mps = Vec3::Zero();    // its velocity, world frame
    Quat q = Quat::Identity();    // orientation of the rig frame in the world (R_world_rig)
    Vec3 w_radps = Vec3::Zero();  // angular velocity, rig frame
};

// The state at one physics instant with the accelerations the IMUs need.
struct Kinematics {
    double t_s = 0.0;
    BodyState s;
    Vec3 a_mps2 = Vec3::Zero();     // acceleration of the COM, world frame (gravity included)
    Vec3 dw_radps2 = Vec3::Zero();  // angular acceleration, rig frame
    int contacts = 0;               // surfaces touching
};

// One contact is two springs in series: the ground (soil under grass) and the cage's bars,
// which flex (a real cage is not rigid; that is what makes impacts last 5-20 ms and peak at
// 10^2, not 10^4, m/s^2). A damper in parallel, faded in over the first millimetres.
struct ContactParams {
    double k_ground_Npm = 4.0e5;     // ground stiffness at a contact [N/m]
    double k_cage_Npm = 8.0e4;       // cage (bar flex) stiffness [N/m]
    double c_Nspm = 2000.0;          // normal damping [N s/m] (soil: little rebound)
    double mu = 0.65;                // Coulomb friction coefficient
    double v_eps_mps = 0.02;         // friction regularisation speed [m/s]
    double damping_depth_m = 0.004;  // depth over which the damping fades in [m]
    // Rolling resistance of grass and soil: the normal force acts this far ahead of the contact
    // point, a moment F_n * arm against the rolling (regularised below w_eps).
    double rolling_arm_m = 0.03;
    // Spin (drilling) friction: a contact is a patch, not a point, so turning about the normal
    // meets friction too (mu times the patch's mean radius).
    double spin_arm_m = 0.03;
    // Past x = runout_x_m (world frame: the foot of the TIGS hill) the ground is long grass
    // and soft soil: rolling resistance runout_rolling_arm_m, which stops the rig within a few
    // metres of the foot (the paper's runs tumble 5-10 m in all).
    double runout_x_m = 1e9;
    double runout_rolling_arm_m = 0.03;
    double w_eps_radps = 0.3;

    double k_Npm() const { return 1.0 / (1.0 / k_ground_Npm + 1.0 / k_cage_Npm); }
};

// Air drag on the cage's bars (docs/rigsim.md "Model"): each bar is a cylinder in cross-flow
// through still air; the velocity's part across the bar, at each of its segments (the rig's
// translation and rotation), meets F = -1/2 rho C_d d L |v_perp| v_perp. Free flight is then
// not exact: the accelerometer at the COM reads the drag (paper §3.1 assumes it negligible).
struct AeroParams {
    bool enabled = true;
    double air_density_kgpm3 = 1.225;  // ISA sea level, 15 deg C
    // A smooth circular cylinder in cross-flow for 1e3 < Re < 2e5 (a 24 mm bar at 0.6-12 m/s:
    // Re 1e3-2e4): C_d ~ 1.2 (textbook value, e.g. White, Fluid Mechanics, Fig. 7.16).
    double bar_drag_coefficient = 1.2;
    // The speed along a bar varies linearly with the rotation: 2 midpoint segments keep the
    // integral of |v|v within a few per cent (C_d itself is known to 10-20 %).
    int segments_per_bar = 2;
};

struct SleepParams {
    double v_mps = 0.03;    // below this speed ...
    double w_radps = 0.08;  // ... and this angular speed ...
    double hold_s = 0.25;   // ... for this long while touching: asleep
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
    RigidBody(const RigParams& rig,
              const World* world,
              const ContactParams& contact,
              double dt_s,
              const AeroParams& aero = {});

    // asleep: the body stays exactly at rest until a push wakes it (a settled start).
    void set_state(const BodyState& s, double t_s, bool asleep = false);
    void add_push(const Push& p) { pushes_.push_back(p); }
    void set_gravity(bool on) { gravity_on_ = on; }
    void set_sleep(const SleepParams& p, bool enabled) {
        sleep_ = p;
        sleep_enabled_ = enabled;
    }

    // Advances one step and returns the kinematics at the new instant.
    Kinematics step();
    const BodyState& state() const { return s_; }
    double t() const { return t_; }
    bool asleep() const { return asleep_; }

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
    // The drag of every bar segment: force and torque about the COM, world frame.
    void add_drag(const BodyState& s, const Mat3& R, Vec3& f, Vec3& tau_world) const;

    bool pushing(double t) const;

    RigParams rig_;
    const World* world_;
    ContactParams cp_;
    double dt_;
    Mat3 I_, I_inv_;
    double bound_m_ = 0.0;  // the cage's bounding radius
    std::vector<Push> pushes_;
    BodyState s_;
    double t_ = 0.0;
    bool gravity_on_ = true;
    SleepParams sleep_;
    bool sleep_enabled_ = true;
    bool asleep_ = false;
    double slow_s_ = 0.0;
    AeroParams aero_;
    struct DragSegment {  // rig frame, from the COM
        Vec3 r_m, axis;
        double area_m2;  // diameter x length
    };
    std::vector<DragSegment> drag_;
};

}  // namespace tumble::rigsim
