// The Data Stretcher of Stretch-ICP (paper §4.4; docs/design.md "Stretch-ICP"). Per scan:
//   begin_scan(): S1, the prior intra-scan trajectory from the previous scan's end state by
//                 preintegration, and the factor graph B + velocity prior + I + S (built once).
//   stretch():    S2, at every ICP iteration, solve with the stretching factor's target
//                 T_t^-1 Lambda_i T-check_{t+s}, warm-started from the previous solution.
//   pose_at():    S3, the stretched pose at any time of the scan, for deskewing points.
// All poses are of the IMU body in the world frame. A world-frame ICP correction applies the
// same to the body and the lidar (Lambda T_w_l T_l_b = (Lambda T_w_l) T_l_b), so the caller may
// pass Lambda * prior_end_pose() directly.
#pragma once

#include <ceres/ceres.h>

#include <memory>
#include <span>
#include <vector>

#include "stretch/factors.hpp"
#include "stretch/trajectory.hpp"

namespace tumble::stretch {

enum class LinearSolver { kSparseNormalCholesky, kDenseQr };

struct StretcherParams {
    PriorParams prior;  // noise densities, biases, node spacing
    // Velocity prior on the first node [m/s]. The prototype's `linearVelocityNoise`; its value
    // is not public. 0.1 m/s lets the stretch adjust the boundary velocity a little (most of a
    // position correction goes there: the accelerometer noise is 6 mm/s^2 per sample).
    double velocity_prior_sigma_mps = 0.1;
    // Stretching factor sigma [m and rad]. The paper's sigma^2 = 1e-24 is a hard constraint
    // in effect and would put weights of 1e12 in the normal equations; 1e-6 is held to
    // ~1e-6 and keeps Ceres' Cholesky well conditioned (docs/stretch.md).
    double stretch_sigma = 1e-6;
    int max_iterations = 10;  // the graph is nearly linear: 1-3 LM steps in practice
    LinearSolver solver = LinearSolver::kSparseNormalCholesky;
};

struct StretchReport {
    bool converged = false;  // Ceres' termination type is CONVERGENCE
    bool usable = false;     // Ceres' Summary::IsSolutionUsable()
    int iterations = 0;
    double solve_time_s = 0.0;  // wall time of ceres::Solve
    double initial_cost = 0.0;
    double final_cost = 0.0;
    double end_rotation_error_rad = 0.0;  // |Log| of the last pose against the target
    double end_translation_error_m = 0.0;
};

class DataStretcher {
  public:
    explicit DataStretcher(const StretcherParams& params = {});

    // S1 and the problem for one scan [prev_end.t_s, t_end_s]. The samples must be sorted and
    // cover the scan; the one held at prev_end.t_s should be included (else the first sample
    // is held backwards). g_w_mps2: gravity in the world frame (from the static start).
    void begin_scan(const imu::NavState& prev_end,
                    std::span<const imu::ImuSample> samples,
                    double t_end_s,
                    const Eigen::Vector3d& g_w_mps2);

    // The IMU-predicted end pose T-check_{t+s} (S1), what ICP corrections are applied to.
    BodyPose prior_end_pose() const { return prior_.states.back().pose(); }
    const PriorTrajectory& prior() const { return prior_; }

    // S2: stretch to the world-frame end pose target (= Lambda_i * prior_end_pose()).
    StretchReport stretch(const BodyPose& T_w_b_end_target);

    // Back to the prior (e.g. when ICP restarts); the next stretch() starts from it.
    void reset_to_prior();

    // The current states: the prior before the first stretch(). states().front() equals the
    // previous end state exactly (time, pose bits); its velocity is the estimated one.
    const std::vector<NodeState>& states() const { return states_; }
    BodyPose pose_at(double t_s) const { return stretch::pose_at(states_, t_s); }
    std::size_t node_count() const { return states_.size(); }

  private:
    double* q(std::size_t k) { return &x_[10 * k]; }
    double* p(std::size_t k) { return &x_[10 * k + 4]; }
    double* v(std::size_t k) { return &x_[10 * k + 7]; }
    void write_params(std::span<const NodeState> s);
    void read_params();

    StretcherParams params_;
    PriorTrajectory prior_;
    std::vector<NodeState> states_;
    std::vector<double> x_;  // per node [q x y z w | p | v]; never resized while in problem_
    RelativePoseTarget target_;
    ceres::EigenQuaternionManifold quat_manifold_;
    std::unique_ptr<ceres::Problem> problem_;
};

}  // namespace tumble::stretch
