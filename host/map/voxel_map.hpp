// The mapper's map (docs/design.md "Stretch-ICP"; paper §3.2 step 3): a hash of voxels, each with
// up to N points and their normals, in the style of KISS-ICP's voxel hash (its VoxelHashMap).
// A registered scan is inserted incrementally: only the cells it touches change, and normals
// (from the 20 nearest neighbours, paper §5.2) are computed for the new points only, so the
// insert cost scales with the scan, not the map. Nearest-neighbour queries visit the query's
// cell and the neighbouring cells that can still hold a closer point; a query is exact (the
// same answer as a kd-tree over all map points) up to the search radius given.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "filters/voxel_key.hpp"

namespace tumble::map {

struct VoxelMapParams {
    double voxel_size_m = 0.5;              ///< hash cell edge [m]
    std::size_t max_points_per_voxel = 20;  ///< cap; further points in a full cell are dropped
    double min_point_spacing_m = 0.05;      ///< a new point this close to a cell's point is dropped
    std::size_t normal_knn = 20;  ///< neighbours of a normal (paper §5.2, SurfaceNormal knn 20)
    std::size_t normal_min_neighbours = 6;  ///< fewer found within the radius: no normal (NaN)
    double normal_max_radius_m = 1.0;  ///< neighbours of a normal: far enough to span two rings [m]
};

/// A map point and its unit normal (NaN when it has too few neighbours).
struct MapPoint {
    Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    bool has_normal() const { return !std::isnan(normal.x()); }
};

struct Neighbour {
    const MapPoint* point = nullptr;
    double dist2_m2 = 0.0;  ///< squared distance to the query [m^2]
};

struct InsertStats {
    std::size_t offered = 0;
    std::size_t added = 0;
    std::size_t dropped_full = 0;     ///< the cell already held max_points_per_voxel
    std::size_t dropped_spacing = 0;  ///< closer than min_point_spacing_m to a cell's point
    std::size_t dropped_invalid = 0;  ///< non-finite or unpackable coordinates
    std::size_t normals_computed = 0;
    std::size_t normals_missing = 0;  ///< fewer than normal_min_neighbours neighbours
};

class VoxelMap {
  public:
    explicit VoxelMap(const VoxelMapParams& params = {});

    /// Adds a registered scan (map frame). New points get normals from their normal_knn
    /// nearest map neighbours (old and new points alike), oriented towards `viewpoint_m`
    /// (the sensor position, as PCL does). Existing points keep their normals.
    InsertStats insert(std::span<const Eigen::Vector3d> points_m,
                       const Eigen::Vector3d& viewpoint_m);

    /// Queries are exact (the answer of a kd-tree over all map points) for radii up to
    /// kMaxShell cells; a larger max_dist_m is clamped to that.
    static constexpr int kMaxShell = 4;
    double max_exact_radius_m() const { return kMaxShell * params_.voxel_size_m; }

    /// The nearest map point within max_dist_m; false if none.
    bool nearest(const Eigen::Vector3d& q_m, double max_dist_m, Neighbour& out) const;

    /// Up to out.size() nearest map points within max_dist_m, ascending distance (ties: earlier
    /// insertion first within a cell). Returns the count found.
    std::size_t knn(const Eigen::Vector3d& q_m, double max_dist_m, std::span<Neighbour> out) const;

    /// Removes the cells whose centre is farther than max_dist_m from centre_m (map maintenance
    /// as the rig moves on). Returns the number of points removed.
    std::size_t remove_far(const Eigen::Vector3d& centre_m, double max_dist_m);

    /// Recomputes every normal (a batch pass, e.g. after loading a map without normals).
    void recompute_all_normals(const Eigen::Vector3d& viewpoint_m);

    std::size_t size() const { return num_points_; }
    std::size_t voxel_count() const { return voxels_.size(); }
    const VoxelMapParams& params() const { return params_; }

    /// Visits every map point (hash order).
    template <class F>
    void for_each(F&& f) const {
        for (const Voxel& voxel : voxels_)
            for (const MapPoint& pt : voxel.points) f(pt);
    }

  private:
    struct Voxel {
        filters::VoxelCoord coord;
        std::vector<MapPoint> points;  // reserved to the cap: pointers stay valid until removal
    };
    // Open-addressing index key -> position in voxels_ (linear probing, load <= 1/2). A
    // node-based std::unordered_map costs a cache miss per probe, which dominated the queries.
    class Index {
      public:
        static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
        std::uint32_t find(std::uint64_t key) const;  // kNone if absent
        void insert(std::uint64_t key, std::uint32_t slot);
        void clear() {
            keys_.clear();
            slots_.clear();
            used_ = 0;
        }
        static constexpr std::uint32_t kNone = ~std::uint32_t{0};

      private:
        void grow();
        std::vector<std::uint64_t> keys_;
        std::vector<std::uint32_t> slots_;
        std::size_t used_ = 0;
    };
    // A neighbouring-cell offset and the least squared distance any point in it can have
    // from a query in the centre cell, in units of the voxel size squared.
    struct Offset {
        int dx, dy, dz;
        double min_dist2_vox2;
    };

    template <class Visit>
    void visit_cells(const Eigen::Vector3d& q_m,
                     double max_dist_m,
                     double& bound2_m2,
                     Visit&& visit) const;
    bool compute_normal(MapPoint& pt, const Eigen::Vector3d& viewpoint_m);

    VoxelMapParams params_;
    double inv_voxel_;
    std::vector<Voxel> voxels_;  // moving a Voxel keeps its points' buffer: MapPoint* stay valid
    Index index_;
    std::vector<Offset> offsets_;  // cube of radius kMaxShell cells, sorted by min_dist2_vox2
    std::size_t num_points_ = 0;
    std::vector<MapPoint*> new_points_;   // insert() scratch
    std::vector<Neighbour> knn_scratch_;  // compute_normal() scratch
    std::vector<Eigen::Vector3d> pts_scratch_;
};

/// Unit normal of a neighbourhood: eigenvector of the smallest eigenvalue of its covariance
/// (two-pass, about the centroid, in double). False when fewer than 3 points.
bool plane_normal(std::span<const Eigen::Vector3d> pts_m, Eigen::Vector3d& normal);

}  // namespace tumble::map
