// Input filters against their definitions and against PCL's VoxelGrid as the oracle.
#include "filters/filters.hpp"

#include <gtest/gtest.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "filters/voxel_key.hpp"
#include "synthetic_scene.hpp"

namespace tumble::filters {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

LidarPoint pt(double x, double y, double z, double t = 0.0) { return {{x, y, z}, t, 1.0F}; }

TEST(Filters, NonFiniteRemovedAndCounted) {
    Scan s = {pt(1, 2, 3),
              pt(kNaN, 0, 0),
              pt(0, kInf, 0),
              pt(4, 5, 6),
              pt(0, 0, -kInf),
              pt(1, 1, 1, kNaN)};
    EXPECT_EQ(remove_non_finite(s), 4U);
    ASSERT_EQ(s.size(), 2U);
    EXPECT_EQ(s[0].p_m, Eigen::Vector3d(1, 2, 3));  // order kept
    EXPECT_EQ(s[1].p_m, Eigen::Vector3d(4, 5, 6));
}

TEST(Filters, RangeLimits) {
    Scan s = {pt(0.1, 0, 0), pt(0, 0.5, 0), pt(0, 0, 149.0), pt(200, 0, 0)};
    EXPECT_EQ(range_filter(s, 0.3, 150.0), 2U);
    ASSERT_EQ(s.size(), 2U);
    EXPECT_DOUBLE_EQ(s[0].p_m.y(), 0.5);
}

TEST(Filters, CageBoxRemovesInsideOnly) {
    const Box cage = default_cage_box();
    Scan s = {pt(0, 0, 0),
              pt(0.49, -0.39, 0.22),
              pt(0.51, 0, 0),
              pt(0, 0.41, 0),
              pt(0, 0, -0.28),
              pt(0.5, 0.4, 0.23) /* on the corner: inside (closed box) */,
              pt(3, 2, 1)};
    Scan crop = s;
    EXPECT_EQ(box_filter(s, cage, /*remove_inside=*/true), 3U);
    EXPECT_EQ(s.size(), 4U);
    for (const auto& p : s) EXPECT_FALSE(cage.contains(p.p_m));
    EXPECT_EQ(box_filter(crop, cage, /*remove_inside=*/false), 4U);
    EXPECT_EQ(crop.size(), 3U);
}

// A lidar-like cloud in float-representable coordinates (so PCL's float cloud holds exactly
// our points), plus a dense random blob so cells hold many points. The yard's walls lie on
// multiples of 0.15 m (x = 15, y = 12): a point on a cell face is where float (PCL) and double
// (ours) floor(x / leaf) legitimately disagree, so the cloud is shifted off the faces.
Scan oracle_cloud() {
    const auto scene = testing::yard_scene();
    Scan s = testing::scan_from(scene, testing::pose(0.5, -1.0, 1.2, 0.05, -0.03, 0.4));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 5000; ++i) s.push_back(pt(2.0 + u(rng), 3.0 + u(rng), 0.5 + u(rng), 0.05));
    const Eigen::Vector3d off(0.0123, 0.0456, 0.0789);
    for (auto& p : s) p.p_m = (p.p_m + off).cast<float>().cast<double>();
    return s;
}

