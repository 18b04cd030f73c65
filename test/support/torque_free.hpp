// A torque-free rigid body's angular rate, the free-flight motion the lever-arm tests and the
// SAAVE bench feed: Euler's equations I ω̇ = −ω × Iω in the principal (= IMU) axes, integrated
// with RK4. An asymmetric inertia makes ω wobble on all three axes, so every component of the
// lever arm is in M = [ω̇]× + [ω]×² (common/saave/lever_arm.hpp).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

namespace tumble::test {

struct RigidBodyRate {
    double t_s = 0.0;
    Eigen::Vector3d omega_radps = Eigen::Vector3d::Zero();
    Eigen::Vector3d omega_dot_radps2 = Eigen::Vector3d::Zero();
};

/// `samples` states at rate_hz from ω0 at t = 0, with steps_per_sample RK4 steps between two.
inline std::vector<RigidBodyRate> torque_free_rates(const Eigen::Vector3d& omega0_radps,
                                                    const Eigen::Vector3d& inertia_kgm2,
                                                    std::size_t samples,
                                                    double rate_hz,
                                                    int steps_per_sample) {
    const auto deriv = [&](const Eigen::Vector3d& w) -> Eigen::Vector3d {
        return (-w.cross(inertia_kgm2.cwiseProduct(w))).cwiseQuotient(inertia_kgm2);
    };
    const double h = 1.0 / (rate_hz * steps_per_sample);
    Eigen::Vector3d w = omega0_radps;
    std::vector<RigidBodyRate> out;
    out.reserve(samples);
    for (std::size_t j = 0; j < samples; ++j) {
        out.push_back({static_cast<double>(j) / rate_hz, w, deriv(w)});
        for (int s = 0; s < steps_per_sample; ++s) {
            const Eigen::Vector3d k1 = deriv(w), k2 = deriv(w + 0.5 * h * k1),
                                  k3 = deriv(w + 0.5 * h * k2), k4 = deriv(w + h * k3);
            w += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
    }
    return out;
}

}  // namespace tumble::test
