#include "rig/rig_file.hpp"

#include <cmath>

#include "config/writer.hpp"

namespace tumble::rigspec {

namespace {

using config::Reader;

constexpr const char* kLidars[] = {"rs16"};
constexpr const char* kImus[] = {"mti30", "vn100"};

bool read_vec3(Reader& r, const std::string& key, Eigen::Vector3d& v) {
    double a[3] = {v.x(), v.y(), v.z()};
    if (!r.get_vec(key, a, 3)) return false;
    v = Eigen::Vector3d(a[0], a[1], a[2]);
    return true;
}

template <typename T>
T& find_or_add(std::vector<T>& list, const std::string& name) {
    for (auto& x : list)
        if (x.name == name) return x;
    list.push_back({});
    list.back().name = name;
    return list.back();
}

// A sensor table present in the file: the sensor's pose, added when the rig lacks it.
void read_pose(Reader& r, const std::string& table, Rig& rig, const std::string& name) {
    SensorPose& s = find_or_add(rig.sensors, name);
    r.get(table + ".serial", s.serial);
    read_vec3(r, table + ".p_rig_m", s.p_rig_sensor_m);
    double q[4] = {s.q_rig_sensor.w(), s.q_rig_sensor.x(), s.q_rig_sensor.y(), s.q_rig_sensor.z()};
    if (!r.get_vec(table + ".q_rig_wxyz", q, 4)) return;
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(n - 1.0) > 1e-6)
        r.error(table + ".q_rig_wxyz", "quaternion is not unit (norm " + std::to_string(n) + ")");
    else
        s.q_rig_sensor = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

void read_matrix3(Reader& r, const std::string& key, Eigen::Matrix3d& m) {
    double a[9];
    for (int i = 0; i < 9; ++i) a[i] = m(i / 3, i % 3);
    if (r.get_vec(key, a, 9))
        for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = a[i];
}

void put_matrix3(config::Writer& w, const std::string& key, const Eigen::Matrix3d& m) {
    double a[9];
    for (int i = 0; i < 9; ++i) a[i] = m(i / 3, i % 3);
    w.set(key, a, 9);
}

void read_beams(Reader& r, const std::string& key, std::vector<double>& table) {
    std::vector<double> a(kLidarBeams, 0.0);
    if (r.get_vec(key, a.data(), a.size())) table = a;
}

void read_lidar(Reader& r, const std::string& name, Rig& rig) {
    const std::string t = "rig." + name;
    read_pose(r, t, rig, name);
    rig.lidar_model = name;
    read_beams(r, t + ".beam_elevation_deg", rig.beam_elevation_deg);
    read_beams(r, t + ".beam_range_offset_m", rig.beam_range_offset_m);
    int rpm = static_cast<int>(rig.lidar_rpm);
    if (r.get(t + ".rpm", rpm, 0, 1200)) {
        if (rpm != 0 && rpm != 300 && rpm != 600 && rpm != 1200)
            r.error(t + ".rpm",
                    "must be 300, 600 or 1200 (docs/protocols/rs16.md §2.3), or 0 to keep the "
                    "lidar's");
        else
            rig.lidar_rpm = rpm;
    }
    double res = rig.lidar_range_resolution_m;
    if (r.get(t + ".range_resolution_m", res, 0.0, 0.01)) {
        if (res != 0.0 && res != 0.005 && res != 0.01)
            r.error(t + ".range_resolution_m", "must be 0.005, 0.01, or 0 for the DIFOP rule");
        else
            rig.lidar_range_resolution_m = res;
    }
}

void read_imu(Reader& r, const std::string& name, Rig& rig) {
    const std::string t = "rig." + name;
    read_pose(r, t, rig, name);
    ImuCalib& c = find_or_add(rig.imus, name);
    r.get(t + ".rate_hz", c.rate_hz, 1.0, 2000.0);
    r.get(t + ".gyro_saturation_radps", c.gyro_saturation_radps, 0.1, 100.0);
    r.get(t + ".accel_saturation_mps2", c.accel_saturation_mps2, 1.0, 2000.0);
    r.get(t + ".gyro_noise_density", c.gyro_noise_density, 0.0, 1.0);
    r.get(t + ".accel_noise_density", c.accel_noise_density, 0.0, 1.0);
    r.get(t + ".gyro_bias_walk", c.gyro_bias_walk, 0.0, 1.0);
    r.get(t + ".accel_bias_walk", c.accel_bias_walk, 0.0, 10.0);
    read_matrix3(r, t + ".gyro_correction", c.gyro_correction);
    read_matrix3(r, t + ".accel_correction", c.accel_correction);
    GyroBias& b = c.gyro_bias;
    if (read_vec3(r, t + ".gyro_bias_radps", b.radps)) {
        b.source = GyroBias::Source::kRigFile;
        b.mono_ns = 0;
    }
    read_vec3(r, t + ".gyro_bias_sigma_radps", b.sigma_radps);
    r.get(t + ".gyro_bias_temperature_c", b.temperature_c, -60.0, 125.0);
}

bool has_table(const config::Document& doc, const std::string& table) {
    if (doc.tables.count(table)) return true;
    const std::string prefix = table + ".";
    for (const auto& [k, v] : doc.values)
        if (k.rfind(prefix, 0) == 0) return true;
    return false;
}

void put3(config::Writer& w, const std::string& key, const Eigen::Vector3d& v) {
    w.set(key, v.data(), 3);
}

}  // namespace

void read_rig(Reader& r, Rig& rig) {
    r.get("rig.name", rig.name);
    read_vec3(r, "rig.com_rig_m", rig.com_rig_m);
    read_vec3(r, "rig.com_sigma_m", rig.com_sigma_m);
    r.get("rig.mass_kg", rig.mass_kg, 0.01, 1000.0);
    read_vec3(r, "rig.cage_min_lidar_m", rig.cage_min_lidar_m);
    read_vec3(r, "rig.cage_max_lidar_m", rig.cage_max_lidar_m);
    for (const char* name : kLidars)
        if (has_table(r.document(), std::string("rig.") + name)) read_lidar(r, name, rig);
    for (const char* name : kImus)
        if (has_table(r.document(), std::string("rig.") + name)) read_imu(r, name, rig);
}

std::string rig_to_toml(const Rig& rig) {
    config::Writer w;
    w.set("rig.name", rig.name);
    put3(w, "rig.com_rig_m", rig.com_rig_m);
    put3(w, "rig.com_sigma_m", rig.com_sigma_m);
    w.set("rig.mass_kg", rig.mass_kg);
    put3(w, "rig.cage_min_lidar_m", rig.cage_min_lidar_m);
    put3(w, "rig.cage_max_lidar_m", rig.cage_max_lidar_m);
    for (const SensorPose& s : rig.sensors) {
        const std::string t = "rig." + s.name;
        if (!s.serial.empty()) w.set(t + ".serial", s.serial);
        put3(w, t + ".p_rig_m", s.p_rig_sensor_m);
        const double q[4] = {
            s.q_rig_sensor.w(), s.q_rig_sensor.x(), s.q_rig_sensor.y(), s.q_rig_sensor.z()};
        w.set(t + ".q_rig_wxyz", q, 4);
    }
    if (rig.sensor("rs16")) {
        w.set("rig.rs16.rpm", static_cast<int64_t>(rig.lidar_rpm));
        w.set("rig.rs16.range_resolution_m", rig.lidar_range_resolution_m);
        if (!rig.beam_elevation_deg.empty())
            w.set("rig.rs16.beam_elevation_deg",
                  rig.beam_elevation_deg.data(),
                  rig.beam_elevation_deg.size());
        if (!rig.beam_range_offset_m.empty())
            w.set("rig.rs16.beam_range_offset_m",
                  rig.beam_range_offset_m.data(),
                  rig.beam_range_offset_m.size());
    }
    for (const ImuCalib& c : rig.imus) {
        const std::string t = "rig." + c.name;
        w.set(t + ".rate_hz", c.rate_hz);
        w.set(t + ".gyro_saturation_radps", c.gyro_saturation_radps);
        w.set(t + ".accel_saturation_mps2", c.accel_saturation_mps2);
        w.set(t + ".gyro_noise_density", c.gyro_noise_density);
        w.set(t + ".accel_noise_density", c.accel_noise_density);
        w.set(t + ".gyro_bias_walk", c.gyro_bias_walk);
        w.set(t + ".accel_bias_walk", c.accel_bias_walk);
        if (!c.gyro_correction.isIdentity(0.0))
            put_matrix3(w, t + ".gyro_correction", c.gyro_correction);
        if (!c.accel_correction.isIdentity(0.0))
            put_matrix3(w, t + ".accel_correction", c.accel_correction);
        if (c.gyro_bias.source != GyroBias::Source::kNone) {
            put3(w, t + ".gyro_bias_radps", c.gyro_bias.radps);
            put3(w, t + ".gyro_bias_sigma_radps", c.gyro_bias.sigma_radps);
            if (!std::isnan(c.gyro_bias.temperature_c))
                w.set(t + ".gyro_bias_temperature_c", c.gyro_bias.temperature_c);
        }
    }
    return w.str();
}

saave::PipelineParams saave_params_from_rig(const Rig& rig, saave::PipelineParams p) {
    if (const ImuCalib* imu = rig.imu("mti30")) {
        p.imu.gyro_saturation_radps = {
            imu->gyro_saturation_radps, imu->gyro_saturation_radps, imu->gyro_saturation_radps};
        p.imu.accel_range_mps2 = imu->accel_saturation_mps2;
        p.smoother.gyro_var_rad2ps2 =
            saave::discrete_variance_from_density(imu->gyro_noise_density, imu->rate_hz);
        // The estimator's and the lever-arm filter's per-sample noise at the IMU's own rate.
        const double sg = std::sqrt(p.smoother.gyro_var_rad2ps2);
        const double sa = std::sqrt(
            saave::discrete_variance_from_density(imu->accel_noise_density, imu->rate_hz));
        p.estimator.gyro_sigma_radps = p.lever_arm.gyro_sigma_radps = sg;
        p.estimator.accel_sigma_mps2 = p.lever_arm.accel_sigma_mps2 = sa;
    }
    if (auto t = rig.lever_arm_imu_m("mti30")) p.imu.lever_arm_imu_m = {t->x(), t->y(), t->z()};
    // The lever arm is as uncertain as the COM (the IMU's position is known far better): the
    // largest per-axis σ the rig states, else the default.
    if (rig.com_sigma_m.maxCoeff() > 0.0) p.imu.lever_arm_sigma_m = rig.com_sigma_m.maxCoeff();
    if (const ImuCalib* imu = rig.imu("mti30")) {
        for (int i = 0; i < 9; ++i) {
            p.imu.gyro_correction[static_cast<std::size_t>(i)] = imu->gyro_correction(i / 3, i % 3);
            p.imu.accel_correction[static_cast<std::size_t>(i)] =
                imu->accel_correction(i / 3, i % 3);
        }
    }
    return p;
}

void read_saave(Reader& r, saave::PipelineParams& p, bool* lever_arm_from_config) {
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
    r.get("saave.per_sample_variance", p.estimator.options.per_sample_variance);
    std::string mode;
    if (r.get_one_of("saave.lever_arm", mode, {"auto", "fixed"}))
        p.lever_arm_mode =
            mode == "auto" ? saave::LeverArmMode::kAuto : saave::LeverArmMode::kFixed;
    r.get("saave.lever_arm_sigma_m", p.imu.lever_arm_sigma_m, 1e-5, 1.0);
    r.get("saave.lever_arm_walk_m_per_sqrts", p.lever_arm.lever_arm_walk_m_per_sqrts, 0.0, 1.0);
    r.get("saave.lever_arm_unmodelled_sigma_mps2", p.lever_arm.unmodelled_sigma_mps2, 0.0, 100.0);
    double t[3] = {0.0, 0.0, 0.0};
    if (r.get_vec("saave.lever_arm_imu_m", t, 3)) {
        p.imu.lever_arm_imu_m = {t[0], t[1], t[2]};
        if (lever_arm_from_config) *lever_arm_from_config = true;
    }
}

}  // namespace tumble::rigspec
