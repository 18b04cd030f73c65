// Ceres factors of the Data Stretcher: Jacobians against central differences on the manifold,
// residuals against the state changes that produce them.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "geometry/so3.hpp"
#include "imu/samples.hpp"
#include "stretch/factors.hpp"

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using tumble::imu::NavState;
using tumble::imu::Preintegrated;
namespace geo = tumble::geometry;
namespace st = tumble::stretch;

const Vector3d kGravity(0.0, 0.0, -9.80665);

// A tumbling interval: 3 samples (25 ms) of 5-8 rad/s with 15-30 m/s^2 of specific force.
Preintegrated tumbling_interval() {
    std::vector<tumble::imu::ImuSample> s(4);
    for (std::size_t k = 0; k < s.size(); ++k) {
        const double t = 0.01 * static_cast<double>(k);
        s[k].t_s = t;
        s[k].omega_radps = Vector3d(5.0 * std::cos(9 * t), -8.0, 2.0 + 30 * t);
        s[k].accel_mps2 = Vector3d(15.0, 3.0 * std::sin(7 * t), 20.0 - 100 * t);
    }
    tumble::imu::Preintegrator pre;
    tumble::imu::integrate_interval(pre, s, 0.0042, 0.0295);
    return pre.result();
}

struct Block {
    double* x;
    int size;
    bool quat;
};

// Central differences through the manifold's own Plus against the Jacobian Ceres evaluates
// (Problem::Evaluate gives it in the tangent space of each block).
void expect_jacobians_match(ceres::CostFunction* cf, const std::vector<Block>& blocks) {
    ceres::EigenQuaternionManifold manifold;
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<double*> ptrs;
    for (const Block& b : blocks) {
        problem.AddParameterBlock(b.x, b.size, b.quat ? &manifold : nullptr);
        ptrs.push_back(b.x);
    }
    const ceres::ResidualBlockId rb = problem.AddResidualBlock(cf, nullptr, ptrs);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = ptrs;
    eo.residual_blocks = {rb};
    double cost = 0.0;
    ceres::CRSMatrix crs;
    ASSERT_TRUE(problem.Evaluate(eo, &cost, nullptr, nullptr, &crs));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int r = 0; r < crs.num_rows; ++r) {
        for (int i = crs.rows[static_cast<std::size_t>(r)];
             i < crs.rows[static_cast<std::size_t>(r) + 1];
             ++i) {
            J(r, crs.cols[static_cast<std::size_t>(i)]) = crs.values[static_cast<std::size_t>(i)];
        }
    }
    const int m = cf->num_residuals();
    Eigen::MatrixXd Jn = Eigen::MatrixXd::Zero(m, crs.num_cols);
    const double h = 1e-6;  // rad or m
    int col = 0;
    for (const Block& b : blocks) {
        const int tangent = b.quat ? 3 : b.size;
        std::vector<double> saved(b.x, b.x + b.size);
        for (int d = 0; d < tangent; ++d) {
            Eigen::VectorXd rp(m), rm(m);
            for (int sign = -1; sign <= 1; sign += 2) {
                std::vector<double> delta(static_cast<std::size_t>(tangent), 0.0);
                delta[static_cast<std::size_t>(d)] = sign * h;
                if (b.quat) {
                    manifold.Plus(saved.data(), delta.data(), b.x);
                } else {
                    for (int i = 0; i < b.size; ++i) {
                        b.x[i] =
                            saved[static_cast<std::size_t>(i)] + delta[static_cast<std::size_t>(i)];
                    }
                }
                ASSERT_TRUE(cf->Evaluate(ptrs.data(), sign > 0 ? rp.data() : rm.data(), nullptr));
            }
            std::copy(saved.begin(), saved.end(), b.x);
            Jn.col(col++) = (rp - rm) / (2 * h);
        }
    }
    // Truncation h^2 * (third derivative) and rounding eps * |r| / h, relative to the
    // whitened Jacobian's own scale (weights up to 1e7): 1e-6 of the largest entry.
    const double scale = std::max(1.0, J.cwiseAbs().maxCoeff());
    EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale) << "Ceres:\n"
                                                            << J << "\nnumeric:\n"
                                                            << Jn;
}

struct Node {
    double q[4];
    double p[3];
    double v[3];
    explicit Node(const NavState& x) {
        Eigen::Map<Eigen::Vector4d>{q} = x.q_w_b.coeffs();
        Eigen::Map<Vector3d>{p} = x.p_w_m;
        Eigen::Map<Vector3d>{v} = x.v_w_mps;
    }
};

NavState start_state() {
    NavState x;
    x.q_w_b = Quaterniond(Eigen::AngleAxisd(2.0, Vector3d(1, -2, 0.5).normalized()));
    x.p_w_m = Vector3d(4, -3, 1.2);
    x.v_w_mps = Vector3d(1.5, -0.5, 3.0);
    return x;
}

