#include "stretch/data_stretcher.hpp"

#include <chrono>

#include "geometry/so3.hpp"

namespace tumble::stretch {

DataStretcher::DataStretcher(const StretcherParams& params) : params_(params) {}

void DataStretcher::write_params(std::span<const NodeState> s) {
    for (std::size_t k = 0; k < s.size(); ++k) {
        Eigen::Map<Eigen::Vector4d>(q(k)) = s[k].q_w_b.coeffs();
        Eigen::Map<Eigen::Vector3d>(p(k)) = s[k].p_w_m;
        Eigen::Map<Eigen::Vector3d>(v(k)) = s[k].v_w_mps;
    }
}

// Node 0's pose is a constant block, so it keeps the previous end pose's bits; it is not read
// back (nor is its time): continuity is by construction, not by tolerance.
void DataStretcher::read_params() {
    for (std::size_t k = 0; k < states_.size(); ++k) {
        if (k > 0) {
            states_[k].q_w_b = Eigen::Quaterniond(Eigen::Map<const Eigen::Vector4d>(q(k)).data());
            states_[k].p_w_m = Eigen::Map<const Eigen::Vector3d>(p(k));
        }
        states_[k].v_w_mps = Eigen::Map<const Eigen::Vector3d>(v(k));
    }
}

void DataStretcher::begin_scan(const imu::NavState& prev_end,
                               std::span<const imu::ImuSample> samples,
                               double t_end_s,
                               const Eigen::Vector3d& g_w_mps2) {
    prior_ = build_prior(prev_end, samples, t_end_s, g_w_mps2, params_.prior);
    states_ = prior_.states;
    const std::size_t n = states_.size();
    problem_.reset();  // drops its blocks before x_ is reallocated
    x_.assign(10 * n, 0.0);
    write_params(states_);

    ceres::Problem::Options opts;
    opts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(opts);
    for (std::size_t k = 0; k < n; ++k) {
        problem_->AddParameterBlock(q(k), 4, &quat_manifold_);
        problem_->AddParameterBlock(p(k), 3);
        problem_->AddParameterBlock(v(k), 3);
    }
    // (B) the first pose IS the previous scan's last pose: constant blocks, not a huge weight.
    problem_->SetParameterBlockConstant(q(0));
    problem_->SetParameterBlockConstant(p(0));
    problem_->AddResidualBlock(
        VelocityPrior::create(prev_end.v_w_mps, params_.velocity_prior_sigma_mps), nullptr, v(0));
    // (I) between consecutive nodes.
    for (std::size_t k = 0; k + 1 < n; ++k) {
        problem_->AddResidualBlock(ImuFactor::create(prior_.intervals[k], g_w_mps2),
                                   nullptr,
                                   q(k),
                                   p(k),
                                   v(k),
                                   q(k + 1),
                                   p(k + 1),
                                   v(k + 1));
    }
    // (S) first to last; its target is set by stretch(). Starts at the prior (zero residual).
    const BodyPose rel = prior_.states.front().pose().inverse() * prior_.states.back().pose();
    target_.q_0_N = rel.q_w_b;
    target_.p_0_N = rel.p_w_m;
    problem_->AddResidualBlock(StretchFactor::create(&target_, params_.stretch_sigma),
                               nullptr,
                               q(0),
                               p(0),
                               q(n - 1),
                               p(n - 1));
}

void DataStretcher::reset_to_prior() {
    states_ = prior_.states;
    write_params(states_);
}

StretchReport DataStretcher::stretch(const BodyPose& T_w_b_end_target) {
    StretchReport rep;
    if (!problem_) return rep;
    // T_t^-1 Lambda_i T-check_{t+s} (paper §4.4), with T_t the (fixed) first pose.
    const BodyPose rel = states_.front().pose().inverse() * T_w_b_end_target;
    target_.q_0_N = rel.q_w_b;
    target_.p_0_N = rel.p_w_m;

    ceres::Solver::Options o;
    o.max_num_iterations = params_.max_iterations;
    o.num_threads = 1;
    o.logging_type = ceres::SILENT;
    o.minimizer_progress_to_stdout = false;
    // Nearly linear: start close to Gauss-Newton instead of Ceres' cautious default 1e4.
    o.initial_trust_region_radius = 1e8;
    switch (params_.solver) {
        case LinearSolver::kSparseNormalCholesky:
            o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
            break;
        case LinearSolver::kDenseQr: o.linear_solver_type = ceres::DENSE_QR; break;
    }
    ceres::Solver::Summary summary;
    const auto t0 = std::chrono::steady_clock::now();
    ceres::Solve(o, problem_.get(), &summary);
    const auto t1 = std::chrono::steady_clock::now();
    read_params();

    rep.converged = summary.termination_type == ceres::CONVERGENCE;
    rep.usable = summary.IsSolutionUsable();
    rep.iterations = static_cast<int>(summary.iterations.size()) - 1;
    rep.solve_time_s = std::chrono::duration<double>(t1 - t0).count();
    rep.initial_cost = summary.initial_cost;
    rep.final_cost = summary.final_cost;
    const NodeState& last = states_.back();
    rep.end_rotation_error_rad =
        geometry::log_quat(T_w_b_end_target.q_w_b.conjugate() * last.q_w_b).norm();
    rep.end_translation_error_m = (last.p_w_m - T_w_b_end_target.p_w_m).norm();
    return rep;
}

}  // namespace tumble::stretch
