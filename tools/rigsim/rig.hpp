// The rig: a cage around an RS-16 with an MTi-30 and a VN-100 (paper §5, Fig. 7), described as
// a rigid body (mass, inertia about the centre of mass, COM in the rig frame), the sensors'
// poses in the rig frame, the cage's contact points and the cage bars the lidar sees.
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
    Mat3 inertia_com_kgm2 = (Mat3() << 0.42, 0.012, -0.008,  //
                             0.012, 0.45, 0.006,             //
                             -0.008, 0.006, 0.38)
                                .finished();
    CageShape cage = CageShape::kBox;
    double cage_half_m = 0.30;     // half edge of the box cage / radius of the sphere cage
    double corner_inset = 0.86;    // box corners pulled in (rounded cage corners), fraction
    double bar_radius_m = 0.012;
    Pose T_rig_lidar{Quat::Identity(), Vec3(0.0, 0.0, 0.05)};
    // MTi-30 and VN-100 off-centre so the centripetal term is measurable (SAAVE, paper Eq. 3).
    Pose T_rig_mti30{Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())), Vec3(0.14, 0.11, -0.13)};
    Pose T_rig_vn100{Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX())), Vec3(-0.15, -0.09, -0.12)};

    // The default rigs of the two suites: TIGS box cage, HRMC sphere cage (paper §5.1).
    static RigParams tigs();
    static RigParams hrmc();
};

// Contact points of the cage in the rig frame: box corners (inset), edge midpoints and face
// centres; for the sphere a geodesic set of 26 points.
std::vector<Vec3> cage_contact_points(const RigParams& rig);

// The cage's bars in the rig frame.
std::vector<Bar> cage_bars(const RigParams& rig);

// Axis-aligned bounding box of the bars in the lidar frame (calibration_t.cage_*_lidar_m).
void cage_box_lidar(const RigParams& rig, Vec3* min_m, Vec3* max_m);

// Ray against the bars (all in the same frame): nearest hit distance below t_max.
bool ray_bars(const std::vector<Bar>& bars, const Vec3& o, const Vec3& d, double t_max,
              double* t);

}  // namespace tumble::rigsim
