#include "rig.hpp"

#include <algorithm>
#include <cmath>

namespace tumble::rigsim {

RigParams RigParams::tigs() { return RigParams{}; }

RigParams RigParams::hrmc() {
    RigParams r;
    r.name = "tumble-rig-sphere";
    r.cage = CageShape::kSphere;
    r.cage_half_m = 0.36;
    r.mass_kg = 6.5;
    return r;
}

namespace {
// a of the support function: the face distance a (2 s + sqrt(1 + s^2)) + rho is cage_half_m.
double ellipsoid_a(const RigParams& rig) {
    if (rig.cage == CageShape::kSphere) return 0.0;
    const double s = rig.cage_bow;
    return (rig.cage_half_m - rig.cage_round_m) / (2.0 * s + std::sqrt(1.0 + s * s));
}
}  // namespace

Vec3 cage_support_rig(const RigParams& rig, const Vec3& u_any) {
    // The gradient of the support function h(u) = a sum_i sqrt(u_i^2 + s^2) + rho (|u| = 1).
    const Vec3 u = u_any.normalized();
    const double rho = rig.cage == CageShape::kSphere ? rig.cage_half_m : rig.cage_round_m;
    Vec3 x = rho * u;
    const double a = ellipsoid_a(rig);
    if (a == 0.0) return x;
    const double s2 = rig.cage_bow * rig.cage_bow;
    for (int i = 0; i < 3; ++i) {
        const double g = a / std::sqrt(u[i] * u[i] + s2);
        x += g * s2 * u;
        x[i] += g * u[i];
    }
    return x;
}

double cage_bounding_radius_m(const RigParams& rig) {
    // the farthest support point over a fine grid of directions (the corners, for the box)
    double r = 0.0;
    const int n = 24;
    for (int f = 0; f < 3; ++f)
        for (int i = -n; i <= n; ++i)
            for (int j = -n; j <= n; ++j)
                for (const double sg : {-1.0, 1.0}) {
                    Vec3 u;
                    u[f] = sg;
                    u[(f + 1) % 3] = static_cast<double>(i) / n;
                    u[(f + 2) % 3] = static_cast<double>(j) / n;
                    r = std::max(r, cage_support_rig(rig, u).norm());
                }
    return r;
}

std::vector<Bar> cage_bars(const RigParams& rig) {
    std::vector<Bar> bars;
    const double h = rig.cage_half_m, r = rig.bar_radius_m;
    if (rig.cage == CageShape::kBox) {
        // The 12 edges, each bent along the envelope's edge curve (3 straight pieces from
        // corner to corner: the support points of normals swept along the edge), their axes a
        // bar radius inside the envelope.
        const double ss[4] = {-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0};
        for (int axis = 0; axis < 3; ++axis) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (const double su : {-1.0, 1.0})
                for (const double sv : {-1.0, 1.0}) {
                    Vec3 prev = Vec3::Zero();
                    for (int i = 0; i < 4; ++i) {
                        Vec3 d = Vec3::Zero();
                        d[axis] = ss[i];
                        d[u] = su;
                        d[v] = sv;
                        const Vec3 q = cage_support_rig(rig, d) - r * d.normalized();
                        if (i > 0) bars.push_back({prev, q, r});
                        prev = q;
                    }
                }
        }
        return bars;
    }
    // sphere: two meridian circles (x-z and y-z planes) and two latitude rings at +-45 deg,
    // each as 16 straight segments; no equator, which would hide the horizon.
    const int n = 16;
    const auto ring = [&](auto point) {
        for (int i = 0; i < n; ++i)
            bars.push_back({point(2 * M_PI * i / n), point(2 * M_PI * (i + 1) / n), r});
    };
    ring([&](double a) { return Vec3(h * std::cos(a), 0.0, h * std::sin(a)); });
    ring([&](double a) { return Vec3(0.0, h * std::cos(a), h * std::sin(a)); });
    for (const double z : {-h / std::sqrt(2.0), h / std::sqrt(2.0)})
        ring([&](double a) {
            const double rr = h / std::sqrt(2.0);
            return Vec3(rr * std::cos(a), rr * std::sin(a), z);
        });
    return bars;
}

void cage_box_lidar(const RigParams& rig, Vec3* min_m, Vec3* max_m) {
    const Pose T_lidar_rig = rig.T_rig_lidar.inverse();
    *min_m = Vec3::Constant(1e9);
    *max_m = Vec3::Constant(-1e9);
    for (const Bar& b : cage_bars(rig))
        for (const Vec3& p : {b.a_m, b.b_m}) {
            const Vec3 q = T_lidar_rig * p;
            *min_m = min_m->cwiseMin(q - Vec3::Constant(b.r_m));
            *max_m = max_m->cwiseMax(q + Vec3::Constant(b.r_m));
        }
}

bool ray_bars(const std::vector<Bar>& bars, const Vec3& o, const Vec3& d, double t_max, double* t) {
    double best = t_max;
    bool hit = false;
    for (const Bar& b : bars) {
        // Infinite cylinder around axis a + s*(b-a), then the hit must lie on the segment.
        const Vec3 ax = b.b_m - b.a_m;
        const double len = ax.norm();
        const Vec3 u = ax / len;
        const Vec3 w = o - b.a_m;
        const Vec3 dp = d - d.dot(u) * u;
        const Vec3 wp = w - w.dot(u) * u;
        const double A = dp.squaredNorm();
        if (A < 1e-14) continue;
        const double B = wp.dot(dp), C = wp.squaredNorm() - b.r_m * b.r_m;
        const double disc = B * B - A * C;
        if (disc < 0.0) continue;
        const double ts = (-B - std::sqrt(disc)) / A;
        if (ts <= 1e-6 || ts >= best) continue;
        const double s = (w + ts * d).dot(u);
        if (s < 0.0 || s > len) continue;
        best = ts;
        hit = true;
    }
    if (hit) *t = best;
    return hit;
}

}  // namespace tumble::rigsim
