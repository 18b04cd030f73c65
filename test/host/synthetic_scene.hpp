// A structured synthetic world for the host tests (map, ICP): a floor, walls, boxes and
// cylinders, and a 16-ring lidar pattern ray-cast in it from a pose (RS-16-like: elevations
// -15..+15 deg every 2 deg, 0.2 deg azimuth, 10 Hz, per-point time from the azimuth).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "filters/point.hpp"

namespace tumble::testing {

struct OrientedBox {
    Eigen::Vector3d centre_m;
    Eigen::Vector3d half_m;
    double yaw_rad = 0.0;
};

struct Cylinder {
    Eigen::Vector2d centre_m;
    double radius_m;
    double z_min_m, z_max_m;
};

struct Scene {
    std::vector<OrientedBox> boxes;
    std::vector<Cylinder> cylinders;

    // Nearest positive hit along o + t d (d unit), infinity if none.
    double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& b : boxes) best = std::min(best, hit_box(b, o, d));
        for (const auto& c : cylinders) best = std::min(best, hit_cylinder(c, o, d));
        return best;
    }

    static double hit_box(const OrientedBox& b,
                          const Eigen::Vector3d& o,
                          const Eigen::Vector3d& d) {
        const Eigen::Matrix3d R =
            Eigen::AngleAxisd(b.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Vector3d ol = R.transpose() * (o - b.centre_m);
        const Eigen::Vector3d dl = R.transpose() * d;
        double t0 = -std::numeric_limits<double>::infinity();
        double t1 = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
            if (std::fabs(dl[a]) < 1e-15) {
                if (std::fabs(ol[a]) > b.half_m[a]) return std::numeric_limits<double>::infinity();
                continue;
            }
            double ta = (-b.half_m[a] - ol[a]) / dl[a];
            double tb = (b.half_m[a] - ol[a]) / dl[a];
            if (ta > tb) std::swap(ta, tb);
            t0 = std::max(t0, ta);
            t1 = std::min(t1, tb);
        }
        if (t0 > t1 || t1 <= 1e-9) return std::numeric_limits<double>::infinity();
        return t0 > 1e-9 ? t0 : std::numeric_limits<double>::infinity();  // origin outside
    }

    static double hit_cylinder(const Cylinder& c,
                               const Eigen::Vector3d& o,
                               const Eigen::Vector3d& d) {
        const Eigen::Vector2d oc = o.head<2>() - c.centre_m;
        const Eigen::Vector2d dd = d.head<2>();
        const double A = dd.squaredNorm();
        if (A < 1e-15) return std::numeric_limits<double>::infinity();
        const double B = 2.0 * oc.dot(dd);
        const double C = oc.squaredNorm() - c.radius_m * c.radius_m;
        const double disc = B * B - 4.0 * A * C;
        if (disc < 0.0) return std::numeric_limits<double>::infinity();
        const double t = (-B - std::sqrt(disc)) / (2.0 * A);
        if (t <= 1e-9) return std::numeric_limits<double>::infinity();
        const double z = o.z() + t * d.z();
        return (z >= c.z_min_m && z <= c.z_max_m) ? t : std::numeric_limits<double>::infinity();
    }
};

/// A 30 m x 24 m walled yard with boxes and trees (cylinders); rich enough in planes of all
/// orientations that the six degrees of freedom are observable.
inline Scene yard_scene() {
    Scene s;
    s.boxes.push_back({{0, 0, -0.1}, {20, 20, 0.1}, 0.0});       // floor, top at z = 0
    s.boxes.push_back({{15.1, 0, 2.5}, {0.1, 12.2, 2.5}, 0.0});  // walls
    s.boxes.push_back({{-15.1, 0, 2.5}, {0.1, 12.2, 2.5}, 0.0});
    s.boxes.push_back({{0, 12.1, 2.5}, {15.2, 0.1, 2.5}, 0.0});
    s.boxes.push_back({{0, -12.1, 2.5}, {15.2, 0.1, 2.5}, 0.0});
    s.boxes.push_back({{4, 3, 0.75}, {1.0, 0.6, 0.75}, 0.3});  // boxes, some yawed
    s.boxes.push_back({{-5, 2, 1.0}, {0.8, 0.8, 1.0}, 0.0});
    s.boxes.push_back({{-3, -6, 0.5}, {1.5, 0.5, 0.5}, -0.6});
    s.boxes.push_back({{7, -4, 1.5}, {0.5, 2.0, 1.5}, 0.9});
    s.boxes.push_back({{10, 8, 0.6}, {1.2, 1.2, 0.6}, 0.4});
    s.boxes.push_back({{-10, -8, 1.2}, {2.0, 0.4, 1.2}, 0.2});
    s.boxes.push_back({{-11, 7, 2.0}, {1.0, 1.0, 2.0}, -0.3});
    s.boxes.push_back({{2, -9, 0.4}, {0.7, 0.7, 0.4}, 0.7});
    s.cylinders.push_back({{1.5, 6.0}, 0.3, 0.0, 4.0});
    s.cylinders.push_back({{-7.0, -2.0}, 0.4, 0.0, 4.0});
    s.cylinders.push_back({{9.0, 1.0}, 0.25, 0.0, 4.0});
    s.cylinders.push_back({{-2.0, 8.5}, 0.5, 0.0, 4.0});
    s.cylinders.push_back({{5.5, -8.0}, 0.35, 0.0, 4.0});
    return s;
}

