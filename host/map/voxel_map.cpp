#include "map/voxel_map.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdlib>

namespace tumble::map {

using filters::VoxelCoord;

VoxelMap::VoxelMap(const VoxelMapParams& params)
    : params_(params), inv_voxel_(1.0 / params.voxel_size_m) {
    for (int dz = -kMaxShell; dz <= kMaxShell; ++dz)
        for (int dy = -kMaxShell; dy <= kMaxShell; ++dy)
            for (int dx = -kMaxShell; dx <= kMaxShell; ++dx) {
                // A cell d steps away is at least (|d| - 1) cells from any query in cell 0.
                const auto gap = [](int d) {
                    return static_cast<double>(std::max(std::abs(d) - 1, 0));
                };
                const double g2 = gap(dx) * gap(dx) + gap(dy) * gap(dy) + gap(dz) * gap(dz);
                offsets_.push_back(Offset{dx, dy, dz, g2});
            }
    // The centre cell first, then by the lower bound, so the bound shrinks early.
    std::stable_sort(offsets_.begin(), offsets_.end(), [](const Offset& a, const Offset& b) {
        const int ca = std::abs(a.dx) + std::abs(a.dy) + std::abs(a.dz);
        const int cb = std::abs(b.dx) + std::abs(b.dy) + std::abs(b.dz);
        if (a.min_dist2_vox2 != b.min_dist2_vox2) return a.min_dist2_vox2 < b.min_dist2_vox2;
        return ca < cb;
    });
    knn_scratch_.resize(params_.normal_knn);
    pts_scratch_.reserve(params_.normal_knn);
}

std::uint32_t VoxelMap::Index::find(std::uint64_t key) const {
    if (keys_.empty()) return kNone;
    const std::size_t mask = keys_.size() - 1;
    for (std::size_t i = filters::VoxelKeyHash{}(key)&mask;; i = (i + 1) & mask) {
        if (keys_[i] == key) return slots_[i];
        if (keys_[i] == kEmpty) return kNone;
    }
}

void VoxelMap::Index::insert(std::uint64_t key, std::uint32_t slot) {
    if (2 * (used_ + 1) > keys_.size()) grow();
    const std::size_t mask = keys_.size() - 1;
    std::size_t i = filters::VoxelKeyHash{}(key)&mask;
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask;
    if (keys_[i] == kEmpty) ++used_;
    keys_[i] = key;
    slots_[i] = slot;
}

void VoxelMap::Index::grow() {
    std::vector<std::uint64_t> old_keys = std::move(keys_);
    std::vector<std::uint32_t> old_slots = std::move(slots_);
    const std::size_t cap = std::max<std::size_t>(1024, 2 * old_keys.size());  // power of two
    keys_.assign(cap, kEmpty);
    slots_.assign(cap, kNone);
    used_ = 0;
    for (std::size_t i = 0; i < old_keys.size(); ++i)
        if (old_keys[i] != kEmpty) insert(old_keys[i], old_slots[i]);
}

template <class Visit>
void VoxelMap::visit_cells(const Eigen::Vector3d& q_m,
                           double max_dist_m,
                           double& bound2_m2,
                           Visit&& visit) const {
    VoxelCoord k;
    if (!filters::voxel_coord(q_m, inv_voxel_, k)) return;
    const double v = params_.voxel_size_m;
    const double radius_m = std::min(max_dist_m, max_exact_radius_m());
    bound2_m2 = std::min(bound2_m2, radius_m * radius_m);
    const int shell = static_cast<int>(std::ceil(radius_m * inv_voxel_ - 1e-12));
    const double v2 = v * v;
    // Squared gap from q to the cell d steps away, per axis (d in [-shell, shell]), so the
    // box distance of a cell is three table look-ups.
    double gap2[3][2 * kMaxShell + 1];
    for (int a = 0; a < 3; ++a) {
        const double lo = q_m[a] - static_cast<double>(k[a]) * v;  // to the lower face
        const double hi = v - lo;                                  // to the upper face
        for (int d = -shell; d <= shell; ++d) {
            const double g = d > 0 ? hi + (d - 1) * v : (d < 0 ? lo + (-d - 1) * v : 0.0);
            gap2[a][d + kMaxShell] = g * g;
        }
    }
    for (const Offset& o : offsets_) {
        if (o.min_dist2_vox2 * v2 >= bound2_m2) break;  // sorted: no later cell can be closer
        if (std::abs(o.dx) > shell || std::abs(o.dy) > shell || std::abs(o.dz) > shell) continue;
        const double box2 =
            gap2[0][o.dx + kMaxShell] + gap2[1][o.dy + kMaxShell] + gap2[2][o.dz + kMaxShell];
        if (box2 >= bound2_m2) continue;
        const VoxelCoord c(k.x() + o.dx, k.y() + o.dy, k.z() + o.dz);
        const std::uint32_t slot = index_.find(filters::pack_voxel(c));
        if (slot != Index::kNone) visit(voxels_[slot]);
    }
}

bool VoxelMap::nearest(const Eigen::Vector3d& q_m, double max_dist_m, Neighbour& out) const {
    double bound2 = std::numeric_limits<double>::infinity();
    const MapPoint* best = nullptr;
    visit_cells(q_m, max_dist_m, bound2, [&](const Voxel& vox) {
        for (const MapPoint& pt : vox.points) {
            const double d2 = (pt.p_m - q_m).squaredNorm();
            if (d2 < bound2) {
                bound2 = d2;
                best = &pt;
            }
        }
    });
    if (best == nullptr) return false;
    out = Neighbour{best, bound2};
    return true;
}

std::size_t VoxelMap::knn(const Eigen::Vector3d& q_m,
                          double max_dist_m,
                          std::span<Neighbour> out) const {
    const std::size_t k = out.size();
    if (k == 0) return 0;
    std::size_t n = 0;
    double bound2 = std::numeric_limits<double>::infinity();
    visit_cells(q_m, max_dist_m, bound2, [&](const Voxel& vox) {
        for (const MapPoint& pt : vox.points) {
            const double d2 = (pt.p_m - q_m).squaredNorm();
            if (d2 >= bound2) continue;
            // Insertion into the sorted list; equal distances keep visiting order.
            std::size_t i = std::min(n, k - 1);
            while (i > 0 && out[i - 1].dist2_m2 > d2) {
                out[i] = out[i - 1];
                --i;
            }
            out[i] = Neighbour{&pt, d2};
            if (n < k) ++n;
            if (n == k) bound2 = out[k - 1].dist2_m2;
        }
    });
    return n;
}

bool plane_normal(std::span<const Eigen::Vector3d> pts_m, Eigen::Vector3d& normal) {
    if (pts_m.size() < 3) return false;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : pts_m) mean += p;
    mean /= static_cast<double>(pts_m.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : pts_m) {
        const Eigen::Vector3d d = p - mean;
        cov.noalias() += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending eigenvalues
    normal = eig.eigenvectors().col(0).normalized();
    return normal.allFinite();
}

bool VoxelMap::compute_normal(MapPoint& pt, const Eigen::Vector3d& viewpoint_m) {
    const std::size_t n = knn(pt.p_m, params_.normal_max_radius_m, knn_scratch_);
    if (n < std::max<std::size_t>(params_.normal_min_neighbours, 3)) return false;
    pts_scratch_.clear();
    for (std::size_t i = 0; i < n; ++i) pts_scratch_.push_back(knn_scratch_[i].point->p_m);
    Eigen::Vector3d normal;
    if (!plane_normal(pts_scratch_, normal)) return false;
    if (normal.dot(viewpoint_m - pt.p_m) < 0.0) normal = -normal;
    pt.normal = normal;
    return true;
}

InsertStats VoxelMap::insert(std::span<const Eigen::Vector3d> points_m,
                             const Eigen::Vector3d& viewpoint_m) {
    InsertStats st;
    st.offered = points_m.size();
    const double spacing2 = params_.min_point_spacing_m * params_.min_point_spacing_m;
    new_points_.clear();
    VoxelCoord c;
    for (const Eigen::Vector3d& p : points_m) {
        if (!p.allFinite() || !filters::voxel_coord(p, inv_voxel_, c)) {
            ++st.dropped_invalid;
            continue;
        }
        const std::uint64_t key = filters::pack_voxel(c);
        std::uint32_t slot = index_.find(key);
        if (slot == Index::kNone) {
            slot = static_cast<std::uint32_t>(voxels_.size());
            voxels_.push_back(Voxel{c, {}});
            voxels_.back().points.reserve(params_.max_points_per_voxel);
            index_.insert(key, slot);
        }
        Voxel& vox = voxels_[slot];
        if (vox.points.size() >= params_.max_points_per_voxel) {
            ++st.dropped_full;
            continue;
        }
        const bool too_close =
            std::any_of(vox.points.begin(), vox.points.end(), [&](const MapPoint& q) {
                return (q.p_m - p).squaredNorm() < spacing2;
            });
        if (too_close) {
            ++st.dropped_spacing;
            continue;
        }
        vox.points.push_back(MapPoint{p, MapPoint{}.normal});
        new_points_.push_back(&vox.points.back());
        ++st.added;
    }
    num_points_ += st.added;
    // Normals after all points are in, so a new point sees the whole new scan (paper §5.2:
    // normals are a map post-filter, computed after merging).
    for (MapPoint* pt : new_points_) {
        if (compute_normal(*pt, viewpoint_m)) {
            ++st.normals_computed;
        } else {
            ++st.normals_missing;
        }
    }
    return st;
}

std::size_t VoxelMap::remove_far(const Eigen::Vector3d& centre_m, double max_dist_m) {
    const double max2 = max_dist_m * max_dist_m;
    const double v = params_.voxel_size_m;
    const auto far = [&](const Voxel& vox) {
        const Eigen::Vector3d centre = (vox.coord.cast<double>().array() + 0.5) * v;
        return (centre - centre_m).squaredNorm() > max2;
    };
    // Called every few scans: nothing far is the common case and costs one pass, not an index
    // rebuild.
    if (std::none_of(voxels_.begin(), voxels_.end(), far)) return 0;
    std::size_t removed = 0;
    std::erase_if(voxels_, [&](const Voxel& vox) {
        if (!far(vox)) return false;
        removed += vox.points.size();
        return true;
    });
    num_points_ -= removed;
    // Rare and O(map) anyway: rebuild the index over the compacted cells.
    index_.clear();
    for (std::size_t i = 0; i < voxels_.size(); ++i)
        index_.insert(filters::pack_voxel(voxels_[i].coord), static_cast<std::uint32_t>(i));
    return removed;
}

void VoxelMap::recompute_all_normals(const Eigen::Vector3d& viewpoint_m) {
    for (Voxel& vox : voxels_)
        for (MapPoint& pt : vox.points)
            if (!compute_normal(pt, viewpoint_m)) pt.normal = MapPoint{}.normal;
}

}  // namespace tumble::map
