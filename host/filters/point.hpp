// The point type of the host pipeline: a lidar return with its time offset from the scan start.
// Points are Eigen::Vector3d; pcl::PointCloud appears only at the edges (PCD files) and in tests.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace tumble::filters {

struct LidarPoint {
    Eigen::Vector3d p_m = Eigen::Vector3d::Zero();  ///< position in the cloud's frame [m]
    double t_s = 0.0;        ///< time from the scan start [s] (rs16.md §2 firing schedule)
    float intensity = 0.0F;  ///< reflectivity as the sensor reports it (0-255 on the RS-16)
};

using Scan = std::vector<LidarPoint>;

}  // namespace tumble::filters
