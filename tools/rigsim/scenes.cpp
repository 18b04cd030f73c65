#include "scenes.hpp"

#include <algorithm>
#include <cmath>

#include "rng.hpp"

namespace tumble::rigsim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// x -> x on [0, L], smoothly clamped to 0 below and L above (softplus fillets of width w).
double soft_ramp(double x, double L, double w) {
    const auto sp = [w](double z) {
        const double u = z / w;
        return u > 30.0 ? z : w * std::log1p(std::exp(u));
    };
    return sp(x) - sp(x - L);
}

struct Wave {
    double kx, ky, amp, phase;
};

World build_tigs_world(const TigsParams& P, uint64_t seed, SceneFacts& desc) {
    Rng rng(seed, 2);
    World w;
    const double th = P.slope_deg * kDeg;
    const double Lh = P.slope_len_m * std::cos(th), H = P.slope_len_m * std::sin(th);
    std::vector<Wave> waves;
    for (int i = 0; i < 14; ++i) {
        const double lam = rng.uniform(0.7, 5.0), dir = rng.uniform(0.0, 2.0 * M_PI);
        const double k = 2.0 * M_PI / lam;
        waves.push_back({k * std::cos(dir),
                         k * std::sin(dir),
                         P.rough_amp_m * rng.uniform(0.4, 1.0) * std::sqrt(lam / 5.0) / 1.6,
                         rng.uniform(0.0, 2.0 * M_PI)});
    }
    Heightfield& T = w.terrain;
    T.x0_m = -25.0;
    T.y0_m = -35.0;
    T.cell_m = 0.25;
    T.nx = static_cast<int>(80.0 / T.cell_m) + 1;
    T.ny = static_cast<int>(70.0 / T.cell_m) + 1;
    T.h_m.resize(static_cast<size_t>(T.nx * T.ny));
    w.soil = T;
    for (int iy = 0; iy < T.ny; ++iy)
        for (int ix = 0; ix < T.nx; ++ix) {
            const double x = T.x0_m + ix * T.cell_m, y = T.y0_m + iy * T.cell_m;
            double z = H - std::tan(th) * soft_ramp(x, Lh, P.fillet_m) + P.valley_curv_pm * y * y;
            for (const Wave& wv : waves) z += wv.amp * std::sin(wv.kx * x + wv.ky * y + wv.phase);
            w.soil.h_m[static_cast<size_t>(iy * T.nx + ix)] = static_cast<float>(z);
            z += P.grass_amp_m * rng.normal();
            T.h_m[static_cast<size_t>(iy * T.nx + ix)] = static_cast<float>(z);
        }
    w.has_terrain = true;
    w.has_soil = true;
    // Trees beside the fall line and beyond the foot of the hill.
    const int ntrees = 14 + static_cast<int>(rng.uniform() * 8);
    for (int i = 0; i < ntrees; ++i) {
        double x = rng.uniform(-18.0, 45.0), y = rng.uniform(3.0, 28.0);
        if (rng.uniform() < 0.5) y = -y;
        if (x > Lh + 12.0 && rng.uniform() < 0.4) y *= 0.3;  // some in the open field ahead
        const double r = rng.uniform(0.12, 0.35);
        const double z0 = T.height(x, y) - 0.5;
        w.cylinders.push_back({x, y, r, z0, z0 + 0.5 + rng.uniform(6.0, 12.0)});
    }
    // A building (main block and an annex) past the foot of the hill.
    const double bx = Lh + rng.uniform(20.0, 28.0), by = rng.uniform(-12.0, 12.0);
    const double yaw = rng.uniform(-0.4, 0.4);
    const double hz = rng.uniform(3.0, 4.5);
    const double gz = T.height(bx, by);
    w.boxes.push_back({Vec3(bx, by, gz - 0.5 + hz),
                       Vec3(rng.uniform(4.0, 7.0), rng.uniform(3.0, 5.0), hz + 0.5),
                       yaw});
    w.boxes.push_back({Vec3(bx - 2.0, by + 6.0, gz - 0.5 + 1.5), Vec3(2.5, 1.5, 2.0), yaw});
    w.finalize(2.0);
    desc.push_back({"hill_top_height_m", H});
    desc.push_back({"hill_foot_x_m", Lh});
    desc.push_back({"trees", int64_t{ntrees}});
    desc.push_back({"building_centre_m", std::vector<double>{bx, by, gz}});
    return w;
}

