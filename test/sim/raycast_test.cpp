// rigsim's ray casting against the analytic answer: planes (flat and tilted heightfields),
// cylinders, boxes and the cage bars.
#include <gtest/gtest.h>

#include <cmath>

#include "rig.hpp"
#include "world.hpp"

using namespace tumble::rigsim;

namespace {
// z = a x + b y + c sampled on a grid: bilinear interpolation reproduces a plane exactly.
World plane(double a, double b, double c) {
    World w;
    Heightfield& T = w.terrain;
    T.x0_m = -50;
    T.y0_m = -50;
    T.cell_m = 0.25;
    T.nx = T.ny = 401;
    T.h_m.resize(401 * 401);
    for (int iy = 0; iy < T.ny; ++iy)
        for (int ix = 0; ix < T.nx; ++ix)
            T.h_m[static_cast<size_t>(iy * T.nx + ix)] =
                static_cast<float>(a * (T.x0_m + ix * T.cell_m) + b * (T.y0_m + iy * T.cell_m) + c);
    w.has_terrain = true;
    w.finalize();
    return w;
}
}  // namespace

TEST(Raycast, FlatHeightfieldGivesAnalyticRange) {
    const World w = plane(0, 0, 0);
    const Vec3 o(0.3, -0.2, 1.5);
    for (const double el : {-1.0, -3.0, -7.0, -15.0, -60.0, -90.0}) {
        for (const double az : {0.0, 37.0, 133.0, 271.0}) {
            const double e = el * M_PI / 180, a = az * M_PI / 180;
            const Vec3 d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
            double r = 0;
            const double expect = 1.5 / -d.z();
            const Vec3 hitp = o + expect * d;
            if (std::abs(hitp.x()) > 49.0 || std::abs(hitp.y()) > 49.0)
                continue;  // off the terrain
            ASSERT_TRUE(w.raycast(o, d, 150.0, &r)) << el << " " << az;
            // float heights: 1e-6 relative
            EXPECT_NEAR(r, expect, 1e-5 * expect) << el << " " << az;
        }
    }
    double r = 0;
    EXPECT_FALSE(w.raycast(o, Vec3(0, 0.6, 0.8), 150.0, &r));  // sky
    EXPECT_FALSE(
        w.raycast(o, Vec3(1, 0, -0.001).normalized(), 150.0, &r));  // beyond the finite terrain
}

TEST(Raycast, TiltedHeightfieldGivesAnalyticRange) {
    const double a = std::tan(30 * M_PI / 180), b = -0.2, c = 0.4;
    const World w = plane(a, b, c);
    const Vec3 n = Vec3(-a, -b, 1).normalized();
    const Vec3 o(1.0, 2.0, a * 1.0 + b * 2.0 + c + 0.8);
    for (const double az : {0.0, 45.0, 90.0, 180.0, 250.0, 300.0}) {
        for (const double el : {-2.0, -10.0, -40.0}) {
            const double e = el * M_PI / 180, z = az * M_PI / 180;
            const Vec3 d(std::cos(e) * std::cos(z), std::cos(e) * std::sin(z), std::sin(e));
            const double denom = d.dot(n);
            if (denom >= -1e-3) continue;                // parallel or leaving the plane
            const double expect = -0.8 * n.z() / denom;  // distance along d to the plane
            if (expect > 60) continue;
            double r = 0;
            ASSERT_TRUE(w.raycast(o, d, 150.0, &r)) << az << " " << el;
            EXPECT_NEAR(r, expect, 1e-4 * std::max(1.0, expect)) << az << " " << el;
        }
    }
}

TEST(Raycast, CylinderAndBoxGiveAnalyticRange) {
    World w;
    w.cylinders.push_back({10.0, 0.0, 0.5, -1.0, 8.0});
    w.boxes.push_back({Vec3(0, 20, 2), Vec3(3, 1, 2), 0.0});
    w.boxes.push_back({Vec3(-20, 0, 2), Vec3(1, 3, 2), M_PI / 4});
    w.finalize();
    double r = 0;
    // cylinder: straight at the axis, and off-axis by 0.3 m (chord geometry)
    ASSERT_TRUE(w.raycast(Vec3(0, 0, 1), Vec3(1, 0, 0), 150, &r));
    EXPECT_NEAR(r, 9.5, 1e-12);
    ASSERT_TRUE(w.raycast(Vec3(0, 0.3, 1), Vec3(1, 0, 0), 150, &r));
    EXPECT_NEAR(r, 10.0 - std::sqrt(0.25 - 0.09), 1e-12);
    // over the top of the cylinder: no hit; onto its top cap from above
    EXPECT_FALSE(w.raycast(Vec3(0, 0, 9), Vec3(1, 0, 0), 150, &r));
    ASSERT_TRUE(w.raycast(Vec3(10, 0, 12), Vec3(0, 0, -1), 150, &r));
    EXPECT_NEAR(r, 4.0, 1e-12);
    // axis-aligned box face at y = 19
    ASSERT_TRUE(w.raycast(Vec3(1, 0, 1), Vec3(0, 1, 0), 150, &r));
    EXPECT_NEAR(r, 19.0, 1e-12);
    // box rotated 45 deg: its corner at distance 1*sqrt2... along -x the face at 45 deg:
    // local half x = 1: the ray hits the edge of the rotated box at x = -20 + sqrt(2)*1 (the
    // nearer corner of the rhombus cut at y = 0 lies at |x| = hx/cos45 for the x face)
    ASSERT_TRUE(w.raycast(Vec3(0, 0, 1), Vec3(-1, 0, 0), 150, &r));
    EXPECT_NEAR(r, 20.0 - std::sqrt(2.0), 1e-9);
    // beyond max range: nothing
    EXPECT_FALSE(w.raycast(Vec3(0, 0, 1), Vec3(1, 0, 0), 9.0, &r));
}

TEST(Raycast, CageBarsAreHit) {
    const RigParams rig = RigParams::tigs();
    const std::vector<Bar> bars = cage_bars(rig);
    // the middle piece of the vertical edge bar at +x +y: vertical, at the support point of the
    // normal (1, 1, 1/3) less a bar radius
    const Vec3 d(1, 1, 1.0 / 3.0);
    const Vec3 q = cage_support_rig(rig, d) - rig.bar_radius_m * d.normalized();
    double t = 0;
    // towards it at 45 deg: distance to its surface
    ASSERT_TRUE(ray_bars(bars, Vec3::Zero(), Vec3(1, 1, 0).normalized(), 10, &t));
    EXPECT_NEAR(t, q.x() * std::sqrt(2.0) - rig.bar_radius_m, 1e-9);
    // between bars: free
    EXPECT_FALSE(ray_bars(bars, Vec3::Zero(), Vec3(1, 0, 0), 10, &t));
}
