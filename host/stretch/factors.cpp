#include "stretch/factors.hpp"

namespace tumble::stretch {

Eigen::Matrix<double, 9, 9> sqrt_information(const imu::Mat9& cov) {
    using M9 = Eigen::Matrix<double, 9, 9>;
    // A covariance from the propagation is PD once the integration term is non-zero; should
    // rounding break that, add a jitter of 1e-12 of the mean variance and retry.
    M9 c = cov;
    const double jitter = 1e-12 * std::max(cov.trace() / 9.0, 1e-300);
    for (int attempt = 0; attempt < 8; ++attempt) {
        Eigen::LLT<M9> llt(c);
        if (llt.info() == Eigen::Success) {
            return llt.matrixL().solve(M9::Identity());
        }
        c += M9::Identity() * jitter * std::pow(10.0, attempt);
    }
    return M9::Identity();  // unreachable for a real covariance; keeps the factor finite
}

ImuFactor::ImuFactor(const imu::Preintegrated& pim, const Eigen::Vector3d& g_w_mps2)
    : dR_(pim.dR),
      dv_(pim.dv_mps),
      dp_(pim.dp_m),
      dt_(pim.dt_s),
      g_(g_w_mps2),
      sqrt_info_(sqrt_information(pim.cov)) {}

ceres::CostFunction* ImuFactor::create(const imu::Preintegrated& pim,
                                       const Eigen::Vector3d& g_w_mps2) {
    return new ceres::AutoDiffCostFunction<ImuFactor, 9, 4, 3, 3, 4, 3, 3>(
        new ImuFactor(pim, g_w_mps2));
}

ceres::CostFunction* VelocityPrior::create(const Eigen::Vector3d& v_prev_w_mps, double sigma_mps) {
    return new ceres::AutoDiffCostFunction<VelocityPrior, 3, 3>(
        new VelocityPrior(v_prev_w_mps, sigma_mps));
}

ceres::CostFunction* StretchFactor::create(const RelativePoseTarget* target, double sigma) {
    return new ceres::AutoDiffCostFunction<StretchFactor, 6, 4, 3, 4, 3>(
        new StretchFactor(target, sigma));
}

}  // namespace tumble::stretch