// The rig upright at yaw q0 with its cage centre above xy_m, lowered until its lowest point
// is 4 mm above the soil and lifted until no part of the cage touches (bumps under its edges).
BodyState placed_on_ground(const RigParams& rig, const World& world, const Quat& q0, Vec3 pos) {
    const Vec3 low = pos + q0 * cage_support_rig(rig, q0.conjugate() * -Vec3::UnitZ());
    pos.z() += 0.004 - (low.z() - world.terrain.height(low.x(), low.y()));
    const Mat3 R0 = q0.toRotationMatrix();
    for (int it = 0; it < 20; ++it) {
        ConvexBody cage;
        cage.centre_m = pos;
        cage.radius_m = cage_bounding_radius_m(rig);
        cage.support = [&](const Vec3& d) -> Vec3 {
            return pos + R0 * cage_support_rig(rig, R0.transpose() * d);
        };
        ContactPoint cps[8];
        const int n = world.convex_contacts(cage, cps, 8);
        double lift = 0.0;
        for (int i = 0; i < n; ++i) lift = std::max(lift, cps[i].depth_m / cps[i].n.z() + 0.002);
        if (lift <= 0.0) break;
        pos.z() += lift;
    }
    BodyState s;
    s.q = q0;
    s.p_m = pos + q0 * rig.com_rig_m;
    return s;
}

}  // namespace

TigsParams tigs_params(uint64_t seed, int draw) {
    Rng r(seed, 1 + 1000 * static_cast<uint64_t>(draw));
    TigsParams p;
    p.slope_deg = r.uniform(27.0, 33.0);
    // 6.3-9 m of slope, then long grass from the foot on (runout_rolling_arm_m): the rig
    // tumbles 5-10 m in all, as the paper's did; 7-10 m without the grass ran 13-16 m.
    p.slope_len_m = r.uniform(6.3, 9.0);
    p.rough_amp_m = r.uniform(0.03, 0.09);
    // At least 55 N: a weaker push left some rigs rocking on the plateau (seed 21 never went).
    p.push_N = r.uniform(55.0, 78.0);
    p.push_yaw_rad = r.uniform(-0.15, 0.15);
    p.start_static_s = r.uniform(2.0, 2.6);
    p.contact.mu = r.uniform(0.55, 0.75);
    // Soil: the damping fades in over 12 mm (Hunt-Crossley-like); over 4 mm its c v term
    // spiked the true specific force at landings to 500-1300 m/s^2, now 325-896; 20 mm
    // stretched a face drop's pulse past 20 ms (test/sim/dynamics_test.cpp).
    p.contact.damping_depth_m = 0.012;
    p.contact.runout_x_m = p.slope_len_m * std::cos(p.slope_deg * kDeg);  // the hill's foot
    p.contact.runout_rolling_arm_m = 0.2;
    return p;
}

