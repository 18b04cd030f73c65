#include "dynamics.hpp"

#include <algorithm>
#include <cmath>

namespace tumble::rigsim {

RigidBody::RigidBody(const RigParams& rig,
                     const World* world,
                     const ContactParams& contact,
                     double dt_s,
                     const AeroParams& aero)
    : rig_(rig), world_(world), cp_(contact), dt_(dt_s), aero_(aero) {
    I_ = rig.inertia_com_kgm2;
    I_inv_ = I_.inverse();
    bound_m_ = cage_bounding_radius_m(rig);
    if (!aero_.enabled) return;
    const int n = std::max(aero_.segments_per_bar, 1);
    for (const Bar& b : cage_bars(rig)) {
        const Vec3 ab = b.b_m - b.a_m;
        const double len = ab.norm();
        if (len <= 0.0) continue;
        for (int k = 0; k < n; ++k) {
            const Vec3 mid = b.a_m + ab * ((k + 0.5) / n);
            drag_.push_back({mid - rig.com_rig_m, ab / len, 2.0 * b.r_m * len / n});
        }
    }
}

// In the rig frame (no rotation per segment), then turned once into the world.
void RigidBody::add_drag(const BodyState& s, const Mat3& R, Vec3& f, Vec3& tau_world) const {
    if (drag_.empty()) return;
    const Vec3 v_rig = R.transpose() * s.v_mps;
    const Vec3& w = s.w_radps;  // rig frame
    const double k = 0.5 * aero_.air_density_kgpm3 * aero_.bar_drag_coefficient;
    Vec3 f_rig = Vec3::Zero(), tau_rig = Vec3::Zero();
    for (const DragSegment& d : drag_) {
        const Vec3 v = v_rig + w.cross(d.r_m);
        const Vec3 v_perp = v - v.dot(d.axis) * d.axis;
        const Vec3 fd = (-k * d.area_m2 * v_perp.norm()) * v_perp;
        f_rig += fd;
        tau_rig += d.r_m.cross(fd);
    }
    f += R * f_rig;
    tau_world += R * tau_rig;
}

void RigidBody::set_state(const BodyState& s, double t_s, bool asleep) {
    s_ = s;
    t_ = t_s;
    asleep_ = asleep;
    slow_s_ = 0.0;
}

bool RigidBody::pushing(double t) const {
    for (const Push& p : pushes_)
        if (t >= p.t0_s && t < p.t1_s) return true;
    return false;
}

RigidBody::Deriv RigidBody::derivative(double t, const BodyState& s) const {
    Vec3 f = gravity_on_ ? Vec3(rig_.mass_kg * gravity_world()) : Vec3::Zero();
    Vec3 tau_world = Vec3::Zero();
    const geometry::Mat3 R = s.q.toRotationMatrix();
    int contacts = 0;
    if (world_ != nullptr) {
        ConvexBody cage;
        cage.centre_m = s.p_m - R * rig_.com_rig_m;
        cage.radius_m = bound_m_;
        cage.support = [&](const Vec3& dir) -> Vec3 {
            return cage.centre_m + R * cage_support_rig(rig_, R.transpose() * dir);
        };
        ContactPoint cps[8];
        const int n = world_->convex_contacts(cage, cps, 8);
        const Vec3 w_world = R * s.w_radps;
        const double k = cp_.k_Npm();
        for (int i = 0; i < n; ++i) {
            const ContactPoint& c = cps[i];
            const Vec3 r = c.p_m - s.p_m;
            const Vec3 vel = s.v_mps + w_world.cross(r);
            const double vn = vel.dot(c.n);
            // Spring-damper, never pulling (the damper alone would glue the cage to the ground).
            // The damping fades in over the first millimetres (as Hunt-Crossley's does), so a
            // contact starts without a force step.
            const double ramp = std::min(1.0, c.depth_m / cp_.damping_depth_m);
            const double fn = std::max(0.0, k * c.depth_m - ramp * cp_.c_Nspm * vn);
            if (fn <= 0.0) continue;
            ++contacts;
            const Vec3 vt = vel - vn * c.n;
            const Vec3 ft =
                -cp_.mu * fn / std::sqrt(vt.squaredNorm() + cp_.v_eps_mps * cp_.v_eps_mps) * vt;
            const Vec3 fc = fn * c.n + ft;
            f += fc;
            tau_world += r.cross(fc);
            // rolling resistance against the angular velocity's part along the surface, spin
            // friction against its part about the normal
            const Vec3 wn = w_world.dot(c.n) * c.n, wt = w_world - wn;
            const double e2 = cp_.w_eps_radps * cp_.w_eps_radps;
            const double arm =
                c.p_m.x() > cp_.runout_x_m ? cp_.runout_rolling_arm_m : cp_.rolling_arm_m;
            tau_world -= arm * fn / std::sqrt(wt.squaredNorm() + e2) * wt +
                         cp_.spin_arm_m * fn / std::sqrt(wn.squaredNorm() + e2) * wn;
        }
    }
    add_drag(s, R, f, tau_world);
    for (const Push& p : pushes_) {
        if (t < p.t0_s || t >= p.t1_s) continue;
        // half-sine force profile: a hand's push has no step
        const double env = std::sin(M_PI * (t - p.t0_s) / (p.t1_s - p.t0_s));
        const Vec3 fp = env * p.f_world_N;
        f += fp;
        tau_world += (R * (p.r_rig_m - rig_.com_rig_m)).cross(fp);
    }
    Deriv d;
    d.dp = s.v_mps;
    d.dv = f / rig_.mass_kg;
    d.dq = geometry::quat_derivative(s.q, s.w_radps);
    const Vec3 tau = R.transpose() * tau_world;
    d.dw = I_inv_ * (tau - s.w_radps.cross(I_ * s.w_radps));  // Euler's equations
    d.contacts = contacts;
    return d;
}

Kinematics RigidBody::step() {
    Kinematics k;
    if (asleep_ && pushing(t_ + dt_)) asleep_ = false;
    if (asleep_) {
        t_ += dt_;
        k.t_s = t_;
        k.s = s_;
        k.contacts = 1;
        return k;
    }
    const auto add = [](const BodyState& s, const Deriv& d, double h) {
        BodyState o;
        o.p_m = s.p_m + h * d.dp;
        o.v_mps = s.v_mps + h * d.dv;
        o.q.coeffs() = s.q.coeffs() + h * d.dq;
        o.w_radps = s.w_radps + h * d.dw;
        return o;
    };
    const double h = dt_;
    const Deriv k1 = derivative(t_, s_);
    const Deriv k2 = derivative(t_ + 0.5 * h, add(s_, k1, 0.5 * h));
    const Deriv k3 = derivative(t_ + 0.5 * h, add(s_, k2, 0.5 * h));
    const Deriv k4 = derivative(t_ + h, add(s_, k3, h));
    s_.p_m += h / 6.0 * (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp);
    s_.v_mps += h / 6.0 * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
    s_.q.coeffs() += h / 6.0 * (k1.dq + 2.0 * k2.dq + 2.0 * k3.dq + k4.dq);
    s_.q.normalize();
    s_.w_radps += h / 6.0 * (k1.dw + 2.0 * k2.dw + 2.0 * k3.dw + k4.dw);
    t_ += h;

    const Deriv end = derivative(t_, s_);
    k.t_s = t_;
    k.s = s_;
    k.a_mps2 = end.dv;
    k.dw_radps2 = end.dw;
    k.contacts = end.contacts;

    if (sleep_enabled_ && end.contacts > 0 && !pushing(t_) && s_.v_mps.norm() < sleep_.v_mps &&
        s_.w_radps.norm() < sleep_.w_radps) {
        slow_s_ += h;
        if (slow_s_ >= sleep_.hold_s) {
            asleep_ = true;
            s_.v_mps.setZero();
            s_.w_radps.setZero();
            k.s = s_;
            k.a_mps2.setZero();
            k.dw_radps2.setZero();
        }
    } else {
        slow_s_ = 0.0;
    }
    return k;
}

double RigidBody::rotational_energy() const { return 0.5 * s_.w_radps.dot(I_ * s_.w_radps); }

Vec3 RigidBody::angular_momentum_world() const { return s_.q * (I_ * s_.w_radps); }

}  // namespace tumble::rigsim
