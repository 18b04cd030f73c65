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

std::vector<Vec3> cage_contact_points(const RigParams& rig) {
    std::vector<Vec3> pts;
    const double h = rig.cage_half_m;
    for (int x = -1; x <= 1; ++x)
        for (int y = -1; y <= 1; ++y)
            for (int z = -1; z <= 1; ++z) {
                const int nz = (x != 0) + (y != 0) + (z != 0);
                if (nz == 0) continue;
                Vec3 p(x, y, z);
                if (rig.cage == CageShape::kSphere) {
                    pts.push_back(h * p.normalized());
                } else {
                    // Flat faces (centre and edge midpoints in one plane at h_f) with
                    // chamfered corners (inset): a box that lies still on a face but rolls
                    // over its rounded edges.
                    const double hf = h * 0.5 * (1.0 + rig.corner_inset);
                    pts.push_back(nz == 3 ? Vec3(h * rig.corner_inset * p) : Vec3(hf * p));
                }
            }
    return pts;
}

std::vector<Bar> cage_bars(const RigParams& rig) {
    std::vector<Bar> bars;
    const double h = rig.cage_half_m, r = rig.bar_radius_m;
    if (rig.cage == CageShape::kBox) {
        // the 12 edges between inset corners
        const double c = h * rig.corner_inset;
        for (int axis = 0; axis < 3; ++axis) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (const double su : {-1.0, 1.0})
                for (const double sv : {-1.0, 1.0}) {
                    Vec3 a, b;
                    a[axis] = -c;
                    b[axis] = c;
                    a[u] = b[u] = su * c;
                    a[v] = b[v] = sv * c;
                    bars.push_back({a, b, r});
                }
        }
        return bars;
    }
    // sphere: two meridian circles (x-z and y-z planes) and two latitude rings at +-45 deg,
    // each as 16 straight segments; no equator, which would hide the horizon.
    const int n = 16;
    const auto ring = [&](auto point) {
        for (int i = 0; i < n; ++i) bars.push_back({point(2 * M_PI * i / n), point(2 * M_PI * (i + 1) / n), r});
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

bool ray_bars(const std::vector<Bar>& bars, const Vec3& o, const Vec3& d, double t_max,
              double* t) {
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
