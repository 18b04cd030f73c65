// Integer voxel coordinates and their packing into one 64-bit key, shared by the voxel-grid
// filter and the voxel hash map. The cell of x is floor(x * inv_size), the rule of
// pcl::VoxelGrid (which evaluates it in float; we do it in double, see docs/icp.md).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

namespace tumble::filters {

/// Each coordinate is kept in 21 bits (two's complement offset): +-2^20 cells, e.g. +-157 km
/// at 0.15 m, far beyond any lidar range.
inline constexpr std::int64_t kVoxelCoordLimit = (std::int64_t{1} << 20) - 1;

using VoxelCoord = Eigen::Matrix<std::int64_t, 3, 1>;

/// Cell of a point; false when a coordinate is outside the packable range (or not finite).
inline bool voxel_coord(const Eigen::Vector3d& p_m, double inv_size_per_m, VoxelCoord& out) {
    for (int a = 0; a < 3; ++a) {
        const double c = std::floor(p_m[a] * inv_size_per_m);
        if (!(std::fabs(c) <= static_cast<double>(kVoxelCoordLimit))) return false;
        out[a] = static_cast<std::int64_t>(c);
    }
    return true;
}

/// z-major packing (z, then y, then x), so sorting keys orders cells as pcl::VoxelGrid does.
inline std::uint64_t pack_voxel(const VoxelCoord& c) {
    constexpr std::int64_t kOffset = std::int64_t{1} << 20;
    const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v + kOffset); };
    return (u(c.z()) << 42U) | (u(c.y()) << 21U) | u(c.x());
}

/// Mixes a packed key for std::unordered_map (splitmix64 finaliser): neighbouring cells differ
/// in a few low bits, which an identity hash would cluster into the same buckets.
struct VoxelKeyHash {
    std::size_t operator()(std::uint64_t k) const noexcept {
        k ^= k >> 30U;
        k *= 0xbf58476d1ce4e5b9ULL;
        k ^= k >> 27U;
        k *= 0x94d049bb133111ebULL;
        k ^= k >> 31U;
        return static_cast<std::size_t>(k);
    }
};

}  // namespace tumble::filters
