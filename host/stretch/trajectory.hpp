// Intra-scan trajectories of the IMU body: the S1 prior by preintegration (paper §4.4), the
// node states, and the S3 interpolation used for deskewing. Also used by the ICP-SLAM
// baseline (docs/design.md "Stretch-ICP"): it deskews with the prior and moves it rigidly.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "imu/preintegration.hpp"
#include "imu/samples.hpp"

namespace tumble::stretch {

// Pose of the IMU body in the world (map) frame: p_w = q_w_b * p_b + p_w_m.
struct BodyPose {
    Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();

    BodyPose inverse() const;
    BodyPose operator*(const BodyPose& o) const;
    Eigen::Isometry3d isometry() const;
    static BodyPose from(const Eigen::Isometry3d& T);
};

// One node of an intra-scan trajectory. omega_b_radps is the bias-corrected gyro (or SAAVE)
// rate held at t_s: the preintegration's own input, not an estimate of the optimiser.
struct NodeState {
    double t_s = 0.0;
    Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_w_mps = Eigen::Vector3d::Zero();
    Eigen::Vector3d omega_b_radps = Eigen::Vector3d::Zero();

    BodyPose pose() const { return {q_w_b, p_w_m}; }
    imu::NavState nav() const { return {t_s, q_w_b, p_w_m, v_w_mps}; }
};

struct PriorParams {
    imu::NoiseParams noise;
    imu::Biases bias;
    // A sample closer than this to the scan start, the scan end or the previous node makes no
    // node of its own (it is integrated through): a factor over a few microseconds would carry
    // a near-zero covariance and dominate the normal equations.
    double min_node_spacing_s = 2e-4;
    // Window-centred stamps (rigsim's IMUs, docs/rigsim.md): a forward hold would lag the
    // prior by half a sample period (imu/samples.hpp).
    imu::SampleHold hold = imu::SampleHold::kCentred;
};

// S1: nodes at the previous scan's end time (the first state, copied bit for bit), at every
// IMU sample strictly inside the scan, and at the scan end; states chained by preintegration.
struct PriorTrajectory {
    std::vector<NodeState> states;
    std::vector<imu::Preintegrated> intervals;  // intervals[k]: states[k] -> states[k + 1]
};

// Throws std::invalid_argument on an empty sample span or t_end_s <= prev_end.t_s (edge
// checks: this runs once per scan, not per packet).
PriorTrajectory build_prior(const imu::NavState& prev_end,
                            std::span<const imu::ImuSample> samples,
                            double t_end_s,
                            const Eigen::Vector3d& g_w_mps2,
                            const PriorParams& params);

// S3 (as the authors' prototype deskews): linear position and slerped rotation between the
// two states bracketing t_s; clamped to the first/last state outside them.
BodyPose pose_at(std::span<const NodeState> states, double t_s);

// The ICP-SLAM baseline: every state moved by the world-frame correction Lambda (T' = Lambda T,
// velocities rotated). This is what makes its scan-boundary jumps.
std::vector<NodeState> moved_rigidly(std::span<const NodeState> states, const BodyPose& Lambda);

}  // namespace tumble::stretch