TEST(StretchFactors, ImuFactorJacobians) {
    const Preintegrated pim = tumbling_interval();
    const NavState xi = start_state();
    NavState xj = tumble::imu::predict(xi, pim, kGravity);
    // Off the prediction, so the residual (and the log's derivative) is not at its zero.
    xj.q_w_b = xj.q_w_b * geo::exp_quat(Vector3d(0.02, -0.01, 0.03));
    xj.p_w_m += Vector3d(0.01, 0.02, -0.01);
    xj.v_w_mps += Vector3d(-0.1, 0.05, 0.2);
    Node a(xi), b(xj);
    expect_jacobians_match(st::ImuFactor::create(pim, kGravity),
                           {{a.q, 4, true},
                            {a.p, 3, false},
                            {a.v, 3, false},
                            {b.q, 4, true},
                            {b.p, 3, false},
                            {b.v, 3, false}});
}

TEST(StretchFactors, ImuFactorResidualsFollowTheStateChange) {
    const Preintegrated pim = tumbling_interval();
    const st::ImuFactor f(pim, kGravity);
    const NavState xi = start_state();
    const NavState xj = tumble::imu::predict(xi, pim, kGravity);
    auto residual = [&](const NavState& j) {
        Node a(xi), b(j);
        Eigen::Matrix<double, 9, 1> r;
        f(a.q, a.p, a.v, b.q, b.p, b.v, r.data());
        return r;
    };
    // At the prediction: zero, to rounding (|x| ~ 10, eps 2e-16, weights up to ~1e7).
    EXPECT_LT(residual(xj).norm(), 1e-6);
    const Eigen::Matrix3d Ri_T = xi.q_w_b.conjugate().toRotationMatrix();
    const Vector3d d(3e-4, -2e-4, 1e-4);
    auto expect_whitened = [&](const NavState& j, const Eigen::Matrix<double, 9, 1>& raw) {
        const Eigen::Matrix<double, 9, 1> want = f.sqrt_info_ * raw;
        // Linear in v_j and p_j: exact up to rounding; the rotation is Log(Exp(d)) = d.
        EXPECT_LT((residual(j) - want).norm(), 1e-6 * want.norm() + 1e-6);
    };
    NavState jv = xj;
    jv.v_w_mps += d;
    Eigen::Matrix<double, 9, 1> raw = Eigen::Matrix<double, 9, 1>::Zero();
    raw.segment<3>(3) = Ri_T * d;
    expect_whitened(jv, raw);
    NavState jp = xj;
    jp.p_w_m += d;
    raw.setZero();
    raw.segment<3>(6) = Ri_T * d;
    expect_whitened(jp, raw);
    NavState jq = xj;
    jq.q_w_b = xj.q_w_b * geo::exp_quat(d);  // a body-frame rotation of node j
    raw.setZero();
    raw.segment<3>(0) = d;
    expect_whitened(jq, raw);
}

TEST(StretchFactors, StretchFactorJacobiansAndResiduals) {
    const NavState x0 = start_state();
    NavState xn = x0;
    xn.q_w_b = x0.q_w_b * geo::exp_quat(Vector3d(0.3, 0.8, -0.4));
    xn.p_w_m = x0.p_w_m + Vector3d(0.2, 0.1, -0.5);
    st::RelativePoseTarget target;
    target.q_0_N = x0.q_w_b.conjugate() * xn.q_w_b;
    target.p_0_N = x0.q_w_b.conjugate() * (xn.p_w_m - x0.p_w_m);
    const double sigma = 1e-6;
    const st::StretchFactor f(&target, sigma);
    Node a(x0), b(xn);
    Eigen::Matrix<double, 6, 1> r;
    f(a.q, a.p, b.q, b.p, r.data());
    // |p| ~ 5 m: rounding 1e-15 m, over sigma 1e-6 -> 1e-9.
    EXPECT_LT(r.norm(), 1e-8);
    // Oracle: moving the last position by d in the world gives R_0^T d / sigma.
    const Vector3d d(1e-5, -2e-5, 3e-5);
    Eigen::Map<Vector3d>{b.p} += d;
    f(a.q, a.p, b.q, b.p, r.data());
    EXPECT_LT((r.tail<3>() - x0.q_w_b.conjugate() * d / sigma).norm(), 1e-7);
    EXPECT_LT(r.head<3>().norm(), 1e-8);
    // Jacobians off the target (changing it through the pointer as stretch() does).
    target.q_0_N = target.q_0_N * geo::exp_quat(Vector3d(0.01, 0.0, -0.02));
    expect_jacobians_match(st::StretchFactor::create(&target, 1e-3),
                           {{a.q, 4, true}, {a.p, 3, false}, {b.q, 4, true}, {b.p, 3, false}});
}

TEST(StretchFactors, VelocityPriorJacobianAndResidual) {
    const Vector3d v_prev(1, 2, 3);
    const st::VelocityPrior f(v_prev, 0.1);
    double v[3] = {1.1, 2.0, 2.7};
    Vector3d r;
    f(v, r.data());
    EXPECT_LT((r - Vector3d(1.0, 0.0, -3.0)).norm(), 1e-12);
    expect_jacobians_match(st::VelocityPrior::create(v_prev, 0.1), {{v, 3, false}});
}

TEST(StretchFactors, SqrtInformationWhitens) {
    const Preintegrated pim = tumbling_interval();
    const Eigen::Matrix<double, 9, 9> S = st::sqrt_information(pim.cov);
    // S Sigma S^T = I: relative rounding of a 9x9 Cholesky of a matrix of condition ~1e8.
    EXPECT_LT((S * pim.cov * S.transpose() - Eigen::Matrix<double, 9, 9>::Identity()).norm(), 1e-6);
}

}  // namespace
