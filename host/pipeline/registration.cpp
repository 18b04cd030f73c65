#include "pipeline/registration.hpp"

#include <algorithm>
#include <chrono>
#include <optional>

#include "icp/cpu_time.hpp"

namespace tumble::pipeline {

std::vector<Eigen::Matrix3d> prior_velocity_covariance(const stretch::PriorTrajectory& prior,
                                                       double sigma_v0_mps) {
    std::vector<Eigen::Matrix3d> cov;
    cov.reserve(prior.states.size());
    Eigen::Matrix3d c = Eigen::Matrix3d::Identity() * sigma_v0_mps * sigma_v0_mps;
    cov.push_back(c);
    for (std::size_t k = 0; k < prior.intervals.size(); ++k) {
        const Eigen::Matrix3d R = prior.states[k].q_w_b.toRotationMatrix();
        c += R * prior.intervals[k].cov.block<3, 3>(3, 3) * R.transpose();
        cov.push_back(c);
    }
    return cov;
}

void deskew_to_map(std::span<const filters::LidarPoint> points,
                   double t0_s,
                   std::span<const stretch::NodeState> states,
                   const Eigen::Isometry3d& T_imu_lidar,
                   std::span<Eigen::Vector3d> out) {
    for (std::size_t i = 0; i < points.size(); ++i) {
        const stretch::BodyPose T_w_b = stretch::pose_at(states, t0_s + points[i].t_s);
        out[i] = T_w_b.q_w_b * (T_imu_lidar * points[i].p_m) + T_w_b.p_w_m;
    }
}

namespace {

bool accepted_reason(icp::StopReason r) {
    return r == icp::StopReason::kConverged || r == icp::StopReason::kMaxIterations;
}

Eigen::Isometry3d lidar_pose(const stretch::BodyPose& T_w_b, const Eigen::Isometry3d& T_b_l) {
    return T_w_b.isometry() * T_b_l;
}

// The next prior's start velocity: the IMU-carried one (the prior's end velocity turned by
// the correction Lambda), which alone is open-loop integration (accelerometer bias, saturated
// impacts: it drifted to ~1 m/s with the rig at rest on the 12.5 s rigsim runs, and each prior
// then ends dv*T off), plus velocity feedback from the lidar: the registration moved the end
// pose by (target - prior_end), and gain g removes about g/2 of a velocity error per scan
// (the rigid fit of a scan spread over the interval corrects half of the end offset) while
// adding g x the end-pose noise / T. g = 2, the full correction, diverged on rigsim
// (docs/stretch.md "Velocity feedback"). Both registrations use it.
Eigen::Vector3d carried_velocity(const stretch::BodyPose& Lambda,
                                 const Eigen::Vector3d& v_prior_end,
                                 const stretch::BodyPose& prior_end,
                                 const stretch::BodyPose& target,
                                 double scan_s,
                                 double gain) {
    return Lambda.q_w_b * v_prior_end + gain * (target.p_w_m - prior_end.p_w_m) / scan_s;
}

// The next prior's start: the previous end state with the carried velocity, when `carry` was
// left for that very end (the mapper may have restarted the trajectory since). Used once.
imu::NavState prior_start(const imu::NavState& prev_end, std::optional<imu::NavState>& carry) {
    imu::NavState start = prev_end;
    if (carry && start.t_s == carry->t_s) start.v_w_mps = carry->v_w_mps;
    carry.reset();
    return start;
}

// S1 of both registrations: the reading deskewed on `states` into the map (`in_map`) and into
// the frame of the lidar at the states' predicted end pose (`deskewed`), where the rigid ICP
// starts. Returns that end pose of the lidar.
Eigen::Isometry3d deskew_to_end(const RegistrationInput& in,
                                std::span<const stretch::NodeState> states,
                                const Eigen::Isometry3d& T_imu_lidar,
                                std::vector<Eigen::Vector3d>& in_map,
                                std::vector<filters::LidarPoint>& deskewed) {
    const Eigen::Isometry3d T_end = lidar_pose(states.back().pose(), T_imu_lidar);
    in_map.resize(in.points.size());
    deskew_to_map(in.points, in.prev_end.t_s, states, T_imu_lidar, in_map);
    const Eigen::Isometry3d T_end_inv = T_end.inverse();
    deskewed.resize(in.points.size());
    for (std::size_t i = 0; i < in.points.size(); ++i) {
        deskewed[i] = in.points[i];
        deskewed[i].p_m = T_end_inv * in_map[i];
    }
    return T_end;
}

// The rigid ICP of the deskewed reading from T_end; false (the failure in `out`) when the ICP
// did not converge.
bool rigid_icp(icp::Icp& icp,
               const RegistrationInput& in,
               const std::vector<filters::LidarPoint>& deskewed,
               const map::VoxelMap& map,
               const Eigen::Isometry3d& T_end,
               RegistrationOutput& out) {
    out.icp = icp.register_scan(icp::Reading{deskewed, in.t_end_s - in.prev_end.t_s}, map, T_end);
    out.ran_icp = true;
    if (accepted_reason(out.icp.reason)) return true;
    out.accepted = false;
    out.failure = icp::to_string(out.icp.reason);
    return false;
}

// The state the next prior starts from: the registered end pose with carried_velocity().
imu::NavState carried_end(const RegistrationInput& in,
                          const stretch::BodyPose& Lambda,
                          const stretch::NodeState& prior_end,
                          double gain) {
    const stretch::BodyPose target = Lambda * prior_end.pose();
    return imu::NavState{in.t_end_s,
                         target.q_w_b,
                         target.p_w_m,
                         carried_velocity(Lambda,
                                          prior_end.v_w_mps,
                                          prior_end.pose(),
                                          target,
                                          in.t_end_s - in.prev_end.t_s,
                                          gain)};
}

icp::IcpParams with_time_weights(icp::IcpParams p, bool on) {
    p.quadratic_time_weights = on;  // (t_i/T)^2: Stretch-ICP only (paper §5.2)
    return p;
}

class IcpRegistration final : public Registration {
  public:
    explicit IcpRegistration(const RegistrationParams& p)
        : p_(p), icp_(with_time_weights(p.icp, false)) {}
    const char* name() const override { return "icp"; }

