#include "stretch/trajectory.hpp"

#include <algorithm>
#include <stdexcept>

#include "geometry/so3.hpp"

namespace tumble::stretch {

BodyPose BodyPose::inverse() const {
    const Eigen::Quaterniond qi = q_w_b.conjugate();
    return {qi, -(qi * p_w_m)};
}

BodyPose BodyPose::operator*(const BodyPose& o) const {
    return {(q_w_b * o.q_w_b).normalized(), q_w_b * o.p_w_m + p_w_m};
}

Eigen::Isometry3d BodyPose::isometry() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_w_b.toRotationMatrix();
    T.translation() = p_w_m;
    return T;
}

BodyPose BodyPose::from(const Eigen::Isometry3d& T) {
    return {Eigen::Quaterniond(T.rotation()).normalized(), T.translation()};
}

namespace {

std::vector<double> node_times(double t0,
                               std::span<const imu::ImuSample> samples,
                               double t_end,
                               double min_spacing) {
    std::vector<double> t{t0};
    for (const imu::ImuSample& s : samples) {
        if (s.t_s - t.back() > min_spacing && t_end - s.t_s > min_spacing) t.push_back(s.t_s);
    }
    t.push_back(t_end);
    return t;
}

}  // namespace

PriorTrajectory build_prior(const imu::NavState& prev_end,
                            std::span<const imu::ImuSample> samples,
                            double t_end_s,
                            const Eigen::Vector3d& g_w_mps2,
                            const PriorParams& params) {
    if (samples.empty()) throw std::invalid_argument("build_prior: no IMU samples");
    if (!(t_end_s > prev_end.t_s)) throw std::invalid_argument("build_prior: empty scan interval");
    const std::vector<double> t =
        node_times(prev_end.t_s, samples, t_end_s, params.min_node_spacing_s);
    auto omega_at = [&](double t_s) {
        return Eigen::Vector3d(samples[imu::held_sample(samples, t_s, params.hold)].omega_radps -
                               params.bias.gyro_radps);
    };
    PriorTrajectory out;
    out.states.reserve(t.size());
    out.intervals.reserve(t.size() - 1);
    NodeState first;
    first.t_s = prev_end.t_s;
    first.q_w_b = prev_end.q_w_b;  // bit for bit: scan-boundary continuity (paper §4.4, B)
    first.p_w_m = prev_end.p_w_m;
    first.v_w_mps = prev_end.v_w_mps;
    first.omega_b_radps = omega_at(first.t_s);
    out.states.push_back(first);
    for (std::size_t k = 1; k < t.size(); ++k) {
        imu::Preintegrator pre(params.bias, params.noise);
        imu::integrate_interval(pre, samples, t[k - 1], t[k], params.hold);
        const imu::NavState x = imu::predict(out.states.back().nav(), pre.result(), g_w_mps2);
        out.intervals.push_back(pre.result());
        out.states.push_back({t[k], x.q_w_b, x.p_w_m, x.v_w_mps, omega_at(t[k])});
    }
    return out;
}

BodyPose pose_at(std::span<const NodeState> states, double t_s) {
    if (states.empty()) return {};
    if (t_s <= states.front().t_s) return states.front().pose();
    if (t_s >= states.back().t_s) return states.back().pose();
    const auto it = std::upper_bound(
        states.begin(), states.end(), t_s, [](double t, const NodeState& s) { return t < s.t_s; });
    const NodeState& b = *it;
    const NodeState& a = *(it - 1);
    const double u = (t_s - a.t_s) / (b.t_s - a.t_s);
    return {geometry::slerp(a.q_w_b, b.q_w_b, u), (1.0 - u) * a.p_w_m + u * b.p_w_m};
}

std::vector<NodeState> moved_rigidly(std::span<const NodeState> states, const BodyPose& Lambda) {
    std::vector<NodeState> out(states.begin(), states.end());
    for (NodeState& s : out) {
        const BodyPose T = Lambda * s.pose();
        s.q_w_b = T.q_w_b;
        s.p_w_m = T.p_w_m;
        s.v_w_mps = Lambda.q_w_b * s.v_w_mps;
    }
    return out;
}

}  // namespace tumble::stretch
