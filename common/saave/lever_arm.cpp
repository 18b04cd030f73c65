#include "saave/lever_arm.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace tumble::saave {

const char* lever_arm_reject_name(LeverArmReject r) {
    switch (r) {
        case LeverArmReject::kNone: return "none";
        case LeverArmReject::kSaturated: return "saturated";
        case LeverArmReject::kAccelClipped: return "accel_clipped";
        case LeverArmReject::kSlow: return "slow";
        case LeverArmReject::kTimeGap: return "time_gap";
        case LeverArmReject::kResidual: return "residual";
        case LeverArmReject::kNonFinite: return "non_finite";
        case LeverArmReject::kNearContact: return "near_contact";
    }
    return "unknown";
}

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d S;
    S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
    return S;
}

bool finite3(const std::array<double, 3>& v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

Eigen::Vector3d vec(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }

}  // namespace

Eigen::Matrix3d rotation_specific_force_map(const Eigen::Vector3d& omega_radps,
                                            const Eigen::Vector3d& omega_dot_radps2) {
    // [ω]×² = ωωᵀ − |ω|²I, without the product.
    Eigen::Matrix3d M = omega_radps * omega_radps.transpose();
    M.diagonal().array() -= omega_radps.squaredNorm();
    return M + skew(omega_dot_radps2);
}

LeverArmFilter::LeverArmFilter(const LeverArmParams& params,
                               const Eigen::Vector3d& prior_lever_arm_m)
    : params_(params) {
    reset(prior_lever_arm_m);
}

void LeverArmFilter::reset(const Eigen::Vector3d& prior_lever_arm_m) {
    x_.setZero();
    x_.head<3>() = prior_lever_arm_m;
    P_.setZero();
    const double st = params_.prior_sigma_m, sb = params_.bias_prior_sigma_mps2;
    P_.diagonal() << st * st, st * st, st * st, sb * sb, sb * sb, sb * sb;
    last_fused_t_s_ = 0.0;
    have_time_ = false;
    held_ = 0;
    clear_block();
    has_pending_ = false;
    after_misfit_ = false;
    counters_ = LeverArmCounters{};
}

void LeverArmFilter::clear_block() {
    blk_A_.setZero();
    blk_b_.setZero();
    blk_zz_ = 0.0;
    blk_n_ = 0;
    blk_gyro_var_ = 0.0;
    blk_wdot_sq_ = 0.0;
    blk_wdot_var_ = 0.0;
    blk_ww_.setZero();
    blk_wsum_.setZero();
}

void LeverArmFilter::corrected_normal_equations(Matrix6& A, Vector6& b) const {
    // Errors in variables: ω̇ is a noisy regressor, and E[(M+[δ]×)ᵀ(M+[δ]×)] = MᵀM + 2σ_ω̇²·I,
    // which would shrink t towards zero wherever the true ω̇ is small (a steady spin's axis
    // component above all). Subtract the expectation.
    A = blk_A_;
    b = blk_b_;
    A.topLeftCorner<3, 3>().diagonal().array() -= blk_wdot_var_;
    // The gyro noise δ in [ω]×² is a noisy regressor too: summed over the basis,
    // E[δMᵀδM] = σ_g²(5|ω|²I − 3ωωᵀ) (the same form as the gyro term of white_variance).
    const double sg2 = params_.gyro_sigma_radps * params_.gyro_sigma_radps;
    A.topLeftCorner<3, 3>() -=
        sg2 * (5.0 * blk_ww_.trace() * Eigen::Matrix3d::Identity() - 3.0 * blk_ww_);
    // What is left in a direction u of t where the regressor is mostly noise is chance, and
    // taken as information (A/σ²) it would claim to know t·u from noise: the estimate there
    // has the regressor's noise in its variance, which A/σ² does not count. A direction is
    // kept only where the corrected information is at least 3× the noise's Gram (the signal
    // dominates the noise); a real tumble's ω̇ is 10⁴× its noise. The others are projected
    // out of the block (its t rows and columns and right-hand side), which keeps what it says
    // of b.
    const double n = static_cast<double>(blk_n_);
    const double wdot_var = blk_wdot_var_ / (2.0 * n);
    const double floor = 3.0 * n * (2.0 * wdot_var + 5.0 * sg2 * blk_ww_.trace() / n);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(A.topLeftCorner<3, 3>());
    Eigen::Matrix3d keep = Eigen::Matrix3d::Identity();
    int dropped = 0;
    for (int k = 0; k < 3; ++k) {
        if (eig.eigenvalues()[k] > floor) continue;
        Eigen::Vector3d u = eig.eigenvectors().col(k);
        // One such direction is a steady spin's axis. The noisy eigenvector leans on the two
        // strong directions by the noise's cross terms, and that lean would carry their
        // information onto it block after block; the block's mean rotation axis leans 100×
        // less (σ_g/|ω|/√n), so it is taken instead when the two agree to 10°.
        const double wn = blk_wsum_.norm();
        if (wn > 0.0 && std::abs(u.dot(blk_wsum_ / wn)) > std::cos(10.0 * kDegToRad))
            u = blk_wsum_ / wn;
        keep -= u * u.transpose();
        ++dropped;
    }
    if (dropped == 0) return;
    if (dropped > 1) {
        // Two or three weak directions: keep only the strong eigenvectors.
        keep.setZero();
        for (int k = 0; k < 3; ++k)
            if (eig.eigenvalues()[k] > floor)
                keep += eig.eigenvectors().col(k) * eig.eigenvectors().col(k).transpose();
    }
    A.topLeftCorner<3, 3>() = (keep * A.topLeftCorner<3, 3>() * keep).eval();
    A.topRightCorner<3, 3>() = (keep * A.topRightCorner<3, 3>()).eval();
    A.bottomLeftCorner<3, 3>() = A.topRightCorner<3, 3>().transpose();
    b.head<3>() = (keep * b.head<3>()).eval();
}

