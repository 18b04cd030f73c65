// The voxel hash map against PCL oracles (KdTreeFLANN, NormalEstimation) and its own contract:
// incremental inserts equal a batch build, the per-voxel cap, far-voxel removal, PCD round trip.
#include <gtest/gtest.h>
#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

#include "filters/filters.hpp"
#include "map/pcd_io.hpp"
#include "map/voxel_map.hpp"
#include "synthetic_scene.hpp"

namespace tumble::map {
namespace {

using testing::pose;

// Registered (map-frame) scans of the yard from a few poses, 0.15 m voxel filtered, in
// float-representable coordinates so PCL's float clouds hold exactly the same points.
std::vector<std::vector<Eigen::Vector3d>> yard_scans(int count) {
    const auto scene = testing::yard_scene();
    std::vector<std::vector<Eigen::Vector3d>> scans;
    filters::VoxelScratch scratch;
    for (int i = 0; i < count; ++i) {
        const Eigen::Isometry3d T =
            pose(-6.0 + 1.3 * i, 0.7 * std::sin(i), 1.0 + 0.05 * i, 0.02 * i, -0.03 * i, 0.25 * i);
        testing::LidarPattern pat;
        pat.range_noise_m = 0.02;
        const filters::Scan raw = testing::scan_from(scene, T, pat, 10U + static_cast<unsigned>(i));
        filters::Scan ds;
        filters::voxel_downsample(raw, {}, ds, scratch);
        std::vector<Eigen::Vector3d> pts;
        for (const auto& p : ds) pts.push_back((T * p.p_m).cast<float>().cast<double>());
        scans.push_back(std::move(pts));
    }
    return scans;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const VoxelMap& m, std::vector<const MapPoint*>& order) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
    m.for_each([&](const MapPoint& pt) {
        c->push_back(pcl::PointXYZ(static_cast<float>(pt.p_m.x()),
                                   static_cast<float>(pt.p_m.y()),
                                   static_cast<float>(pt.p_m.z())));
        order.push_back(&pt);
    });
    return c;
}

double angle_up_to_sign(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::min(1.0, std::fabs(a.normalized().dot(b.normalized()))));
}

class MapOracle : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto scans = yard_scans(3);
        std::vector<Eigen::Vector3d> all;
        for (const auto& s : scans) all.insert(all.end(), s.begin(), s.end());
        map_.insert(all, Eigen::Vector3d(0, 0, 1));  // one batch: normals see the final map
        cloud_ = to_pcl(map_, order_);
        kd_.setInputCloud(cloud_);
    }
    VoxelMap map_;
    std::vector<const MapPoint*> order_;
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud_;
    pcl::KdTreeFLANN<pcl::PointXYZ> kd_;
};

// Same neighbours as a kd-tree over all map points, for radii up to the exact limit. FLANN
// compares float distances, so its answers are recomputed in double; two neighbours whose
// distances differ by less than float rounding (1e-6 relative) may swap, hence the distance
// comparison at 1e-6 relative instead of identity.
TEST_F(MapOracle, NearestAndKnnMatchKdTreeFlann) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ux(-14.0, 14.0), uy(-11.0, 11.0), uz(-0.2, 4.0);
    int found = 0;
    for (int i = 0; i < 3000; ++i) {
        const Eigen::Vector3d q =
            Eigen::Vector3d(ux(rng), uy(rng), uz(rng)).cast<float>().cast<double>();
        const pcl::PointXYZ qp(
            static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()));
        pcl::Indices idx(20);
        std::vector<float> d2f(20);
        ASSERT_EQ(kd_.nearestKSearch(qp, 20, idx, d2f), 20);
        const double radius = 1.0;
        // nearest
        Neighbour nb;
        const double kd1 = (order_[static_cast<std::size_t>(idx[0])]->p_m - q).squaredNorm();
        const bool got = map_.nearest(q, radius, nb);
        if (kd1 <= radius * radius) {
            ASSERT_TRUE(got) << i;
            EXPECT_NEAR(nb.dist2_m2, kd1, 1e-6 * kd1 + 1e-12) << i;
            ++found;
        } else {
            EXPECT_FALSE(got) << i;
        }
        // 20 nearest within the radius
        std::vector<Neighbour> out(20);
        const std::size_t n = map_.knn(q, radius, out);
        std::size_t kd_n = 0;
        for (std::size_t j = 0; j < 20; ++j) {
            const double d2 = (order_[static_cast<std::size_t>(idx[j])]->p_m - q).squaredNorm();
            if (d2 > radius * radius) break;
            ++kd_n;
            if (j < n) {
                EXPECT_NEAR(out[j].dist2_m2, d2, 1e-6 * d2 + 1e-12) << i << " " << j;
            }
        }
        EXPECT_EQ(n, kd_n) << i;
    }
    EXPECT_GT(found, 500);  // the comparison covered real hits, not only empty space
}

