// The map as a PCD file (docs/design.md data flow: "PCD map"), through PCL at the edge: binary
// pcl::PointNormal (x y z normal_x normal_y normal_z curvature), float precision.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "map/voxel_map.hpp"

namespace tumble::map {

/// Writes every map point with its normal (NaN normals stay NaN). Returns false on an I/O
/// error or an empty map (PCL's message goes to stderr).
bool save_map_pcd(const std::string& path, const VoxelMap& map);

/// Reads points and normals of a PCD with x y z and, if present, normal_x/y/z (else NaN).
/// Returns false if the file cannot be read.
bool load_pcd(const std::string& path,
              std::vector<Eigen::Vector3d>& points_m,
              std::vector<Eigen::Vector3d>& normals);

}  // namespace tumble::map
