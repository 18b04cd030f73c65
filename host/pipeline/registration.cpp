#include "pipeline/registration.hpp"

#include <algorithm>
#include <chrono>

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

void deskew_to_map(std::span<const filters::LidarPoint> points, double t0_s,
                   std::span<const stretch::NodeState> states,
                   const Eigen::Isometry3d& T_imu_lidar, std::span<Eigen::Vector3d> out) {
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

class IcpRegistration final : public Registration {
public:
    explicit IcpRegistration(const RegistrationParams& p) : p_(p), icp_(p.icp) {
        p_.icp.quadratic_time_weights = false;  // Stretch-ICP only (paper §5.2)
        icp_ = icp::Icp(p_.icp);
    }
    const char* name() const override { return "icp"; }

    void register_scan(const RegistrationInput& in, const map::VoxelMap& map,
                       RegistrationOutput& out) override {
        const stretch::PriorTrajectory prior =
            stretch::build_prior(in.prev_end, in.samples, in.t_end_s, in.g_w_mps2, p_.stretcher.prior);
        out.cov_v_m2ps2 = prior_velocity_covariance(prior, p_.stretcher.velocity_prior_sigma_mps);
        out.stretch_solves = 0;
        out.ran_icp = false;
        out.accepted = true;
        out.failure.clear();
        // Deskew into the frame of the predicted end pose of the lidar (S1).
        const Eigen::Isometry3d T_end = lidar_pose(prior.states.back().pose(), p_.T_imu_lidar);
        out.points_map_m.resize(in.points.size());
        const double t_deskew = icp::thread_cpu_s();
        deskew_to_map(in.points, in.prev_end.t_s, prior.states, p_.T_imu_lidar, out.points_map_m);
        out.time_deskew_s = icp::thread_cpu_s() - t_deskew;
        if (map.size() == 0) {
            out.states = prior.states;
            return;
        }
        const Eigen::Isometry3d T_end_inv = T_end.inverse();
        deskewed_.resize(in.points.size());
        for (std::size_t i = 0; i < in.points.size(); ++i) {
            deskewed_[i] = in.points[i];
            deskewed_[i].p_m = T_end_inv * out.points_map_m[i];
        }
        icp::Reading reading{deskewed_, in.t_end_s - in.prev_end.t_s};
        out.icp = icp_.register_scan(reading, map, T_end);
        out.ran_icp = true;
        if (!accepted_reason(out.icp.reason)) {
            out.accepted = false;
            out.failure = icp::to_string(out.icp.reason);
            out.states = prior.states;
            return;
        }
        out.states = stretch::moved_rigidly(prior.states, stretch::BodyPose::from(out.icp.correction));
        const auto pm = icp_.points_map();
        out.points_map_m.assign(pm.begin(), pm.end());
    }

private:
    RegistrationParams p_;
    icp::Icp icp_;
    std::vector<filters::LidarPoint> deskewed_;
};

class StretchRegistration final : public Registration {
public:
    explicit StretchRegistration(const RegistrationParams& p) : p_(p), icp_(p.icp), ds_(p.stretcher) {
        p_.icp.quadratic_time_weights = true;  // (t_i/T)^2, paper §5.2
        icp_ = icp::Icp(p_.icp);
    }
    const char* name() const override { return "stretch"; }

    void register_scan(const RegistrationInput& in, const map::VoxelMap& map,
                       RegistrationOutput& out) override {
        ds_.begin_scan(in.prev_end, in.samples, in.t_end_s, in.g_w_mps2);
        out.cov_v_m2ps2 = prior_velocity_covariance(ds_.prior(), p_.stretcher.velocity_prior_sigma_mps);
        out.stretch_solves = 0;
        out.stretch_iterations = 0;
        out.stretch_time_s = 0.0;
        out.max_stretch_end_error_m = 0.0;
        out.ran_icp = false;
        out.accepted = true;
        out.failure.clear();
        const double t0 = in.prev_end.t_s;
        if (map.size() == 0) {
            out.states = ds_.states();
            out.points_map_m.resize(in.points.size());
            deskew_to_map(in.points, t0, out.states, p_.T_imu_lidar, out.points_map_m);
            return;
        }
        const stretch::BodyPose prior_end = ds_.prior_end_pose();
        const Eigen::Isometry3d T_init = lidar_pose(prior_end, p_.T_imu_lidar);
        const auto update = [&](const icp::IterationState& s, std::span<Eigen::Vector3d> pts) {
            if (s.iteration == 0) {
                ds_.reset_to_prior();  // Lambda_0 = I: the prior is the stretched trajectory
            } else {
                const stretch::BodyPose target = stretch::BodyPose::from(s.correction) * prior_end;
                const stretch::StretchReport rep = ds_.stretch(target);
                ++out.stretch_solves;
                out.stretch_iterations += rep.iterations;
                out.stretch_time_s += rep.solve_time_s;
                out.max_stretch_end_error_m =
                    std::max(out.max_stretch_end_error_m, rep.end_translation_error_m);
                if (!rep.usable) return false;
            }
            deskew_to_map(in.points, t0, ds_.states(), p_.T_imu_lidar, pts);
            return true;
        };
        icp::Reading reading{in.points, in.t_end_s - t0};
        out.icp = icp_.register_scan(reading, map, T_init, update);
        out.ran_icp = true;
        if (!accepted_reason(out.icp.reason)) {
            out.accepted = false;
            out.failure = icp::to_string(out.icp.reason);
            out.states = ds_.prior().states;
            out.points_map_m.resize(in.points.size());
            deskew_to_map(in.points, t0, out.states, p_.T_imu_lidar, out.points_map_m);
            return;
        }
        out.states = ds_.states();
        const auto pm = icp_.points_map();
        out.points_map_m.assign(pm.begin(), pm.end());
    }

private:
    RegistrationParams p_;
    icp::Icp icp_;
    stretch::DataStretcher ds_;
};

}  // namespace

std::unique_ptr<Registration> make_icp_registration(const RegistrationParams& p) {
    return std::make_unique<IcpRegistration>(p);
}
std::unique_ptr<Registration> make_stretch_registration(const RegistrationParams& p) {
    return std::make_unique<StretchRegistration>(p);
}

}  // namespace tumble::pipeline
