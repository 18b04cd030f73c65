#include "calibration_error.hpp"

#include <cmath>

#include "rng.hpp"

namespace tumble::rigsim {

namespace {

constexpr uint64_t kCalibrationStream = 51;  // rng streams of a run: docs/rigsim.md

double com_axis_error(const CalibrationErrorParams& p, Rng& rng) {
    const double half = p.balance_contact_width_m / 2.0;
    double sum = 0.0;
    for (int k = 0; k < p.balances_per_axis; ++k) sum += rng.uniform(-half, half);
    const double n = static_cast<double>(std::max(p.balances_per_axis, 1));
    return sum / n + p.com_measure_sigma_m * rng.normal();
}

geometry::Vec3 uniform3(Rng& rng, double half) {
    const double x = rng.uniform(-half, half);
    const double y = rng.uniform(-half, half);
    const double z = rng.uniform(-half, half);
    return {x, y, z};
}

}  // namespace

CalibrationError draw_calibration_error(const CalibrationErrorParams& p,
                                        uint64_t seed,
                                        const std::vector<std::string>& sensor_names) {
    Rng rng(seed, kCalibrationStream);
    CalibrationError e;
    for (int i = 0; i < 3; ++i) e.com_m[i] = com_axis_error(p, rng);
    for (const std::string& name : sensor_names) {
        SensorCalibrationError s;
        s.name = name;
        s.p_m = uniform3(rng, p.mount_translation_halfwidth_m);
        s.rot_deg = uniform3(rng, p.mount_rotation_halfwidth_deg);
        e.sensors.push_back(s);
    }
    return e;
}

rigspec::Rig as_measured(const rigspec::Rig& truth, const CalibrationError& e) {
    rigspec::Rig r = truth;
    r.com_rig_m += e.com_m;
    for (const SensorCalibrationError& s : e.sensors) {
        for (rigspec::SensorPose& pose : r.sensors) {
            if (pose.name != s.name) continue;
            pose.p_rig_sensor_m += s.p_m;
            const geometry::Vec3 r_rad = s.rot_deg * (M_PI / 180.0);
            const double angle = r_rad.norm();
            if (angle > 0.0) {
                const Eigen::Quaterniond dq(Eigen::AngleAxisd(angle, r_rad / angle));
                pose.q_rig_sensor = (pose.q_rig_sensor * dq).normalized();
            }
        }
    }
    return r;
}

}  // namespace tumble::rigsim
