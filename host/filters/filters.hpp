// Input filters of the mapper (paper §5.2; docs/method.md "ICP configuration"): non-finite removal,
// range limits, the bounding box that removes the rig's own cage, and the 0.15 m voxel grid.
// Every filter works in place or into a caller-owned buffer (no per-scan allocation once the
// buffers have grown) and returns how many points it removed, so each failure class is counted.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "filters/point.hpp"

namespace tumble::filters {

/// Axis-aligned box in the sensor frame [m].
struct Box {
    Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
    bool contains(const Eigen::Vector3d& p_m) const {
        return (p_m.array() >= min_m.array()).all() && (p_m.array() <= max_m.array()).all();
    }
};

/// The prototype's cage box (docs/method.md: x +-0.5, y +-0.4, z -0.27..0.23 m in the lidar frame).
inline Box default_cage_box() {
    return Box{Eigen::Vector3d(-0.5, -0.4, -0.27), Eigen::Vector3d(0.5, 0.4, 0.23)};
}

/// Removes points with a NaN or infinite coordinate or time. Returns the number removed.
std::size_t remove_non_finite(Scan& scan);

/// Keeps points whose range |p| is in [min_range_m, max_range_m]. Returns the number removed.
std::size_t range_filter(Scan& scan, double min_range_m, double max_range_m);

/// Removes the points inside `box` (remove_inside = true, the cage) or outside it (false, a
/// crop). Returns the number removed.
std::size_t box_filter(Scan& scan, const Box& box, bool remove_inside);

/// What a voxel cell outputs.
enum class VoxelRule : std::uint8_t {
    kCentroid,           ///< mean position, mean time and intensity (pcl::VoxelGrid's rule)
    kNearestToCentroid,  ///< the measured point nearest the centroid, with its own time
};

struct VoxelParams {
    double leaf_m = 0.15;  ///< cell edge [m] (paper §5.2: one point per 15 cm cell)
    VoxelRule rule = VoxelRule::kCentroid;
};

/// Reusable working memory of voxel_downsample (kept by the caller between scans).
struct VoxelScratch {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> key_index;
};

/// One point per occupied cell of `in`, written to `out` (cleared first) in ascending key
/// order (z-major, as pcl::VoxelGrid). Points whose cell cannot be packed (|x| beyond
/// 2^20 cells) are dropped; the return value counts them.
std::size_t voxel_downsample(std::span<const LidarPoint> in,
                             const VoxelParams& params,
                             Scan& out,
                             VoxelScratch& scratch);

/// The whole input chain of one scan, in the prototype's order.
struct PreprocessParams {
    double min_range_m = 0.3;    ///< below this the RS-16 reports no valid return
    double max_range_m = 150.0;  ///< RS-16 maximum range (paper §5)
    bool remove_cage = true;
    Box cage = default_cage_box();
    VoxelParams voxel;
};

struct PreprocessCounts {
    std::size_t in = 0;
    std::size_t non_finite = 0;
    std::size_t out_of_range = 0;
    std::size_t in_cage = 0;
    std::size_t unpackable = 0;
    std::size_t out = 0;
};

/// non-finite -> range -> cage box -> voxel grid. `work` is modified (it holds the survivors
/// of the first three filters); the result is in `out`.
PreprocessCounts preprocess(Scan& work,
                            const PreprocessParams& params,
                            Scan& out,
                            VoxelScratch& scratch);

}  // namespace tumble::filters