LeverArmReject LeverArmFilter::judge(const Held& prev, const Held& mid, const Held& next) const {
    if (prev.sat || mid.sat || next.sat) return LeverArmReject::kSaturated;
    if (mid.clip) return LeverArmReject::kAccelClipped;
    const double d0 = std::abs(mid.t_s - prev.t_s), d1 = std::abs(next.t_s - mid.t_s);
    if (!(d0 > 0.0 && d1 > 0.0 && d0 <= params_.max_gap_s && d1 <= params_.max_gap_s))
        return LeverArmReject::kTimeGap;
    if (mid.w.norm() < params_.min_rate_radps) return LeverArmReject::kSlow;
    return LeverArmReject::kNone;
}

void LeverArmFilter::add_equation(const Eigen::Matrix3d& M, const Eigen::Vector3d& z, double t_s) {
    // H = [M I]: HᵀH = [[MᵀM, Mᵀ], [M, I]], Hᵀz = [Mᵀz; z].
    blk_A_.topLeftCorner<3, 3>() += M.transpose() * M;
    blk_A_.topRightCorner<3, 3>() += M.transpose();
    blk_A_.bottomLeftCorner<3, 3>() += M;
    blk_A_.bottomRightCorner<3, 3>() += Eigen::Matrix3d::Identity();
    blk_b_.head<3>() += M.transpose() * z;
    blk_b_.tail<3>() += z;
    blk_zz_ += z.squaredNorm();
    if (blk_n_ == 0) blk_t0_s_ = t_s;
    blk_M_[blk_n_] = M;
    blk_z_[blk_n_] = z;
    ++blk_n_;
    blk_t_s_ = t_s;
}