namespace {

// One whole TIGS run with these parameters, from the settled start to rest (or max_s).
Scenario simulate_tigs(uint64_t seed, const TigsParams& P) {
    Scenario sc;
    sc.suite = "tigs";
    sc.seed = seed;
    sc.rig = RigParams::tigs();
    sc.dt_s = 1.0 / P.physics_hz;
    SceneFacts desc = {{"slope_deg", P.slope_deg},
                       {"slope_len_m", P.slope_len_m},
                       {"rough_amp_m", P.rough_amp_m},
                       {"friction_mu", P.contact.mu},
                       {"contact_k_ground_Npm", P.contact.k_ground_Npm},
                       {"contact_k_cage_Npm", P.contact.k_cage_Npm},
                       {"contact_c_Nspm", P.contact.c_Nspm},
                       {"rolling_arm_m", P.contact.rolling_arm_m},
                       {"contact_damping_depth_m", P.contact.damping_depth_m},
                       {"runout_x_m", P.contact.runout_x_m},
                       {"runout_rolling_arm_m", P.contact.runout_rolling_arm_m},
                       {"push_N", P.push_N},
                       {"push_s", P.push_s},
                       {"push_yaw_rad", P.push_yaw_rad},
                       {"physics_hz", P.physics_hz}};
    sc.world = build_tigs_world(P, seed, desc);

    // Place the rig on the plateau behind the edge and let it settle (before t = 0). Where the
    // fillet already tilts the ground (and bumps tip it) the cage may not come to rest, or
    // creep towards the edge: then it is set down 0.15 m farther back, up to 8 times. It
    // starts asleep at t = 0, exactly still until the push (the static start SLAM needs).
    RigidBody body(sc.rig, &sc.world, P.contact, sc.dt_s);
    const double h = sc.rig.cage_half_m;
    const Quat q0(Eigen::AngleAxisd(P.push_yaw_rad, Vec3::UnitZ()));
    const Vec3 fwd = q0 * Vec3::UnitX();
    BodyState rest;
    double back_m = 0.25;
    for (int attempt = 0; attempt < 8; ++attempt, back_m += 0.15) {
        const BodyState s0 = placed_on_ground(sc.rig, sc.world, q0, -(h + back_m) * fwd);
        body.set_state(s0, -3.0);
        while (!body.asleep() && body.t() < 0.0) body.step();
        rest = body.state();
        const double crept_m = (rest.p_m - s0.p_m).head<2>().norm();
        if (body.asleep() && crept_m < 0.05) break;
    }
    rest.v_mps.setZero();
    rest.w_radps.setZero();
    body.set_state(rest, 0.0, true);
    desc.push_back({"placed_behind_edge_m", back_m});
    sc.t_push_s = P.start_static_s;
    Push push;
    push.t0_s = P.start_static_s;
    push.t1_s = P.start_static_s + P.push_s;
    push.f_world_N = P.push_N * (fwd + Vec3(0, 0, -0.15)).normalized();
    push.r_rig_m = Vec3(-0.9 * h, 0.0, 0.55 * h);
    body.add_push(push);

    const double t_end_max = P.max_s;
    sc.traj.reserve(static_cast<size_t>(t_end_max / sc.dt_s) + 2);
    Kinematics k0;
    k0.s = rest;
    k0.contacts = 1;
    sc.traj.push_back(k0);
    // Asleep from the start: the rest state was reached in the settling phase.
    double t_rest = -1.0;
    bool was_asleep = false;
    for (;;) {
        Kinematics k = body.step();
        const bool asleep_now = body.asleep();
        if (k.t_s > push.t1_s && asleep_now && !was_asleep) t_rest = k.t_s;
        was_asleep = asleep_now;
        sc.traj.push_back(k);
        if (k.t_s >= t_end_max - 0.5 * sc.dt_s) break;
        if (t_rest > 0.0 && k.t_s >= t_rest + P.end_static_s && k.t_s >= 10.0) break;
    }
    sc.t_rest_s = t_rest;
    desc.push_back({"start_static_s", P.start_static_s});
    desc.push_back({"rest_s", t_rest});
    sc.description = std::move(desc);
    return sc;
}

bool within(const Scenario& sc, const TigsEnvelope& E) {
    double peak = 0.0, mti_peak = 0.0;
    const Quat q_mti_rig = sc.rig.T_rig_mti30.q.conjugate();
    for (const Kinematics& k : sc.traj) {
        peak = std::max(peak, k.s.w_radps.norm());
        mti_peak = std::max(mti_peak, (q_mti_rig * k.s.w_radps).cwiseAbs().maxCoeff());
    }
    const double disp = (sc.traj.back().s.p_m - sc.traj.front().s.p_m).norm();
    return peak >= E.min_peak_w_radps && peak <= E.max_peak_w_radps &&
           mti_peak > E.mti30_clip_radps && disp >= E.min_displacement_m &&
           disp <= E.max_displacement_m && sc.t_rest_s > 0.0;
}

}  // namespace

Scenario make_tigs(uint64_t seed, double duration_s, const TigsEnvelope& envelope) {
    // The whole run decides whether a draw is kept, so --duration cuts the same run short.
    Scenario sc;
    int draw = 0;
    for (; draw < std::max(envelope.max_draws, 1); ++draw) {
        sc = simulate_tigs(seed, tigs_params(seed, draw));
        if (within(sc, envelope)) break;
    }
    const bool kept = draw < envelope.max_draws;
    sc.draws = std::min(draw + 1, envelope.max_draws);
    sc.description.push_back({"draws", int64_t{sc.draws}});
    sc.description.push_back({"within_envelope", kept});
    if (duration_s > 0.0) {
        const size_t n = static_cast<size_t>(std::llround(duration_s / sc.dt_s)) + 1;
        if (sc.traj.size() > n) sc.traj.resize(n);
        if (sc.t_rest_s > duration_s) sc.t_rest_s = -1.0;
    }
    return sc;
}

// ---- HRMC ----------------------------------------------------------------------------------