// Normals: the same 20 neighbours as PCL's kd-tree, and PCL's own double-precision plane fit
// (computeMeanAndCovarianceMatrix + eigen33) gives the same normal to 1e-6 rad up to sign.
// Excluded: points whose 20th neighbour is beyond the map's normal radius (ours then uses
// fewer) and near-degenerate neighbourhoods (smallest two eigenvalues within 1e-3 of the
// largest), where the eigenvector itself is ill-conditioned. pcl::NormalEstimation works in
// float: its covariance of coordinates ~10 m carries ~1e-6 relative error, so it is held to
// 1e-3 rad.
TEST_F(MapOracle, NormalsMatchPclOnTheSame20Neighbours) {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(cloud_);
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    ne.setSearchMethod(tree);
    ne.setKSearch(20);
    pcl::PointCloud<pcl::Normal> pcl_normals;
    ne.compute(pcl_normals);
    int compared = 0;
    double worst_double = 0.0;
    double worst_float = 0.0;
    for (std::size_t i = 0; i < order_.size(); i += 7) {
        const MapPoint& mp = *order_[i];
        pcl::Indices idx(20);
        std::vector<float> d2f(20);
        ASSERT_EQ(kd_.nearestKSearch((*cloud_)[i], 20, idx, d2f), 20);
        const double r20 =
            std::sqrt((order_[static_cast<std::size_t>(idx[19])]->p_m - mp.p_m).squaredNorm());
        if (r20 >= map_.params().normal_max_radius_m - 1e-6) continue;
        Eigen::Matrix3d cov;
        Eigen::Vector4d centroid;
        ASSERT_EQ(pcl::computeMeanAndCovarianceMatrix(*cloud_, idx, cov, centroid), 20U);
        double lambda = 0.0;
        Eigen::Vector3d n_pcl;
        pcl::eigen33(cov, lambda, n_pcl);
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
        if ((eig.eigenvalues()[1] - eig.eigenvalues()[0]) < 1e-3 * eig.eigenvalues()[2]) continue;
        ASSERT_TRUE(mp.has_normal());
        worst_double = std::max(worst_double, angle_up_to_sign(mp.normal, n_pcl));
        const auto& nf = pcl_normals[i];
        worst_float = std::max(
            worst_float,
            angle_up_to_sign(
                mp.normal, Eigen::Vector3f(nf.normal_x, nf.normal_y, nf.normal_z).cast<double>()));
        ++compared;
    }
    EXPECT_GT(compared, 500);
    EXPECT_LT(worst_double, 1e-6);
    EXPECT_LT(worst_float, 1e-3);
    std::printf(
        "normals: %d compared, worst %.2e rad vs PCL double, %.2e rad vs NormalEstimation\n",
        compared,
        worst_double,
        worst_float);
}

TEST(VoxelMap, IncrementalInsertEqualsBatchBuild) {
    const auto scans = yard_scans(10);
    VoxelMap inc;
    std::vector<Eigen::Vector3d> all;
    for (const auto& s : scans) {
        inc.insert(s, Eigen::Vector3d(0, 0, 1));
        all.insert(all.end(), s.begin(), s.end());
    }
    VoxelMap batch;
    batch.insert(all, Eigen::Vector3d(0, 0, 1));
    ASSERT_EQ(inc.size(), batch.size());
    ASSERT_EQ(inc.voxel_count(), batch.voxel_count());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ux(-14.0, 14.0), uy(-11.0, 11.0), uz(-0.2, 4.0);
    for (int i = 0; i < 5000; ++i) {
        const Eigen::Vector3d q(ux(rng), uy(rng), uz(rng));
        Neighbour a, b;
        const bool ga = inc.nearest(q, 1.0, a);
        ASSERT_EQ(ga, batch.nearest(q, 1.0, b));
        if (ga) {
            EXPECT_EQ(a.point->p_m, b.point->p_m);  // same point, bit for bit
        }
    }
}

