// The rig: a cage around an RS-16 with an MTi-30 and a VN-100 (paper §5, Fig. 7), described as
// a rigid body (mass, inertia about the centre of mass, COM in the rig frame), the sensors'
// poses in the rig frame, the cage's outer envelope (what touches the world) and the cage bars
// the lidar sees. The envelope is a convex body with a smooth support map: the Minkowski sum
// of a sphere (radius rho) and three thin ellipsoids along the rig axes (support function
// a sum_i sqrt(u_i^2 + s^2 |u|^2)): a box with rounded edges and corners and slightly bowed
// faces, the TIGS cage with its bent corner pieces (a box of straight bars would slap each
// face flat on the ground as it rolls); a = 0 is the HRMC sphere. Its curvature is bounded
// everywhere, so the contact point moves smoothly as the cage rolls (a superellipsoid's
// face centre is flat to third order: its contact point jumps across the face).
// The rig frame's origin is the centre of the cage; z up when the rig stands upright.
#pragma once

#include <string>
#include <vector>

#include "geometry/so3.hpp"

namespace tumble::rigsim {

using geometry::Mat3;
using geometry::Pose;
using geometry::Quat;
using geometry::Vec3;

struct Bar {  // a straight cage bar, a cylinder from a to b, in the rig frame
    Vec3 a_m, b_m;
    double r_m = 0.01;
};

enum class CageShape { kBox, kSphere };

struct RigParams {
    std::string name = "tumble-rig";
    double mass_kg = 7.0;
    Vec3 com_rig_m = Vec3(0.012, -0.008, -0.035);  // battery and Pi sit low
    // Inertia about the COM in the rig frame [kg m^2] (a 0.6 m cage of tubes plus payload).
    Mat3 inertia_com_kgm2 = (Mat3() << 0.42,
                             0.012,
                             -0.008,  //
                             0.012,
                             0.45,
                             0.006,  //
                             -0.008,
                             0.006,
                             0.38)
                                .finished();
    CageShape cage = CageShape::kBox;
    double cage_half_m = 0.30;   // envelope: centre to face centre (the sphere's radius)
    double cage_bow = 0.15;      // s: face bowing (face radius of curvature ~ a / s)
    double cage_round_m = 0.06;  // rho: the rounding sphere's radius (= radius for a sphere)
    double bar_radius_m = 0.012;
    Pose T_rig_lidar{Quat::Identity(), Vec3(0.0, 0.0, 0.05)};
    // MTi-30 and VN-100 off-centre so the centripetal term is measurable (SAAVE, paper Eq. 3).
    Pose T_rig_mti30{Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())), Vec3(0.14, 0.11, -0.13)};
    Pose T_rig_vn100{Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX())), Vec3(-0.15, -0.09, -0.12)};

    // The default rigs of the two suites: TIGS box cage, HRMC sphere cage (paper §5.1).
    static RigParams tigs();
    static RigParams hrmc();
};

// The envelope's point whose outward normal is u (rig frame, any length > 0): the support
// point of the convex cage in direction u, in the rig frame (origin = cage centre).
Vec3 cage_support_rig(const RigParams& rig, const Vec3& u_rig);

// Largest distance of the envelope from the cage centre (its bounding sphere) [m].
double cage_bounding_radius_m(const RigParams& rig);

// The cage's bars in the rig frame.
std::vector<Bar> cage_bars(const RigParams& rig);

// Axis-aligned bounding box of the bars in the lidar frame (calibration_t.cage_*_lidar_m).
void cage_box_lidar(const RigParams& rig, Vec3* min_m, Vec3* max_m);

// Ray against the bars (all in the same frame): nearest hit distance below t_max.
bool ray_bars(const std::vector<Bar>& bars, const Vec3& o, const Vec3& d, double t_max, double* t);

}  // namespace tumble::rigsim