namespace {

double S5(double u) { return u <= 0 ? 0 : u >= 1 ? 1 : u * u * u * (10 + u * (-15 + 6 * u)); }
double S5d(double u) { return u <= 0 || u >= 1 ? 0 : 30 * u * u * (u - 1) * (u - 1); }
double S5dd(double u) { return u <= 0 || u >= 1 ? 0 : 60 * u * (2 * u - 1) * (u - 1); }

// One smooth term of a signal: a windowed sine, or a smooth step of amplitude amp.
struct Term {
    bool step = false;
    double a = 0, b = 0, ramp = 0.1, amp = 0, f_hz = 0, phase = 0;

    void eval(double t, double* y, double* y1, double* y2) const {
        if (step) {
            const double T = b - a, u = (t - a) / T;
            *y += amp * S5(u);
            *y1 += amp * S5d(u) / T;
            *y2 += amp * S5dd(u) / (T * T);
            return;
        }
        if (t <= a || t >= b) return;
        double W = 1, W1 = 0, W2 = 0;
        if (t < a + ramp) {
            const double u = (t - a) / ramp;
            W = S5(u);
            W1 = S5d(u) / ramp;
            W2 = S5dd(u) / (ramp * ramp);
        } else if (t > b - ramp) {
            const double u = (b - t) / ramp;
            W = S5(u);
            W1 = -S5d(u) / ramp;
            W2 = S5dd(u) / (ramp * ramp);
        }
        const double w = 2 * M_PI * f_hz, ph = w * (t - a) + phase;
        const double s = amp * std::sin(ph), s1 = amp * w * std::cos(ph), s2 = -w * w * s;
        *y += W * s;
        *y1 += W1 * s + W * s1;
        *y2 += W2 * s + 2 * W1 * s1 + W * s2;
    }
};

struct Signal3 {
    std::vector<Term> terms[3];
    void eval(double t, Vec3* y, Vec3* y1, Vec3* y2) const {
        y->setZero();
        y1->setZero();
        y2->setZero();
        for (int a = 0; a < 3; ++a)
            for (const Term& tm : terms[a]) tm.eval(t, &(*y)[a], &(*y1)[a], &(*y2)[a]);
    }
    void scale(double s) {
        for (auto& ax : terms)
            for (Term& tm : ax) tm.amp *= s;
    }
};

void build_room(const HrmcParams& P, uint64_t seed, World* w) {
    Rng rng(seed, 3);
    const double X = P.room_x_m / 2, Y = P.room_y_m / 2, Z = P.room_z_m, th = 0.3;
    Heightfield& T = w->terrain;  // the floor, flat
    T.x0_m = -X;
    T.y0_m = -Y;
    T.cell_m = 0.5;
    T.nx = static_cast<int>(P.room_x_m / T.cell_m) + 1;
    T.ny = static_cast<int>(P.room_y_m / T.cell_m) + 1;
    T.h_m.assign(static_cast<size_t>(T.nx * T.ny), 0.0f);
    w->has_terrain = true;
    w->boxes.push_back({Vec3(X + th, 0, Z / 2), Vec3(th, Y + 2 * th, Z / 2 + th), 0});
    w->boxes.push_back({Vec3(-X - th, 0, Z / 2), Vec3(th, Y + 2 * th, Z / 2 + th), 0});
    w->boxes.push_back({Vec3(0, Y + th, Z / 2), Vec3(X + 2 * th, th, Z / 2 + th), 0});
    w->boxes.push_back({Vec3(0, -Y - th, Z / 2), Vec3(X + 2 * th, th, Z / 2 + th), 0});
    w->boxes.push_back({Vec3(0, 0, Z + th), Vec3(X + 2 * th, Y + 2 * th, th), 0});
    // Furniture away from the rig's working volume (|x|,|y| < 4 m).
    const int n = 10 + static_cast<int>(rng.uniform() * 6);
    for (int i = 0; i < n; ++i) {
        const Vec3 half(rng.uniform(0.3, 1.2), rng.uniform(0.3, 1.0), rng.uniform(0.3, 1.1));
        double x = 0, y = 0;
        do {
            x = rng.uniform(-X + 1.3, X - 1.3);
            y = rng.uniform(-Y + 1.3, Y - 1.3);
        } while (std::abs(x) < 5.0 && std::abs(y) < 5.0);
        w->boxes.push_back({Vec3(x, y, half.z()), half, rng.uniform(-0.5, 0.5)});
    }
    w->finalize(2.0);
}

}  // namespace

HrmcParams hrmc_params(uint64_t seed) {
    Rng r(seed, 1);
    HrmcParams p;
    p.peak_w_radps = r.uniform(3.5, 6.0);
    p.peak_a_mps2 = r.uniform(28.0, 46.0);
    p.pattern = static_cast<int>(seed % 4);
    p.duration_s = r.uniform(14.0, 16.0);
    return p;
}