TEST(VoxelMap, VoxelCapAndSpacingRespected) {
    VoxelMapParams p;
    p.max_points_per_voxel = 5;
    p.min_point_spacing_m = 0.05;
    VoxelMap m(p);
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < 8; ++i) pts.emplace_back(0.05 + 0.06 * i, 0.1, 0.1);  // one 0.5 m cell
    pts.emplace_back(0.051, 0.1, 0.1);                                        // too close
    const InsertStats st = m.insert(pts, Eigen::Vector3d::Zero());
    EXPECT_EQ(st.added, 5U);
    EXPECT_EQ(st.dropped_full, 4U);  // points 6..8 and the close one, which arrives when full
    EXPECT_EQ(m.size(), 5U);
    VoxelMap m2(p);
    const std::vector<Eigen::Vector3d> close = {{0.1, 0.1, 0.1}, {0.12, 0.1, 0.1}, {0.2, 0.1, 0.1}};
    const InsertStats st2 = m2.insert(close, Eigen::Vector3d::Zero());
    EXPECT_EQ(st2.added, 2U);
    EXPECT_EQ(st2.dropped_spacing, 1U);
    // And on real scans: no cell above the default cap of 20.
    VoxelMap m3;
    for (const auto& s : yard_scans(6)) m3.insert(s, Eigen::Vector3d(0, 0, 1));
    std::map<std::tuple<std::int64_t, std::int64_t, std::int64_t>, std::size_t> per_cell;
    m3.for_each([&](const MapPoint& pt) {
        filters::VoxelCoord c;
        ASSERT_TRUE(filters::voxel_coord(pt.p_m, 1.0 / m3.params().voxel_size_m, c));
        ++per_cell[{c.x(), c.y(), c.z()}];
    });
    for (const auto& [cell, n] : per_cell) EXPECT_LE(n, 20U);
    EXPECT_EQ(per_cell.size(), m3.voxel_count());
}

TEST(VoxelMap, RemoveFarDropsOnlyDistantCells) {
    VoxelMap m;
    for (const auto& s : yard_scans(2)) m.insert(s, Eigen::Vector3d(0, 0, 1));
    const std::size_t before = m.size();
    std::size_t expected_left = 0;
    m.for_each([&](const MapPoint& pt) {
        filters::VoxelCoord c = filters::VoxelCoord::Zero();
        EXPECT_TRUE(filters::voxel_coord(pt.p_m, 2.0, c));
        const Eigen::Vector3d centre = (c.cast<double>().array() + 0.5) * 0.5;
        if (centre.norm() <= 8.0) ++expected_left;
    });
    const std::size_t removed = m.remove_far(Eigen::Vector3d::Zero(), 8.0);
    EXPECT_EQ(m.size(), expected_left);
    EXPECT_EQ(removed, before - expected_left);
    EXPECT_GT(removed, 0U);
    Neighbour nb;
    EXPECT_FALSE(m.nearest(Eigen::Vector3d(14.9, 0, 1), 0.5, nb));  // the far wall is gone
}

// The insert cost follows the scan, not the map: per-insert time and normals computed while
// the map grows tenfold. Printed, not asserted (machine-dependent); asserted is that each insert
// computes normals for its own new points only.
TEST(VoxelMap, InsertCostScalesWithTheScan) {
    const auto scans = yard_scans(30);
    VoxelMap m;
    std::printf(
        "%6s %9s %9s %9s %9s %9s\n", "scan", "map_pts", "added", "normals", "ms", "us/added");
    for (std::size_t i = 0; i < scans.size(); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        const InsertStats st = m.insert(scans[i], Eigen::Vector3d(0, 0, 1));
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        EXPECT_EQ(st.normals_computed + st.normals_missing, st.added);
        if (i % 5 == 0 || i + 1 == scans.size())
            std::printf("%6zu %9zu %9zu %9zu %9.2f %9.2f\n",
                        i,
                        m.size(),
                        st.added,
                        st.normals_computed,
                        ms,
                        1e3 * ms / static_cast<double>(std::max<std::size_t>(st.added, 1)));
    }
}

TEST(VoxelMap, PcdRoundTrip) {
    VoxelMap m;
    m.insert(yard_scans(1)[0], Eigen::Vector3d(0, 0, 1));
    const auto path = std::filesystem::temp_directory_path() / "tumble_map_test.pcd";
    ASSERT_TRUE(save_map_pcd(path.string(), m));
    std::vector<Eigen::Vector3d> pts, normals;
    ASSERT_TRUE(load_pcd(path.string(), pts, normals));
    ASSERT_EQ(pts.size(), m.size());
    std::size_t i = 0;
    m.for_each([&](const MapPoint& pt) {  // same order: for_each order is stable without edits
        EXPECT_EQ(pts[i], pt.p_m) << i;   // the points are float-representable: exact
        if (pt.has_normal()) {
            EXPECT_LT((normals[i] - pt.normal).norm(), 1e-6) << i;  // float precision
        }
        ++i;
    });
    std::filesystem::remove(path);
    VoxelMap empty;
    EXPECT_FALSE(save_map_pcd(path.string(), empty));
}

}  // namespace
}  // namespace tumble::map
