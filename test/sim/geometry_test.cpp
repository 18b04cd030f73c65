// common/geometry/so3.hpp: the SO(3)/SE(3) helpers rigsim and the mapper share.
#include <gtest/gtest.h>

#include "geometry/so3.hpp"

using namespace tumble::geometry;

TEST(Geometry, HatIsCrossProduct) {
    const Vec3 a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
    EXPECT_LT((hat(a) * b - a.cross(b)).norm(), 1e-15);
    EXPECT_LT((vee(hat(a)) - a).norm(), 1e-15);
}

TEST(Geometry, ExpLogRoundTrip) {
    // from tiny (Taylor branch) to near pi
    for (const double ang : {1e-9, 1e-5, 0.1, 1.0, 2.5, 3.1}) {
        const Vec3 phi = ang * Vec3(0.2, -0.5, 0.84).normalized();
        EXPECT_LT((Log(Exp(phi)) - phi).norm(), 1e-12 * std::max(1.0, ang)) << ang;
        EXPECT_LT((Exp(phi) - Eigen::AngleAxisd(ang, phi.normalized()).toRotationMatrix()).norm(),
                  1e-14);
    }
}

TEST(Geometry, SlerpEndpointsAndMidpoint) {
    const Quat a(Eigen::AngleAxisd(0.2, Vec3::UnitX()));
    const Quat b(Eigen::AngleAxisd(1.4, Vec3::UnitX()));
    EXPECT_LT(slerp(a, b, 0.0).angularDistance(a), 1e-12);
    EXPECT_LT(slerp(a, b, 1.0).angularDistance(b), 1e-12);
    EXPECT_LT(slerp(a, b, 0.5).angularDistance(Quat(Eigen::AngleAxisd(0.8, Vec3::UnitX()))), 1e-12);
    // shortest arc even when b is given with the opposite sign
    Quat nb = b;
    nb.coeffs() = -nb.coeffs();
    EXPECT_LT(slerp(a, nb, 0.5).angularDistance(Quat(Eigen::AngleAxisd(0.8, Vec3::UnitX()))),
              1e-12);
}

TEST(Geometry, QuatDerivativeMatchesExp) {
    // q(t+h) = q exp(w h): the derivative's finite difference, error O(h)
    const Quat q(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
    const Vec3 w(3.0, -1.0, 0.5);
    const double h = 1e-7;
    const Eigen::Vector4d fd = ((q * exp_quat(w * h)).coeffs() - q.coeffs()) / h;
    EXPECT_LT((fd - quat_derivative(q, w)).norm(), 1e-6);
}

TEST(Geometry, Se3RoundTripAndInverse) {
    Eigen::Matrix<double, 6, 1> xi;
    xi << 0.5, -0.2, 1.0, 0.3, 0.9, -0.4;
    const Pose T = exp_se3(xi);
    EXPECT_LT((log_se3(T) - xi).norm(), 1e-12);
    const Pose I = T * T.inverse();
    EXPECT_LT(I.t.norm(), 1e-14);
    EXPECT_LT(I.q.angularDistance(Quat::Identity()), 1e-12);
    const Vec3 p(1, 2, 3);
    EXPECT_LT((T.inverse() * (T * p) - p).norm(), 1e-14);
}

TEST(Geometry, RightJacobianFirstOrder) {
    // Exp(phi + d) ~ Exp(phi) Exp(Jr d) for small d
    const Vec3 phi(0.4, -0.8, 0.3), d(1e-6, -2e-6, 1.5e-6);
    const Mat3 lhs = Exp(phi + d), rhs = Exp(phi) * Exp(right_jacobian(phi) * d);
    EXPECT_LT((lhs - rhs).norm(), 1e-11);
}
