// Point-to-plane error minimiser (Chen & Medioni 1991; docs/method.md
// "PointToPlaneErrorMinimizer"). For a reading point p (map frame, current estimate) matched to a
// map point q with normal n, the residual is r = (p - q) . n. A small correction (rotation vector w
// about a pivot c, translation t) moves p to p + w x (p - c) + t, so r changes by J . [w; t] with
// J = [(p - c) x n; n] (small-angle linearisation; one Gauss-Newton step on SE(3)). The pivot
// is the reading's centroid, so rotation and translation decouple wherever the rig is in the
// map (libpointmatcher pivots on the map origin). The weighted normal equations
//     (sum w J J^T) x = -sum w J r
// are solved by LDLT when well posed. For the rank test the rotation is scaled by the RMS
// lever arm rho (rotation in metres at the points, so all six unknowns share a unit); when
// eigenvalues fall below min_eigen_ratio of the largest (a plane, a corridor), the step is taken
// only in the observable subspace (truncated eigen-solve) and the rank is reported, so an
// unobservable direction stays at its initial value instead of drifting on noise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>

namespace tumble::icp {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct PlaneSystem {
    Eigen::Vector3d pivot_m = Eigen::Vector3d::Zero();  ///< c: the rotation's centre
    Matrix6d A = Matrix6d::Zero();
    Vector6d b = Vector6d::Zero();
    double weighted_r2_m2 = 0.0;      ///< sum w r^2 [m^2]
    double weighted_lever2_m2 = 0.0;  ///< sum w |p - c|^2 [m^2]
    double weight_sum = 0.0;
    std::size_t rows = 0;

    void clear(const Eigen::Vector3d& pivot = Eigen::Vector3d::Zero()) {
        *this = PlaneSystem{};
        pivot_m = pivot;
    }
    void add(const Eigen::Vector3d& p_m,
             const Eigen::Vector3d& q_m,
             const Eigen::Vector3d& n,
             double w) {
        const Eigen::Vector3d lever = p_m - pivot_m;
        Vector6d J;
        J.head<3>() = lever.cross(n);
        J.tail<3>() = n;
        const double r = (p_m - q_m).dot(n);
        A.selfadjointView<Eigen::Upper>().rankUpdate(J, w);
        b.noalias() -= (w * r) * J;
        weighted_r2_m2 += w * r * r;
        weighted_lever2_m2 += w * lever.squaredNorm();
        weight_sum += w;
        ++rows;
    }
};

struct PlaneStep {
    Eigen::Isometry3d dT = Eigen::Isometry3d::Identity();  ///< applied on the left: p <- dT p
    Vector6d x = Vector6d::Zero();                         ///< [w (rad); t (m)]
    int rank = 0;
    double min_eigen_ratio = 0.0;  ///< smallest / largest eigenvalue of the scaled system
    bool ok = false;               ///< false: no information at all (rank 0)
};

/// Solves the system accumulated by PlaneSystem::add (only its upper triangle is filled).
PlaneStep solve_point_to_plane(const PlaneSystem& sys, double min_eigen_ratio);

}  // namespace tumble::icp
