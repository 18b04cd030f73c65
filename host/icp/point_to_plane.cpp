#include "icp/point_to_plane.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace tumble::icp {

namespace {

// p <- R (p - c) + c + t, R = Exp(w).
Eigen::Isometry3d to_isometry(const Vector6d& x, const Eigen::Vector3d& c) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d w = x.head<3>();
    const double angle = w.norm();
    if (angle > 0.0) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
    T.translation() = c - T.linear() * c + x.tail<3>();
    return T;
}

}  // namespace

PlaneStep solve_point_to_plane(const PlaneSystem& sys, double min_eigen_ratio) {
    PlaneStep step;
    const Matrix6d A = sys.A.selfadjointView<Eigen::Upper>();
    if (!(sys.weight_sum > 0.0)) return step;
    // Unknowns in metres: y = [rho w; t] with rho the RMS lever arm, so the eigenvalues compare
    // geometric information, not units. (Jacobi scaling would not do: it inflates a direction
    // seen only through normal noise, e.g. x on a floor, to full rank.)
    const double rho = std::sqrt(sys.weighted_lever2_m2 / sys.weight_sum);
    if (!(rho > 0.0)) return step;
    Vector6d d;
    d << 1.0 / rho, 1.0 / rho, 1.0 / rho, 1.0, 1.0, 1.0;
    const Matrix6d As = d.asDiagonal() * A * d.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(As);
    const Vector6d lam = eig.eigenvalues();  // ascending
    const double lam_max = lam[5];
    if (!(lam_max > 0.0)) return step;
    step.min_eigen_ratio = std::max(lam[0], 0.0) / lam_max;
    for (int i = 0; i < 6; ++i) step.rank += lam[i] > min_eigen_ratio * lam_max ? 1 : 0;
    if (step.rank == 6) {
        const Eigen::LDLT<Matrix6d> ldlt(A);
        step.x = ldlt.solve(sys.b);
        if (ldlt.info() != Eigen::Success || !step.x.allFinite()) step.rank = 5;  // fall back
    }
    if (step.rank < 6) {
        // Truncated solve in the scaled variables y = D^-1 x: As y = D b.
        const Vector6d bs = d.asDiagonal() * sys.b;
        Vector6d y = Vector6d::Zero();
        for (int i = 0; i < 6; ++i) {
            if (lam[i] <= min_eigen_ratio * lam_max) continue;
            const auto v = eig.eigenvectors().col(i);
            y += (v.dot(bs) / lam[i]) * v;
        }
        step.x = d.asDiagonal() * y;
    }
    step.dT = to_isometry(step.x, sys.pivot_m);
    step.ok = true;
    return step;
}

}  // namespace tumble::icp
