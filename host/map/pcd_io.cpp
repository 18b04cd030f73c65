#include "map/pcd_io.hpp"

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <limits>

namespace tumble::map {

bool save_map_pcd(const std::string& path, const VoxelMap& map) {
    pcl::PointCloud<pcl::PointNormal> cloud;
    cloud.reserve(map.size());
    map.for_each([&cloud](const MapPoint& pt) {
        pcl::PointNormal q;
        q.getVector3fMap() = pt.p_m.cast<float>();
        q.getNormalVector3fMap() = pt.normal.cast<float>();
        q.curvature = 0.0F;
        cloud.push_back(q);
    });
    cloud.width = static_cast<std::uint32_t>(cloud.size());
    cloud.height = 1;
    cloud.is_dense = false;           // normals may be NaN
    if (cloud.empty()) return false;  // PCL refuses to write a cloud without data
    return pcl::io::savePCDFileBinary(path, cloud) == 0;
}

bool load_pcd(const std::string& path,
              std::vector<Eigen::Vector3d>& points_m,
              std::vector<Eigen::Vector3d>& normals) {
    pcl::PCLPointCloud2 blob;
    if (pcl::io::loadPCDFile(path, blob) != 0) return false;
    bool has_normals = false;
    for (const auto& f : blob.fields) has_normals = has_normals || f.name == "normal_x";
    pcl::PointCloud<pcl::PointNormal> cloud;
    pcl::fromPCLPointCloud2(blob, cloud);
    points_m.clear();
    normals.clear();
    points_m.reserve(cloud.size());
    normals.reserve(cloud.size());
    const Eigen::Vector3d nan = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    for (const auto& q : cloud) {
        points_m.push_back(q.getVector3fMap().cast<double>());
        normals.push_back(has_normals ? Eigen::Vector3d(q.getNormalVector3fMap().cast<double>())
                                      : nan);
    }
    return true;
}

}  // namespace tumble::map