/// A 80 m x 60 m walled area with 60 trees and 30 boxes at random (fixed seed): a scan of it
/// keeps ~15-20 k points after the 0.15 m voxel grid, the size of an outdoor RS-16 scan.
inline Scene big_yard_scene(unsigned seed = 11) {
    Scene s;
    s.boxes.push_back({{0, 0, -0.1}, {45, 35, 0.1}, 0.0});
    s.boxes.push_back({{40.1, 0, 4}, {0.1, 30.2, 4}, 0.0});
    s.boxes.push_back({{-40.1, 0, 4}, {0.1, 30.2, 4}, 0.0});
    s.boxes.push_back({{0, 30.1, 4}, {40.2, 0.1, 4}, 0.0});
    s.boxes.push_back({{0, -30.1, 4}, {40.2, 0.1, 4}, 0.0});
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(-37.0, 37.0), uy(-27.0, 27.0), u01(0.0, 1.0);
    const auto clear_of_origin = [](double x, double y) { return std::hypot(x, y) > 3.0; };
    while (s.cylinders.size() < 60) {
        const double x = ux(rng), y = uy(rng);
        if (clear_of_origin(x, y))
            s.cylinders.push_back({{x, y}, 0.15 + 0.35 * u01(rng), 0.0, 6.0});
    }
    while (s.boxes.size() < 35) {
        const double x = ux(rng), y = uy(rng);
        const Eigen::Vector3d half(
            0.4 + 2.0 * u01(rng), 0.4 + 2.0 * u01(rng), 0.3 + 1.5 * u01(rng));
        if (clear_of_origin(x, y)) s.boxes.push_back({{x, y, half.z()}, half, 3.0 * u01(rng)});
    }
    return s;
}

/// Only the floor: a degenerate scene for point-to-plane (3 DoF unobservable).
inline Scene floor_scene() {
    Scene s;
    s.boxes.push_back({{0, 0, -0.1}, {50, 50, 0.1}, 0.0});
    return s;
}

struct LidarPattern {
    int rings = 16;
    double elev_min_deg = -15.0;
    double elev_step_deg = 2.0;
    int azimuth_steps = 1800;  // 0.2 deg at 10 Hz
    double scan_period_s = 0.1;
    double min_range_m = 0.4;
    double max_range_m = 100.0;
    double range_noise_m = 0.0;  // uniform +- this
};

/// Points in the lidar frame of T_world_lidar, with per-point times from the azimuth.
inline filters::Scan scan_from(const Scene& scene,
                               const Eigen::Isometry3d& T_world_lidar,
                               const LidarPattern& pat = {},
                               unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> noise(-pat.range_noise_m, pat.range_noise_m);
    filters::Scan out;
    const Eigen::Isometry3d T_lidar_world = T_world_lidar.inverse();
    const Eigen::Vector3d o = T_world_lidar.translation();
    for (int a = 0; a < pat.azimuth_steps; ++a) {
        const double az = 2.0 * std::numbers::pi * a / pat.azimuth_steps;
        const double t_s = pat.scan_period_s * a / pat.azimuth_steps;
        for (int r = 0; r < pat.rings; ++r) {
            const double el = (pat.elev_min_deg + pat.elev_step_deg * r) * std::numbers::pi / 180.0;
            const Eigen::Vector3d d_l(
                std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
            const Eigen::Vector3d d_w = T_world_lidar.linear() * d_l;
            double range = scene.cast(o, d_w);
            if (!(range >= pat.min_range_m && range <= pat.max_range_m)) continue;
            if (pat.range_noise_m > 0.0) range += noise(rng);
            const Eigen::Vector3d p_w = o + range * d_w;
            out.push_back({T_lidar_world * p_w, t_s, 100.0F});
        }
    }
    return out;
}

inline Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    return T;
}

}  // namespace tumble::testing
