#include "rig/rig_lcm.hpp"

#include <algorithm>

#include "lcm/schema.hpp"

namespace tumble::rigspec {

namespace {
void put3(double* dst, const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) dst[i] = v[i];
}
Eigen::Vector3d get3(const double* src) { return {src[0], src[1], src[2]}; }
void put9(double* dst, const Eigen::Matrix3d& m) {
    for (int i = 0; i < 9; ++i) dst[i] = m(i / 3, i % 3);
}
Eigen::Matrix3d get9(const double* src) {
    Eigen::Matrix3d m;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = src[i];
    return m;
}

void put_bias(rig::imu_calib_t& c, const GyroBias& b) {
    c.gyro_bias_source = static_cast<int8_t>(b.source);
    c.gyro_bias_mono_ns = b.mono_ns;
    put3(c.gyro_bias_radps, b.radps);
    put3(c.gyro_bias_sigma_radps, b.sigma_radps);
    c.gyro_bias_temperature_c = b.temperature_c;
}

GyroBias get_bias(const rig::imu_calib_t& c) {
    GyroBias b;
    if (c.gyro_bias_source < 1 || c.gyro_bias_source > 2) return b;
    b.source = static_cast<GyroBias::Source>(c.gyro_bias_source);
    b.mono_ns = c.gyro_bias_mono_ns;
    b.radps = get3(c.gyro_bias_radps);
    b.sigma_radps = get3(c.gyro_bias_sigma_radps);
    b.temperature_c = c.gyro_bias_temperature_c;
    return b;
}
}  // namespace

rig::calibration_t to_message(const Rig& r, int64_t mono_ns) {
    rig::calibration_t m{};
    m.mono_ns = mono_ns;
    m.schema = lcmmsg::kCalibrationSchema;
    m.rig_name = r.name;
    put3(m.com_rig_m, r.com_rig_m);
    put3(m.com_sigma_m, r.com_sigma_m);
    m.mass_kg = r.mass_kg;
    for (const auto& s : r.sensors) {
        rig::sensor_pose_t p{};
        p.name = s.name;
        p.serial = s.serial;
        put3(p.p_rig_sensor_m, s.p_rig_sensor_m);
        p.q_rig_sensor_wxyz[0] = s.q_rig_sensor.w();
        p.q_rig_sensor_wxyz[1] = s.q_rig_sensor.x();
        p.q_rig_sensor_wxyz[2] = s.q_rig_sensor.y();
        p.q_rig_sensor_wxyz[3] = s.q_rig_sensor.z();
        m.sensors.push_back(p);
    }
    m.num_sensors = static_cast<int32_t>(m.sensors.size());
    for (const auto& i : r.imus) {
        rig::imu_calib_t c{};
        c.name = i.name;
        if (auto t = r.lever_arm_imu_m(i.name)) put3(c.lever_arm_imu_m, *t);
        c.gyro_saturation_radps = i.gyro_saturation_radps;
        c.accel_saturation_mps2 = i.accel_saturation_mps2;
        c.gyro_noise_density = i.gyro_noise_density;
        c.accel_noise_density = i.accel_noise_density;
        c.gyro_bias_walk = i.gyro_bias_walk;
        c.accel_bias_walk = i.accel_bias_walk;
        c.rate_hz = i.rate_hz;
        put9(c.gyro_correction, i.gyro_correction);
        put9(c.accel_correction, i.accel_correction);
        put_bias(c, i.gyro_bias);
        m.imus.push_back(c);
    }
    m.num_imus = static_cast<int32_t>(m.imus.size());
    m.lidar_model = r.lidar_model;
    m.lidar_rpm = r.lidar_rpm;
    m.lidar_range_resolution_m = r.lidar_range_resolution_m;
    // One beam count for both tables: a rig with only one of them sends the other as zeros
    // (elevations then come from the DIFOP: from_message drops an all-zero table).
    const std::size_t beams = std::max(r.beam_elevation_deg.size(), r.beam_range_offset_m.size());
    m.num_beams = static_cast<int32_t>(beams);
    m.beam_elevation_deg = r.beam_elevation_deg;
    m.beam_elevation_deg.resize(beams, 0.0);
    m.beam_range_offset_m = r.beam_range_offset_m;
    m.beam_range_offset_m.resize(beams, 0.0);
    put3(m.cage_min_lidar_m, r.cage_min_lidar_m);
    put3(m.cage_max_lidar_m, r.cage_max_lidar_m);
    return m;
}

std::vector<std::string> from_message(const rig::calibration_t& m, Rig& out) {
    Rig r;
    r.name = m.rig_name;
    r.com_rig_m = get3(m.com_rig_m);
    r.com_sigma_m = get3(m.com_sigma_m);
    r.mass_kg = m.mass_kg;
    r.sensors.clear();
    for (const auto& p : m.sensors) {
        SensorPose s;
        s.name = p.name;
        s.serial = p.serial;
        s.p_rig_sensor_m = get3(p.p_rig_sensor_m);
        s.q_rig_sensor = Eigen::Quaterniond(p.q_rig_sensor_wxyz[0],
                                            p.q_rig_sensor_wxyz[1],
                                            p.q_rig_sensor_wxyz[2],
                                            p.q_rig_sensor_wxyz[3]);
        r.sensors.push_back(s);
    }
    r.imus.clear();
    for (const auto& c : m.imus) {
        ImuCalib i;
        i.name = c.name;
        i.gyro_saturation_radps = c.gyro_saturation_radps;
        i.accel_saturation_mps2 = c.accel_saturation_mps2;
        i.gyro_noise_density = c.gyro_noise_density;
        i.accel_noise_density = c.accel_noise_density;
        i.gyro_bias_walk = c.gyro_bias_walk;
        i.accel_bias_walk = c.accel_bias_walk;
        i.rate_hz = c.rate_hz;
        i.gyro_correction = get9(c.gyro_correction);
        i.accel_correction = get9(c.accel_correction);
        i.gyro_bias = get_bias(c);
        r.imus.push_back(i);
    }
    r.lidar_model = m.lidar_model;
    r.lidar_rpm = m.lidar_rpm;
    r.lidar_range_resolution_m = m.lidar_range_resolution_m;
    const auto all_zero = [](const std::vector<double>& v) {
        return std::all_of(v.begin(), v.end(), [](double x) { return x == 0.0; });
    };
    if (!all_zero(m.beam_elevation_deg)) r.beam_elevation_deg = m.beam_elevation_deg;
    if (!all_zero(m.beam_range_offset_m)) r.beam_range_offset_m = m.beam_range_offset_m;
    r.cage_min_lidar_m = get3(m.cage_min_lidar_m);
    r.cage_max_lidar_m = get3(m.cage_max_lidar_m);
    std::vector<std::string> problems = r.validate();
    for (const auto& c : m.imus) {
        auto t = r.lever_arm_imu_m(c.name);
        if (t && (*t - get3(c.lever_arm_imu_m)).norm() > 1e-3)
            problems.push_back("IMU '" + c.name +
                               "': lever arm in the message disagrees with the poses by more "
                               "than 1 mm");
    }
    out = std::move(r);
    return problems;
}

}  // namespace tumble::rigspec
