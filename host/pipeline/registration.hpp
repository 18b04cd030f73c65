// Scan registration, the two methods of docs/design.md "Stretch-ICP" behind one interface:
//   IcpRegistration      ICP-SLAM, the baseline: deskew with the IMU-integrated intra-scan
//                        trajectory (S1), rigid ICP, the whole trajectory moved rigidly by the
//                        result (the scan-boundary jumps come from there);
//   StretchRegistration  Stretch-ICP (paper §4): the Data Stretcher bends the IMU prior from
//                        the previous end pose to the registered end pose and every point is
//                        deskewed on the stretched trajectory; by default after a rigid ICP,
//                        or (StretchScheme::kPerIteration) at every ICP iteration with the
//                        quadratic time weights (t_i/T)^2 of paper §5.2 (docs/stretch.md).
// States are of the IMU body in the map frame; T_imu_lidar places the lidar on it.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "filters/point.hpp"
#include "icp/icp.hpp"
#include "map/voxel_map.hpp"
#include "stretch/data_stretcher.hpp"
#include "stretch/trajectory.hpp"

namespace tumble::pipeline {

struct RegistrationInput {
    /// Filtered points in the lidar frame, raw (skewed), t_s from prev_end.t_s.
    std::span<const filters::LidarPoint> points;
    imu::NavState prev_end;  ///< the previous scan's last state (body), or the initial state
    double t_end_s = 0.0;    ///< the scan's last point time
    std::span<const imu::ImuSample> samples;
    Eigen::Vector3d g_w_mps2 = Eigen::Vector3d(0.0, 0.0, -9.80665);
};

/// What a registration reports of itself; the mapper's per-scan report carries it whole.
struct RegistrationSummary {
    icp::IcpResult icp;
    bool ran_icp = false;  ///< false for the first scan (empty map): the prior is taken
    bool accepted = true;  ///< false: ICP failed, the prior trajectory is kept
    std::string failure;   ///< why, when not accepted
    int stretch_solves = 0;
    int stretch_iterations = 0;
    double stretch_time_s = 0.0;
    double max_stretch_end_error_m = 0.0;
    /// Stretch-ICP: the stretch failed (Ceres unusable or the end target missed), or the
    /// per-iteration loop failed: this scan took the rigid ICP result instead (docs/stretch.md).
    bool stretch_fallback = false;
    /// Thread CPU time of the deskew outside the ICP loop (ICP-SLAM's S1 deskew; the first
    /// scan's) [s]. Stretch-ICP's per-iteration re-deskew is in icp.time_place_s.
    double time_deskew_s = 0.0;
};

struct RegistrationOutput : RegistrationSummary {
    std::vector<stretch::NodeState> states;     ///< body states, first = prev_end bit for bit
    std::vector<Eigen::Vector3d> points_map_m;  ///< the reading placed in the map
    /// Prior covariance of each state's velocity, world frame [m^2/s^2] (docs/rigmap.md).
    std::vector<Eigen::Matrix3d> cov_v_m2ps2;
};

/// How Stretch-ICP couples ICP and the Data Stretcher (docs/stretch.md "Registration schemes").
enum class StretchScheme {
    kRigidThenStretch,  ///< rigid ICP of the prior-deskewed scan, then one stretch to its end
    kPerIteration,      ///< the paper's loop: a stretch at every ICP iteration, time weights
};

struct RegistrationParams {
    icp::IcpParams icp;
    StretchScheme stretch_scheme = StretchScheme::kRigidThenStretch;
    /// A stretch missing its end target by more than this [m, rad] falls back to rigid ICP.
    double max_stretch_end_error_m = 1e-3;
    /// Both methods: share of the registration's end-position correction, per second of scan,
    /// added to the IMU-carried velocity for the next prior [1] (docs/stretch.md "Velocity
    /// feedback"). 0 = open-loop IMU velocity (drifted to 0.7-7 m/s at rest on rigsim, and the
    /// ICP then took 30-40 iterations a scan at rest); 2 is the full correction and diverged;
    /// 0.5 was best on the rigsim runs measured.
    double velocity_feedback_gain = 0.5;
    stretch::StretcherParams stretcher;  ///< .prior is shared by both methods
    Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
};

class Registration {
  public:
    virtual ~Registration() = default;
    virtual const char* name() const = 0;
    /// Registers one scan to `map` (an empty map: the prior is returned, points deskewed).
    virtual void register_scan(const RegistrationInput& in,
                               const map::VoxelMap& map,
                               RegistrationOutput& out) = 0;
};

std::unique_ptr<Registration> make_icp_registration(const RegistrationParams& p);
std::unique_ptr<Registration> make_stretch_registration(const RegistrationParams& p);

/// Velocity covariance along a prior: sigma_v0^2 I at the first node plus the preintegrated
/// velocity covariance of every interval, rotated into the world frame.
std::vector<Eigen::Matrix3d> prior_velocity_covariance(const stretch::PriorTrajectory& prior,
                                                       double sigma_v0_mps);

/// Places every point at its own time on `states` (body), through T_imu_lidar, in the map.
void deskew_to_map(std::span<const filters::LidarPoint> points,
                   double t0_s,
                   std::span<const stretch::NodeState> states,
                   const Eigen::Isometry3d& T_imu_lidar,
                   std::span<Eigen::Vector3d> out);

}  // namespace tumble::pipeline