bool LeverArmFilter::push(const LeverArmSample& s) {
    ++counters_.samples;
    if (!std::isfinite(s.t_s) || !finite3(s.gyro_radps) || !finite3(s.accel_mps2)) {
        ++counters_.rejected[static_cast<std::size_t>(LeverArmReject::kNonFinite)];
        held_ = 0;  // no central difference across it
        clear_block();
        return false;
    }
    ring_[0] = ring_[1];
    ring_[1] = ring_[2];
    ring_[2] = Held{s.t_s, vec(s.gyro_radps), vec(s.accel_mps2), s.gyro_saturated, s.accel_clipped};
    held_ = std::min<std::size_t>(held_ + 1, 3);
    if (held_ < 3) return false;

    const Held &prev = ring_[0], &mid = ring_[1], &next = ring_[2];
    const LeverArmReject why = judge(prev, mid, next);
    if (why != LeverArmReject::kNone) {
        ++counters_.rejected[static_cast<std::size_t>(why)];
        counters_.samples_in_broken_blocks += blk_n_;
        clear_block();
        // A clipped accelerometer is an impact: its neighbours go as a misfit's do.
        if (why == LeverArmReject::kAccelClipped) {
            drop_pending();
            after_misfit_ = true;
        }
        return false;
    }
    // Central difference: O(Δt²) and signed, so a backward pass gives the same ω̇.
    const double span_s = next.t_s - prev.t_s;
    const Eigen::Vector3d w_dot = (next.w - prev.w) / span_s;
    add_equation(rotation_specific_force_map(mid.w, w_dot), mid.a, mid.t_s);
    // ‖L‖²_F of L = [ω×t]× + [ω]×[t]× in closed form: 5|ω|²|t|² − 3(ω·t)².
    const Eigen::Vector3d t = x_.head<3>();
    const double wt = mid.w.dot(t);
    const double L2 = 5.0 * mid.w.squaredNorm() * t.squaredNorm() - 3.0 * wt * wt;
    blk_gyro_var_ += L2 * params_.gyro_sigma_radps * params_.gyro_sigma_radps / 3.0;
    blk_wdot_sq_ += w_dot.squaredNorm();
    blk_ww_ += mid.w * mid.w.transpose();
    blk_wsum_ += mid.w;
    blk_wdot_var_ += 4.0 * params_.gyro_sigma_radps * params_.gyro_sigma_radps / (span_s * span_s);
    // 1 µs of slack: a span of nine 10 ms periods is 0.09 s to rounding.
    const bool full =
        blk_n_ >= kMaxBlockSamples ||
        (blk_n_ >= 7 && std::abs(blk_t_s_ - blk_t0_s_) >= params_.block_span_s - 1e-6);
    if (!full) return false;
    return close_block();
}

double LeverArmFilter::white_variance(bool for_fusion) const {
    // Per equation and axis: accelerometer noise; the gyro noise δ through [ω]×²t, which is
    // −([ω×t]× + [ω]×[t]×)δ to first order (its Frobenius norm, summed in push()); and the
    // central difference's noise through [ω̇]×t, (2/3)|t|²σ_ω̇² per axis. The residuals carry
    // all of it (the gate's variance). In a sum over consecutive samples the difference noise
    // telescopes ((δω_k+1 − δω_k−1)/2Δt) wherever the true ω̇ dominates the measured one, so
    // the fusion counts only the share of the block's measured ω̇ that noise explains.
    const double n = static_cast<double>(blk_n_);
    const double t2 = x_.head<3>().squaredNorm();
    const double wdot_var = blk_wdot_var_ / (2.0 * n);  // σ_ω̇² per component, block mean
    double share = 1.0;
    if (for_fusion && blk_wdot_sq_ > 0.0) share = std::min(1.0, 3.0 * wdot_var * n / blk_wdot_sq_);
    return params_.accel_sigma_mps2 * params_.accel_sigma_mps2 + blk_gyro_var_ / n +
           share * (2.0 / 3.0) * t2 * wdot_var;
}

bool LeverArmFilter::fits(const Matrix6& A, const Vector6& b_eq, double eq_var, double* ssr) const {
    // The block's own fit (no prior from the calibration or from this filter), regularised so
    // a steady spin still separates what fits from what does not.
    Matrix6 A_reg = A;
    const double rt = eq_var / (params_.fit_lever_arm_scale_m * params_.fit_lever_arm_scale_m);
    const double rb = eq_var / (params_.bias_prior_sigma_mps2 * params_.bias_prior_sigma_mps2);
    A_reg.diagonal() += (Vector6() << rt, rt, rt, rb, rb, rb).finished();
    const Eigen::LDLT<Matrix6> fit(A_reg);
    const Vector6 xb = fit.solve(b_eq);
    *ssr = std::max(0.0, blk_zz_ - 2.0 * xb.dot(b_eq) + xb.dot(A * xb));
    const double dof = 3.0 * static_cast<double>(blk_n_) - 6.0;
    if (!(*ssr / (dof * eq_var) <= params_.max_residual_ratio)) return false;
    const Eigen::Vector3d t = xb.head<3>(), b = xb.tail<3>();
    for (std::uint32_t k = 0; k < blk_n_; ++k) {
        const double r2 = (blk_z_[k] - blk_M_[k] * t - b).squaredNorm();
        if (!(r2 <= 3.0 * eq_var * params_.max_sample_residual_ratio)) return false;
    }
    return true;
}

void LeverArmFilter::drop_pending() {
    if (!has_pending_) return;
    counters_.rejected[static_cast<std::size_t>(LeverArmReject::kNearContact)] += pending_.n;
    has_pending_ = false;
}

