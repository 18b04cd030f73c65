// The rig and SAAVE parameters of a run: the log's calibration message, then the config file
// (docs/saave-evaluation.md "Config file"). Works on text; rigsaave's main reads the file.
#include <cmath>

#include "config/toml_lite.hpp"
#include "lcm/channels.hpp"
#include "rig/rig_lcm.hpp"
#include "rigsaave.hpp"

namespace tumble::rigsaave {

const char* lever_arm_source_name(LeverArmSource s) {
    switch (s) {
        case LeverArmSource::kCalibration:
            return "calibration";
        case LeverArmSource::kConfigCom:
            return "config com_rig_m";
        case LeverArmSource::kConfigLeverArm:
            return "config lever_arm_imu_m";
    }
    return "?";
}

saave::PipelineParams params_from_rig(const rigspec::Rig& rig) {
    saave::PipelineParams p;
    if (const rigspec::ImuCalib* imu = rig.imu("mti30")) {
        p.imu.gyro_saturation_radps = {
            imu->gyro_saturation_radps, imu->gyro_saturation_radps, imu->gyro_saturation_radps};
        p.imu.accel_range_mps2 = imu->accel_saturation_mps2;
        p.smoother.gyro_var_rad2ps2 =
            saave::discrete_variance_from_density(imu->gyro_noise_density, imu->rate_hz);
    }
    if (auto t = rig.lever_arm_imu_m("mti30")) p.imu.lever_arm_imu_m = {t->x(), t->y(), t->z()};
    return p;
}

namespace {

using config::Reader;

bool read_vec3(Reader& r, const std::string& key, Eigen::Vector3d& v) {
    double a[3] = {v.x(), v.y(), v.z()};
    if (!r.get_vec(key, a, 3)) return false;
    v = Eigen::Vector3d(a[0], a[1], a[2]);
    return true;
}

// [rig] and [mti30]: the calibration's values, overridden (the same keys as rigd's config).
void read_rig(Reader& r, std::optional<rigspec::Rig>& rig, Setup& s) {
    Eigen::Vector3d com = rig ? rig->com_rig_m : Eigen::Vector3d::Zero();
    const bool com_set = read_vec3(r, "rig.com_rig_m", com);
    rigspec::SensorPose pose{"mti30", Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()};
    rigspec::ImuCalib cal;
    cal.name = "mti30";
    if (rig) {
        if (const auto* p = rig->sensor("mti30")) pose = *p;
        if (const auto* c = rig->imu("mti30")) cal = *c;
    }
    const bool pose_set = read_vec3(r, "mti30.p_rig_m", pose.p_rig_sensor_m);
    double q[4] = {
        pose.q_rig_sensor.w(), pose.q_rig_sensor.x(), pose.q_rig_sensor.y(), pose.q_rig_sensor.z()};
    if (r.get_vec("mti30.q_rig_wxyz", q, 4)) {
        const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (std::abs(n - 1.0) > 1e-6)
            r.error("mti30.q_rig_wxyz", "quaternion is not unit");
        else
            pose.q_rig_sensor = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    }
    r.get("mti30.gyro_saturation_radps", cal.gyro_saturation_radps, 0.1, 100.0);
    r.get("mti30.accel_saturation_mps2", cal.accel_saturation_mps2, 1.0, 2000.0);
    r.get("mti30.gyro_noise_density", cal.gyro_noise_density, 0.0, 1.0);
    r.get("mti30.rate_hz", cal.rate_hz, 1.0, 10000.0);
    // Without a calibration message a pose describes the rig only with a centre of mass.
    if (!rig && pose_set && com_set) rig.emplace();
    if (rig) {
        rig->com_rig_m = com;
        auto put = [](auto& list, const auto& item) {
            for (auto& x : list)
                if (x.name == item.name) return void(x = item);
            list.push_back(item);
        };
        if (pose_set || rig->sensor("mti30") != nullptr) put(rig->sensors, pose);
        put(rig->imus, cal);
        if (com_set || pose_set) s.lever_arm_source = LeverArmSource::kConfigCom;
    }
    s.params = rig ? params_from_rig(*rig) : saave::PipelineParams{};
    if (!rig) {
        // No rig: the IMU's own values still count.
        s.params.imu.gyro_saturation_radps = {
            cal.gyro_saturation_radps, cal.gyro_saturation_radps, cal.gyro_saturation_radps};
        s.params.imu.accel_range_mps2 = cal.accel_saturation_mps2;
        s.params.smoother.gyro_var_rad2ps2 =
            saave::discrete_variance_from_density(cal.gyro_noise_density, cal.rate_hz);
    }
    double t[3] = {0.0, 0.0, 0.0};
    if (r.get_vec("mti30.lever_arm_imu_m", t, 3)) {
        s.params.imu.lever_arm_imu_m = {t[0], t[1], t[2]};
        s.lever_arm_source = LeverArmSource::kConfigLeverArm;
    }
}

// [saave]: the rigd names where rigd has them (rigd's config.cpp read_saave).
void read_saave(Reader& r, saave::PipelineParams& p) {
    r.get("saave.gyro_margin_radps", p.detector.gyro_margin_radps, 0.0, 5.0);
    r.get("saave.accel_margin_mps2", p.detector.accel_margin_mps2, 0.0, 100.0);
    r.get("saave.jerk_psd_rad2ps5", p.smoother.jerk_psd_rad2ps5, 1e-6, 1e12);
    r.get("saave.gyro_var_rad2ps2", p.smoother.gyro_var_rad2ps2, 1e-12, 1e3);
    r.get("saave.estimate_var_rad2ps2", p.smoother.estimate_var_rad2ps2, 1e-9, 1e6);
    r.get("saave.min_lever_arm_m", p.estimator.min_lever_arm_m, 0.0, 1.0);
    r.get("saave.min_axis_rate_radps", p.estimator.min_axis_rate_radps, 0.0, 100.0);
    r.get("saave.min_axis_share", p.estimator.min_axis_share, 0.0, 1.0);
    r.get("saave.max_tangential_ratio", p.estimator.max_tangential_ratio, 0.0, 100.0);
    r.get("saave.tangential_slack_mps2", p.estimator.tangential_slack_mps2, 0.0, 1000.0);
    r.get("saave.multi_axis_from_prior", p.estimator.options.multi_axis_from_prior);
    r.get("saave.flight_gate", p.estimator.options.flight_gate);
    r.get("saave.tangential_check", p.estimator.options.tangential_check);
    r.get("saave.axis_from_reading_when_none", p.estimator.options.axis_from_reading_when_none);
    r.get("saave.lower_bound_when_rejected", p.lower_bound_when_rejected);
}

}  // namespace

Setup make_setup(const rig::calibration_t* calibration,
                 const std::string& config_text,
                 const std::string& file) {
    Setup s;
    std::optional<rigspec::Rig> rig;
    if (calibration != nullptr) {
        rigspec::Rig r;
        for (const std::string& p : rigspec::from_message(*calibration, r))
            s.warnings.push_back("calibration: " + p);
        rig = std::move(r);
    }
    config::Document doc;
    if (!config_text.empty()) {
        if (auto err = config::parse(config_text, doc))
            throw ConfigError{{file + ":" + std::to_string(err->line) + ": " + err->message}};
    }
    Reader r(doc, file);
    read_rig(r, rig, s);
    read_saave(r, s.params);
    r.check_unknown();
    if (!r.errors().empty()) throw ConfigError{r.errors()};
    const bool have_lever = s.lever_arm_source == LeverArmSource::kConfigLeverArm ||
                            (rig && rig->lever_arm_imu_m("mti30"));
    if (!have_lever) {
        if (calibration == nullptr)
            throw ConfigError{{"no calibration message (" + std::string(channels::kCalibration) +
                               ") in the log and no MTi-30 lever arm in a config file: give "
                               "--config with [mti30] lever_arm_imu_m, or [rig] com_rig_m and "
                               "[mti30] p_rig_m"}};
        throw ConfigError{
            {"the calibration message has no 'mti30' sensor pose: give --config "
             "with [mti30] lever_arm_imu_m"}};
    }
    s.rig = std::move(rig);
    return s;
}

}  // namespace tumble::rigsaave