    void register_scan(const RegistrationInput& in,
                       const map::VoxelMap& map,
                       RegistrationOutput& out) override {
        const imu::NavState start = prior_start(in.prev_end, carry_);
        const stretch::PriorTrajectory prior =
            stretch::build_prior(start, in.samples, in.t_end_s, in.g_w_mps2, p_.stretcher.prior);
        out.cov_v_m2ps2 = prior_velocity_covariance(prior, p_.stretcher.velocity_prior_sigma_mps);
        out.stretch_solves = 0;
        out.ran_icp = false;
        out.accepted = true;
        out.failure.clear();
        const double t_deskew = icp::thread_cpu_s();
        const Eigen::Isometry3d T_end =
            deskew_to_end(in, prior.states, p_.T_imu_lidar, out.points_map_m, deskewed_);
        out.time_deskew_s = icp::thread_cpu_s() - t_deskew;
        if (map.size() == 0) {
            out.states = prior.states;
            return;
        }
        if (!rigid_icp(icp_, in, deskewed_, map, T_end, out)) {
            out.states = prior.states;
            return;
        }
        const stretch::BodyPose Lambda = stretch::BodyPose::from(out.icp.correction);
        out.states = stretch::moved_rigidly(prior.states, Lambda);
        carry_ = carried_end(in, Lambda, prior.states.back(), p_.velocity_feedback_gain);
        const auto pm = icp_.points_map();
        out.points_map_m.assign(pm.begin(), pm.end());
    }

  private:
    RegistrationParams p_;
    icp::Icp icp_;
    std::vector<filters::LidarPoint> deskewed_;
    std::optional<imu::NavState> carry_;  // end state for the next prior (velocity feedback)
};

// Stretch-ICP (docs/stretch.md "Registration schemes"). kRigidThenStretch: the rigid ICP of
// the prior-deskewed scan (the baseline's registration) gives the end pose, the Data Stretcher
// bends the prior from the previous end (B, hard) to it (S, hard) and every point is deskewed
// on the stretched trajectory. The next scan's prior starts from the stretched end pose with
// carried_velocity() (IMU-carried plus the lidar's feedback), not the stretched end velocity:
// that is the registration's end noise divided by the scan time (0.3-2 m/s through impacts on
// rigsim), and a prior that starts that wrong makes the next registration worse. kPerIteration is
// the paper's loop (S2 at every ICP iteration, time weights): measured to drift on rigsim
// (docs/stretch.md), kept for comparison.
class StretchRegistration final : public Registration {
  public:
    explicit StretchRegistration(const RegistrationParams& p)
        : p_(p),
          icp_(with_time_weights(p.icp, true)),
          rigid_(with_time_weights(p.icp, false)),  // the baseline's registration
          ds_(p.stretcher) {}
    const char* name() const override { return "stretch"; }

    void register_scan(const RegistrationInput& in,
                       const map::VoxelMap& map,
                       RegistrationOutput& out) override {
        ds_.begin_scan(prior_start(in.prev_end, carry_), in.samples, in.t_end_s, in.g_w_mps2);
        out.cov_v_m2ps2 =
            prior_velocity_covariance(ds_.prior(), p_.stretcher.velocity_prior_sigma_mps);
        out.stretch_solves = 0;
        out.stretch_iterations = 0;
        out.stretch_time_s = 0.0;
        out.max_stretch_end_error_m = 0.0;
        out.stretch_fallback = false;
        out.ran_icp = false;
        out.accepted = true;
        out.failure.clear();
        if (map.size() == 0) {
            place(in, ds_.states(), out);
            return;
        }
        if (p_.stretch_scheme == StretchScheme::kPerIteration && per_iteration(in, map, out))
            return;
        rigid_then_stretch(in, map, out);
    }