bool LeverArmFilter::flush() {
    if (!has_pending_) return false;
    fuse(pending_);
    has_pending_ = false;
    return true;
}

bool LeverArmFilter::close_block() {
    const double n = static_cast<double>(blk_n_);
    const double su2 = params_.unmodelled_sigma_mps2 * params_.unmodelled_sigma_mps2;
    const double eq_var = white_variance(false) + su2;
    Block blk;
    corrected_normal_equations(blk.A, blk.b);
    double ssr = 0.0;
    if (!fits(blk.A, blk.b, eq_var, &ssr)) {
        counters_.rejected[static_cast<std::size_t>(LeverArmReject::kResidual)] += blk_n_;
        drop_pending();  // it ends where the misfit begins
        after_misfit_ = true;
        clear_block();
        return false;
    }
    // The unmodelled force (drag above all) turns with the body at ω, so it is correlated over
    // a block of ~1/ω: it counts once per block, not once per sample.
    blk.fuse_var = std::max(white_variance(true) + n * su2, ssr / (3.0 * n - 6.0));
    blk.t_first_s = blk_t0_s_;
    blk.t_last_s = blk_t_s_;
    blk.n = blk_n_;
    clear_block();
    if (after_misfit_) {
        // It begins where a misfit ends.
        after_misfit_ = false;
        counters_.rejected[static_cast<std::size_t>(LeverArmReject::kNearContact)] += blk.n;
        return false;
    }
    bool fused = false;
    if (has_pending_) {
        fuse(pending_);
        fused = true;
    }
    pending_ = blk;
    has_pending_ = true;
    return fused;
}

void LeverArmFilter::fuse(const Block& blk) {
    // Process noise since the last fused block: a random walk on t and on b_a.
    if (have_time_) {
        const double dt = std::abs(blk.t_last_s - last_fused_t_s_);
        const double qt = params_.lever_arm_walk_m_per_sqrts * params_.lever_arm_walk_m_per_sqrts;
        const double qb = params_.bias_walk_mps2_per_sqrts * params_.bias_walk_mps2_per_sqrts;
        P_.diagonal() += (Vector6() << qt, qt, qt, qb, qb, qb).finished() * dt;
    }
    const Eigen::LLT<Matrix6> prior(P_);
    const Matrix6 info_prior = prior.solve(Matrix6::Identity());
    Matrix6 info = info_prior + blk.A / blk.fuse_var;
    const Vector6 eta = info_prior * x_ + blk.b / blk.fuse_var;
    info = (0.5 * (info + info.transpose())).eval();
    Eigen::LLT<Matrix6> post(info);
    if (post.info() != Eigen::Success) {
        // The subtracted expectation outweighed prior and data on some direction: floor it at
        // the information of a 1 m prior (no knowledge) and carry on.
        const Eigen::SelfAdjointEigenSolver<Matrix6> eig(info);
        const Vector6 ev = eig.eigenvalues().cwiseMax(1.0);
        info = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
        post.compute(info);
        ++counters_.information_floored;
    }
    P_ = post.solve(Matrix6::Identity());
    P_ = (0.5 * (P_ + P_.transpose())).eval();
    x_ = post.solve(eta);
    last_fused_t_s_ = blk.t_last_s;
    have_time_ = true;
    ++counters_.blocks_fused;
    counters_.samples_fused += blk.n;
}

LeverArmState LeverArmFilter::state() const {
    LeverArmState s;
    s.lever_arm_m = x_.head<3>();
    s.lever_arm_cov_m2 = P_.topLeftCorner<3, 3>();
    s.bias_mps2 = x_.tail<3>();
    s.bias_cov_m2ps4 = P_.bottomRightCorner<3, 3>();
    s.t_s = have_time_ ? last_fused_t_s_ : 0.0;
    return s;
}

Eigen::Vector3d lever_arm_discrepancy_sigmas(const Eigen::Vector3d& prior_m,
                                             double prior_sigma_m,
                                             const LeverArmState& posterior) {
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    const double p2 = prior_sigma_m * prior_sigma_m;
    for (int i = 0; i < 3; ++i) {
        // Below 5 % of the prior's variance the data said nothing on this axis.
        const double v = p2 - posterior.lever_arm_cov_m2(i, i);
        if (v > 0.05 * p2) out[i] = std::abs(posterior.lever_arm_m[i] - prior_m[i]) / std::sqrt(v);
    }
    return out;
}

}  // namespace tumble::saave
