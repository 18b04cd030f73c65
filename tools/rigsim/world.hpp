// The simulated world: a heightfield terrain plus obstacle primitives (vertical cylinders for
// tree trunks, yaw-oriented boxes for buildings, walls and furniture), with the two queries
// the simulator needs: ray casting (the RS-16) and point penetration (the cage's contacts).
// Ray casting is exact: a DDA over the terrain's cells with a coarse max-height pyramid level,
// the bilinear patch of each cell solved as a quadratic; obstacles through a uniform 2-D grid.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "geometry/so3.hpp"

namespace tumble::rigsim {

using geometry::Vec3;

// z = h(x, y), bilinear between samples spaced cell_m, covering [x0, x0 + (nx-1) cell] etc.
struct Heightfield {
    double x0_m = 0.0, y0_m = 0.0, cell_m = 0.25;
    int nx = 0, ny = 0;
    std::vector<float> h_m;  // row-major, index iy * nx + ix

    double at(int ix, int iy) const {
        return static_cast<double>(h_m[static_cast<size_t>(iy * nx + ix)]);
    }
    bool inside(double x, double y) const;
    // Height and gradient (dh/dx, dh/dy) at (x, y); clamps to the border outside.
    double height(double x, double y, double* dhdx = nullptr, double* dhdy = nullptr) const;
    double x1_m() const { return x0_m + (nx - 1) * cell_m; }
    double y1_m() const { return y0_m + (ny - 1) * cell_m; }
};

struct Cylinder {  // vertical, capped
    double cx_m, cy_m, r_m, z0_m, z1_m;
};

struct Box {  // centre, half extents in its own frame, rotated by yaw about world z
    Vec3 c_m;
    Vec3 half_m;
    double yaw_rad = 0.0;
};

struct Contact {
    double depth_m = 0.0;    // penetration along normal (> 0 when touching)
    Vec3 n = Vec3::UnitZ();  // unit normal pointing out of the surface
};

// A convex body for contact queries: its centre and bounding radius (world) and its support
// map (the body's world point farthest along a world direction).
struct ConvexBody {
    Vec3 centre_m = Vec3::Zero();
    double radius_m = 0.0;
    std::function<Vec3(const Vec3& dir_world)> support;
};

struct ContactPoint {
    Vec3 p_m = Vec3::Zero();  // the body's deepest point (world)
    Vec3 n = Vec3::UnitZ();   // unit normal out of the surface
    double depth_m = 0.0;     // > 0
};

class World {
  public:
    Heightfield terrain;
    bool has_terrain = false;
    // The soil under the grass, what the cage rests on (same grid as terrain); empty: the
    // terrain itself. Grass blades a centimetre tall are seen by the lidar but do not carry
    // a 7 kg rig: they are compliance (ContactParams), not geometry.
    Heightfield soil;
    bool has_soil = false;
    std::vector<Cylinder> cylinders;
    std::vector<Box> boxes;

    // Builds the acceleration structures; call after filling the members.
    void finalize(double grid_cell_m = 2.0);

    // Distance along the unit direction d from o to the first surface within max_m; false
    // when nothing is hit (sky, or beyond the finite terrain).
    bool raycast(const Vec3& o, const Vec3& d, double max_m, double* range_m) const;

    // Deepest penetration of point p into any surface (depth <= 0 when free).
    Contact contact(const Vec3& p) const;

    // Contacts of a convex body: with the terrain, one at the body's support point against the
    // local tangent plane (iterated, so the plane is the one under that point); with each
    // obstacle it overlaps, one (cylinders: against the trunk's side; boxes: the face of least
    // penetration among the three facing the body). Writes at most max, returns the count.
    int convex_contacts(const ConvexBody& b, ContactPoint* out, int max) const;

    // Points on every surface on a grid of about spacing_m, kept when their horizontal
    // distance to one of the keep_xy centres is below keep_radius_m (the ground-truth scene).
    std::vector<Eigen::Vector3f> sample_surfaces(double spacing_m,
                                                 const std::vector<Eigen::Vector2d>& keep_xy,
                                                 double keep_radius_m) const;

  private:
    bool ray_terrain(const Vec3& o, const Vec3& d, double t_max, double* t_hit) const;
    bool ray_prims(const Vec3& o, const Vec3& d, double t_max, double* t_hit) const;
    bool ray_prim(uint32_t id, const Vec3& o, const Vec3& d, double t_max, double* t) const;

    // Coarse level: maximum terrain height per block of kBlock x kBlock cells.
    static constexpr int kBlock = 8;
    int bx_ = 0, by_ = 0;
    std::vector<float> block_max_m_;
    double terrain_max_m_ = 0.0;

    // Primitive grid: ids 0..C-1 cylinders, C.. boxes.
    double gx0_ = 0.0, gy0_ = 0.0, gcell_ = 2.0;
    int gnx_ = 0, gny_ = 0;
    std::vector<uint32_t> cell_start_, cell_ids_;
    double prim_zmax_ = -1e9;
};

}  // namespace tumble::rigsim