TEST(Filters, VoxelGridMatchesPclVoxelGrid) {
    const Scan in = oracle_cloud();
    Scan out;
    VoxelScratch scratch;
    EXPECT_EQ(voxel_downsample(in, VoxelParams{}, out, scratch), 0U);

    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : in)
        cloud->push_back(pcl::PointXYZ(static_cast<float>(p.p_m.x()),
                                       static_cast<float>(p.p_m.y()),
                                       static_cast<float>(p.p_m.z())));
    pcl::VoxelGrid<pcl::PointXYZ> vg;
    vg.setInputCloud(cloud);
    vg.setLeafSize(0.15F, 0.15F, 0.15F);
    pcl::PointCloud<pcl::PointXYZ> pcl_out;
    vg.filter(pcl_out);
    ASSERT_EQ(out.size(), pcl_out.size());

    // 1. Membership: PCL's cell of every point (its float floor(x / leaf)) equals ours (double).
    //    They could differ only for a point within float rounding of a cell face; with this
    //    fixed cloud none is.
    std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> pcl_cells;
    for (const auto& p : in) {
        const Eigen::Vector3i g = vg.getGridCoordinates(static_cast<float>(p.p_m.x()),
                                                        static_cast<float>(p.p_m.y()),
                                                        static_cast<float>(p.p_m.z()));
        VoxelCoord c;
        ASSERT_TRUE(voxel_coord(p.p_m, 1.0 / 0.15, c));
        ASSERT_EQ(c.cast<int>(), g);
        auto& cell = pcl_cells[{g.z(), g.y(), g.x()}];  // z-major, the order of both outputs
        if (cell.second == 0) cell.first.setZero();
        cell.first += p.p_m;
        ++cell.second;
    }
    ASSERT_EQ(pcl_cells.size(), out.size());
    // 2. Centroid rule: the double mean over PCL's cells equals ours to 1e-9 m (both double
    //    sums of at most a few hundred points of magnitude < 30 m: error ~1e-13 m).
    // 3. PCL's own output accumulates in float: |error| <= n * eps_f * |x| ~ 300 * 6e-8 * 30 m
    //    = 5e-4 m in the worst case; observed well below 1e-5 m, which we assert.
    std::size_t i = 0;
    double worst_pcl = 0.0;
    for (const auto& [key, cell] : pcl_cells) {
        const Eigen::Vector3d mean = cell.first / cell.second;
        EXPECT_LT((out[i].p_m - mean).norm(), 1e-9) << i;
        const Eigen::Vector3d pcl_p = pcl_out[i].getVector3fMap().cast<double>();
        worst_pcl = std::max(worst_pcl, (out[i].p_m - pcl_p).norm());
        ++i;
    }
    EXPECT_LT(worst_pcl, 1e-5);
    RecordProperty("worst_vs_pcl_float_m", std::to_string(worst_pcl));
}

TEST(Filters, VoxelNearestToCentroidKeepsAMeasuredPointAndItsTime) {
    // Three points in one 0.15 m cell; the centroid is (0.05, 0.05, 0.05).
    const Scan in = {pt(0.01, 0.01, 0.01, 0.01),
                     pt(0.06, 0.05, 0.04, 0.02),
                     pt(0.08, 0.09, 0.1, 0.09),
                     pt(1.0, 1.0, 1.0, 0.05)};
    Scan out;
    VoxelScratch scratch;
    voxel_downsample(in, {0.15, VoxelRule::kNearestToCentroid}, out, scratch);
    ASSERT_EQ(out.size(), 2U);
    EXPECT_EQ(out[0].p_m, in[1].p_m);
    EXPECT_EQ(out[0].t_s, 0.02);
    voxel_downsample(in, {0.15, VoxelRule::kCentroid}, out, scratch);
    ASSERT_EQ(out.size(), 2U);
    EXPECT_NEAR(out[0].t_s, 0.04, 1e-15);  // mean time of the cell
    EXPECT_NEAR(out[0].p_m.x(), 0.05, 1e-15);
}

TEST(Filters, VoxelUnpackableCoordinatesCounted) {
    const Scan in = {pt(1e9, 0, 0), pt(0, 0, 0)};
    Scan out;
    VoxelScratch scratch;
    EXPECT_EQ(voxel_downsample(in, {}, out, scratch), 1U);
    EXPECT_EQ(out.size(), 1U);
}

TEST(Filters, PreprocessCountsEveryClass) {
    Scan s = testing::scan_from(testing::yard_scene(), testing::pose(0, 0, 1.0, 0, 0, 0));
    const std::size_t raw = s.size();
    s.push_back(pt(kNaN, 0, 0));
    s.push_back(pt(0.2, 0.1, 0.0));   // in the cage and closer than 0.3 m
    s.push_back(pt(0.45, 0.0, 0.1));  // in the cage only
    Scan out;
    VoxelScratch scratch;
    const PreprocessCounts c = preprocess(s, PreprocessParams{}, out, scratch);
    EXPECT_EQ(c.in, raw + 3);
    EXPECT_EQ(c.non_finite, 1U);
    EXPECT_EQ(c.out_of_range, 1U);
    EXPECT_EQ(c.in_cage, 1U);
    EXPECT_EQ(c.out, out.size());
    EXPECT_LT(out.size(), raw);  // the voxel grid thins the near field
    std::printf("scan: %zu raw points -> %zu after the 0.15 m voxel grid\n", raw, out.size());
}

}  // namespace
}  // namespace tumble::filters
