#include "filters/filters.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "filters/voxel_key.hpp"

namespace tumble::filters {

std::size_t remove_non_finite(Scan& scan) {
    return std::erase_if(
        scan, [](const LidarPoint& pt) { return !pt.p_m.allFinite() || !std::isfinite(pt.t_s); });
}

std::size_t range_filter(Scan& scan, double min_range_m, double max_range_m) {
    const double lo2 = min_range_m * min_range_m;
    const double hi2 = max_range_m * max_range_m;
    return std::erase_if(scan, [lo2, hi2](const LidarPoint& pt) {
        const double r2 = pt.p_m.squaredNorm();
        return !(r2 >= lo2 && r2 <= hi2);
    });
}

std::size_t box_filter(Scan& scan, const Box& box, bool remove_inside) {
    return std::erase_if(scan, [&box, remove_inside](const LidarPoint& pt) {
        return box.contains(pt.p_m) == remove_inside;
    });
}

namespace {

// Output of one run of equal keys [first, last) of the sorted key/index list.
LidarPoint reduce_cell(std::span<const LidarPoint> in,
                       std::span<const std::pair<std::uint64_t, std::uint32_t>> cell,
                       VoxelRule rule) {
    Eigen::Vector3d sum_m = Eigen::Vector3d::Zero();
    double sum_t_s = 0.0;
    double sum_i = 0.0;
    for (const auto& [key, idx] : cell) {
        sum_m += in[idx].p_m;
        sum_t_s += in[idx].t_s;
        sum_i += static_cast<double>(in[idx].intensity);
    }
    const double n = static_cast<double>(cell.size());
    const Eigen::Vector3d centroid_m = sum_m / n;
    if (rule == VoxelRule::kCentroid) {
        return LidarPoint{centroid_m, sum_t_s / n, static_cast<float>(sum_i / n)};
    }
    double best_d2 = std::numeric_limits<double>::infinity();
    std::uint32_t best = cell.front().second;
    for (const auto& [key, idx] : cell) {
        const double d2 = (in[idx].p_m - centroid_m).squaredNorm();
        if (d2 < best_d2) {  // strict: the first of equals (lowest index) wins, deterministic
            best_d2 = d2;
            best = idx;
        }
    }
    return in[best];
}

}  // namespace

std::size_t voxel_downsample(std::span<const LidarPoint> in,
                             const VoxelParams& params,
                             Scan& out,
                             VoxelScratch& scratch) {
    out.clear();
    auto& keys = scratch.key_index;
    keys.clear();
    keys.reserve(in.size());
    const double inv_leaf = 1.0 / params.leaf_m;
    std::size_t unpackable = 0;
    VoxelCoord c;
    for (std::size_t i = 0; i < in.size(); ++i) {
        if (!voxel_coord(in[i].p_m, inv_leaf, c)) {
            ++unpackable;
            continue;
        }
        keys.emplace_back(pack_voxel(c), static_cast<std::uint32_t>(i));
    }
    // Sorting (key, index) pairs keeps the input order inside a cell, so the result does not
    // depend on the sort's stability.
    std::sort(keys.begin(), keys.end());
    const std::span<const std::pair<std::uint64_t, std::uint32_t>> all(keys);
    for (std::size_t first = 0; first < all.size();) {
        std::size_t last = first + 1;
        while (last < all.size() && all[last].first == all[first].first) ++last;
        out.push_back(reduce_cell(in, all.subspan(first, last - first), params.rule));
        first = last;
    }
    return unpackable;
}

PreprocessCounts preprocess(Scan& work,
                            const PreprocessParams& params,
                            Scan& out,
                            VoxelScratch& scratch) {
    PreprocessCounts counts;
    counts.in = work.size();
    counts.non_finite = remove_non_finite(work);
    counts.out_of_range = range_filter(work, params.min_range_m, params.max_range_m);
    if (params.remove_cage) counts.in_cage = box_filter(work, params.cage, true);
    counts.unpackable = voxel_downsample(work, params.voxel, out, scratch);
    counts.out = out.size();
    return counts;
}

}  // namespace tumble::filters