  private:
    void record(const stretch::StretchReport& rep, RegistrationOutput& out) const {
        ++out.stretch_solves;
        out.stretch_iterations += rep.iterations;
        out.stretch_time_s += rep.solve_time_s;
        out.max_stretch_end_error_m =
            std::max(out.max_stretch_end_error_m, rep.end_translation_error_m);
    }

    // A stretch is kept when Ceres' solution is usable and meets the target to within
    // max_end_error_m (sigma_S = 1e-6 holds it to ~1e-9 m when the solve is sound).
    bool sound(const stretch::StretchReport& rep) const {
        return rep.usable && rep.end_translation_error_m <= p_.max_stretch_end_error_m &&
               rep.end_rotation_error_rad <= p_.max_stretch_end_error_m;
    }

    void place(const RegistrationInput& in,
               std::span<const stretch::NodeState> states,
               RegistrationOutput& out) const {
        out.states.assign(states.begin(), states.end());
        out.points_map_m.resize(in.points.size());
        deskew_to_map(in.points, in.prev_end.t_s, out.states, p_.T_imu_lidar, out.points_map_m);
    }

    void rigid_then_stretch(const RegistrationInput& in,
                            const map::VoxelMap& map,
                            RegistrationOutput& out) {
        const stretch::PriorTrajectory& prior = ds_.prior();
        const double t_deskew = icp::thread_cpu_s();
        const Eigen::Isometry3d T_end =
            deskew_to_end(in, prior.states, p_.T_imu_lidar, pts_, deskewed_);
        out.time_deskew_s = icp::thread_cpu_s() - t_deskew;
        if (!rigid_icp(rigid_, in, deskewed_, map, T_end, out)) {
            place(in, prior.states, out);
            return;
        }
        const stretch::BodyPose Lambda = stretch::BodyPose::from(out.icp.correction);
        const stretch::StretchReport rep = ds_.stretch(Lambda * ds_.prior_end_pose());
        record(rep, out);
        carry_ = carried_end(in, Lambda, prior.states.back(), p_.velocity_feedback_gain);
        if (!sound(rep)) {
            // The rigid result for this scan (with its boundary jump) rather than a bad stretch.
            out.stretch_fallback = true;
            place(in, stretch::moved_rigidly(prior.states, Lambda), out);
            return;
        }
        place(in, ds_.states(), out);
    }

    // The paper's loop. False when it failed: the caller then runs rigid_then_stretch.
    bool per_iteration(const RegistrationInput& in,
                       const map::VoxelMap& map,
                       RegistrationOutput& out) {
        const double t0 = in.prev_end.t_s;
        const stretch::BodyPose prior_end = ds_.prior_end_pose();
        const Eigen::Isometry3d T_init = lidar_pose(prior_end, p_.T_imu_lidar);
        const auto update = [&](const icp::IterationState& s, std::span<Eigen::Vector3d> pts) {
            if (s.iteration == 0) {
                ds_.reset_to_prior();  // Lambda_0 = I: the prior is the stretched trajectory
            } else {
                const stretch::StretchReport rep =
                    ds_.stretch(stretch::BodyPose::from(s.correction) * prior_end);
                record(rep, out);
                if (!sound(rep)) return false;
            }
            deskew_to_map(in.points, t0, ds_.states(), p_.T_imu_lidar, pts);
            return true;
        };
        out.icp = icp_.register_scan(icp::Reading{in.points, in.t_end_s - t0}, map, T_init, update);
        out.ran_icp = true;
        if (!accepted_reason(out.icp.reason)) {
            out.stretch_fallback = true;
            ds_.reset_to_prior();
            return false;
        }
        out.states = ds_.states();
        const auto pm = icp_.points_map();
        out.points_map_m.assign(pm.begin(), pm.end());
        return true;
    }

    RegistrationParams p_;
    icp::Icp icp_;    // time-weighted, kPerIteration
    icp::Icp rigid_;  // unweighted, kRigidThenStretch
    stretch::DataStretcher ds_;
    std::vector<filters::LidarPoint> deskewed_;
    std::vector<Eigen::Vector3d> pts_;
    std::optional<imu::NavState> carry_;  // end state for the next prior (IMU-carried velocity)
};

}  // namespace

std::unique_ptr<Registration> make_icp_registration(const RegistrationParams& p) {
    return std::make_unique<IcpRegistration>(p);
}
std::unique_ptr<Registration> make_stretch_registration(const RegistrationParams& p) {
    return std::make_unique<StretchRegistration>(p);
}

}  // namespace tumble::pipeline