Scenario make_hrmc(uint64_t seed, double duration_s) {
    const HrmcParams P = hrmc_params(seed);
    Scenario sc;
    sc.suite = "hrmc";
    sc.seed = seed;
    sc.rig = RigParams::hrmc();
    sc.dt_s = 1.0 / P.physics_hz;
    build_room(P, seed, &sc.world);
    Rng rng(seed, 4);
    const double t0 = P.start_static_s, t1 = P.duration_s - P.end_static_s;
    Signal3 pos, rot;
    const double yaw = rng.uniform(0, 2 * M_PI);
    const Vec3 ex(std::cos(yaw), std::sin(yaw), 0), ey(-std::sin(yaw), std::cos(yaw), 0);
    const auto add_pos = [&](const Vec3& dir, Term t) {
        for (int a = 0; a < 3; ++a) {
            if (std::abs(dir[a]) < 1e-9) continue;
            Term u = t;
            u.amp *= dir[a];
            pos.terms[a].push_back(u);
        }
    };
    const double f0 = rng.uniform(0.6, 1.0);
    const int pat = P.pattern;
    if (pat == 0 || pat == 3) {  // figure-eights in a vertical plane
        add_pos(ex, {false, t0, t1, 0.6, 1.0, f0, 0});
        add_pos(Vec3::UnitZ(), {false, t0, t1, 0.6, 0.5, 2 * f0, 0});
    }
    if (pat == 1 || pat == 3) {  // up-down zig-zags drifting sideways
        add_pos(Vec3::UnitZ(), {false, t0, t1, 0.4, 0.6, 1.3 * f0, 0});
        add_pos(Vec3::UnitZ(), {false, t0, t1, 0.4, 0.6 / 9, 3.9 * f0, M_PI});
        add_pos(ey, {false, t0, t1, 0.8, 0.8, 0.5 * f0, 0});
    }
    if (pat == 2 || pat == 3) {  // short straight pulls in varying directions, back and forth
        double t = t0 + 0.2, sgn = 1;
        while (t + 0.9 < t1) {
            const double T = rng.uniform(0.35, 0.8), az = rng.uniform(0, 2 * M_PI);
            const Vec3 dir = Vec3(std::cos(az), std::sin(az), rng.uniform(-0.4, 0.4)).normalized();
            const double D = rng.uniform(0.5, 1.4);
            add_pos(sgn * dir, {true, t, t + T, 0, D, 0, 0});
            add_pos(-sgn * dir, {true, t + T + 0.3, t + 2 * T + 0.3, 0, D, 0, 0});
            sgn = -sgn;
            t += 2 * T + 0.3 + rng.uniform(0.2, 0.6);
        }
    }
    // Rope jerks: short bursts along random directions.
    const int njerk = 6 + static_cast<int>(rng.uniform() * 6);
    for (int i = 0; i < njerk; ++i) {
        const double tj = rng.uniform(t0 + 0.3, t1 - 0.4);
        const Vec3 dir = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
        add_pos(dir,
                {false,
                 tj,
                 tj + rng.uniform(0.15, 0.3),
                 0.07,
                 rng.uniform(0.02, 0.05),
                 rng.uniform(4.0, 8.0),
                 0});
        for (int a = 0; a < 3; ++a)
            rot.terms[a].push_back({false,
                                    tj,
                                    tj + 0.35,
                                    0.1,
                                    rng.normal() * 1.0,
                                    rng.uniform(1.5, 3.5),
                                    rng.uniform(0, 2 * M_PI)});
    }
    // Slow tumbling of the rig on its ropes.
    for (int a = 0; a < 3; ++a)
        for (int j = 0; j < 3; ++j)
            rot.terms[a].push_back({false,
                                    t0,
                                    t1,
                                    0.5,
                                    rng.normal(),
                                    rng.uniform(0.3, 1.4),
                                    rng.uniform(0, 2 * M_PI)});
    // Scale to the run's peaks (evaluated at 1 kHz).
    double wmax = 0, amax = 0;
    for (double t = 0; t < P.duration_s; t += 1e-3) {
        Vec3 y, y1, y2;
        rot.eval(t, &y, &y1, &y2);
        wmax = std::max(wmax, y.norm());
        pos.eval(t, &y, &y1, &y2);
        amax = std::max(amax, y2.norm());
    }
    rot.scale(P.peak_w_radps / std::max(wmax, 1e-9));
    pos.scale(P.peak_a_mps2 / std::max(amax, 1e-9));
    // keep the rig inside the working volume
    double dmax = 0;
    for (double t = 0; t < P.duration_s; t += 1e-2) {
        Vec3 y, y1, y2;
        pos.eval(t, &y, &y1, &y2);
        dmax = std::max(dmax, y.norm());
    }
    if (dmax > 3.0) pos.scale(3.0 / dmax);

    const Vec3 p0(0, 0, 1.4);
    const double t_end = duration_s > 0 ? std::min(duration_s, P.duration_s) : P.duration_s;
    const size_t n = static_cast<size_t>(std::llround(t_end / sc.dt_s)) + 1;
    sc.traj.resize(n);
    // hanging on its ropes: any heading, a small tilt
    Quat q = Quat(Eigen::AngleAxisd(rng.uniform(0, 2 * M_PI), Vec3::UnitZ())) *
             Quat(Eigen::AngleAxisd(rng.uniform(-0.12, 0.12), Vec3::UnitX())) *
             Quat(Eigen::AngleAxisd(rng.uniform(-0.12, 0.12), Vec3::UnitY()));
    const auto wat = [&](double t) {
        Vec3 y, y1, y2;
        rot.eval(t, &y, &y1, &y2);
        return y;
    };
    for (size_t k = 0; k < n; ++k) {
        const double t = static_cast<double>(k) * sc.dt_s;
        Kinematics& K = sc.traj[k];
        K.t_s = t;
        Vec3 y, y1, y2;
        pos.eval(t, &y, &y1, &y2);
        K.s.p_m = p0 + y;
        K.s.v_mps = y1;
        K.a_mps2 = y2;
        rot.eval(t, &y, &y1, &y2);
        K.s.w_radps = y;
        K.dw_radps2 = y1;
        K.s.q = q;
        if (k + 1 < n) {  // RK4 of q' = q (0, w(t)) / 2
            const double h = sc.dt_s;
            const auto f = [](const Quat& qq, const Vec3& w) {
                return geometry::quat_derivative(qq, w);
            };
            const auto plus = [](const Quat& qq, const Eigen::Vector4d& d, double s) {
                Quat o;
                o.coeffs() = qq.coeffs() + s * d;
                return o;
            };
            const Eigen::Vector4d k1 = f(q, wat(t));
            const Eigen::Vector4d k2 = f(plus(q, k1, h / 2), wat(t + h / 2));
            const Eigen::Vector4d k3 = f(plus(q, k2, h / 2), wat(t + h / 2));
            const Eigen::Vector4d k4 = f(plus(q, k3, h), wat(t + h));
            q.coeffs() += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
            q.normalize();
        }
    }
    sc.t_push_s = t0;
    sc.t_rest_s = t1;
    const char* pattern = pat == 0   ? "figure-eight"
                          : pat == 1 ? "zig-zag"
                          : pat == 2 ? "straight-pulls"
                                     : "mixed";
    sc.description = {{"room_m", std::vector<double>{P.room_x_m, P.room_y_m, P.room_z_m}},
                      {"pattern", std::string(pattern)},
                      {"target_peak_w_radps", P.peak_w_radps},
                      {"target_peak_a_mps2", P.peak_a_mps2},
                      {"rope_jerks", int64_t{njerk}},
                      {"physics_hz", P.physics_hz}};
    return sc;
}

Pose rig_pose_at(const Scenario& sc, double t_s) {
    const double f = std::clamp(t_s / sc.dt_s, 0.0, static_cast<double>(sc.traj.size() - 1));
    size_t k = static_cast<size_t>(f);
    if (k + 1 >= sc.traj.size()) k = sc.traj.size() - 2;
    const double u = f - static_cast<double>(k);
    const BodyState& a = sc.traj[k].s;
    const BodyState& b = sc.traj[k + 1].s;
    // cubic Hermite on the COM (positions and velocities), slerp on the rotation
    const double u2 = u * u, u3 = u2 * u, h = sc.dt_s;
    const Vec3 p = (2 * u3 - 3 * u2 + 1) * a.p_m + (u3 - 2 * u2 + u) * h * a.v_mps +
                   (-2 * u3 + 3 * u2) * b.p_m + (u3 - u2) * h * b.v_mps;
    const Quat q = geometry::slerp(a.q, b.q, u);
    return {q, p - q * sc.rig.com_rig_m};
}

}  // namespace tumble::rigsim
