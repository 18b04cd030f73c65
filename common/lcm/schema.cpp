#include "lcm/schema.hpp"

#include <algorithm>
#include <limits>

#include "lcm/decode.hpp"
#include "rig/calibration_v1_t.hpp"
#include "rig/lidar_packet_v1_t.hpp"

namespace tumble::lcmmsg {

namespace {

void identity9(double* m) {
    std::fill(m, m + 9, 0.0);
    m[0] = m[4] = m[8] = 1.0;
}

rig::sensor_pose_t upgrade(const rig::sensor_pose_v1_t& v1) {
    rig::sensor_pose_t p{};
    p.name = v1.name;
    std::copy(v1.p_rig_sensor_m, v1.p_rig_sensor_m + 3, p.p_rig_sensor_m);
    std::copy(v1.q_rig_sensor_wxyz, v1.q_rig_sensor_wxyz + 4, p.q_rig_sensor_wxyz);
    return p;
}

rig::imu_calib_t upgrade(const rig::imu_calib_v1_t& v1) {
    rig::imu_calib_t c{};
    c.name = v1.name;
    std::copy(v1.lever_arm_imu_m, v1.lever_arm_imu_m + 3, c.lever_arm_imu_m);
    c.gyro_saturation_radps = v1.gyro_saturation_radps;
    c.accel_saturation_mps2 = v1.accel_saturation_mps2;
    c.gyro_noise_density = v1.gyro_noise_density;
    c.accel_noise_density = v1.accel_noise_density;
    c.gyro_bias_walk = v1.gyro_bias_walk;
    c.accel_bias_walk = v1.accel_bias_walk;
    c.rate_hz = v1.rate_hz;
    identity9(c.gyro_correction);
    identity9(c.accel_correction);
    c.gyro_bias_source = 0;
    c.gyro_bias_temperature_c = std::numeric_limits<double>::quiet_NaN();
    return c;
}

rig::calibration_t upgrade(const rig::calibration_v1_t& v1) {
    rig::calibration_t m{};
    m.mono_ns = v1.mono_ns;
    m.schema = 1;
    m.rig_name = v1.rig_name;
    std::copy(v1.com_rig_m, v1.com_rig_m + 3, m.com_rig_m);
    m.mass_kg = v1.mass_kg;
    for (const auto& s : v1.sensors) m.sensors.push_back(upgrade(s));
    m.num_sensors = static_cast<int32_t>(m.sensors.size());
    for (const auto& i : v1.imus) m.imus.push_back(upgrade(i));
    m.num_imus = static_cast<int32_t>(m.imus.size());
    m.lidar_model = "rs16";  // the only lidar schema 1 knew
    m.lidar_rpm = v1.lidar_rpm;
    m.lidar_range_resolution_m = v1.lidar_range_resolution_m;
    m.num_beams = 0;
    std::copy(v1.cage_min_lidar_m, v1.cage_min_lidar_m + 3, m.cage_min_lidar_m);
    std::copy(v1.cage_max_lidar_m, v1.cage_max_lidar_m + 3, m.cage_max_lidar_m);
    return m;
}

}  // namespace

int decode_calibration(std::span<const uint8_t> data, rig::calibration_t& out) {
    if (decode_exact(data, out)) return 2;
    rig::calibration_v1_t v1{};
    if (!decode_exact(data, v1)) return 0;
    out = upgrade(v1);
    return 1;
}

int decode_lidar_packet(std::span<const uint8_t> data, rig::lidar_packet_t& out) {
    if (decode_exact(data, out)) return 2;
    rig::lidar_packet_v1_t v1{};
    if (!decode_exact(data, v1)) return 0;
    out.recv_ns = v1.recv_ns;
    out.recv_user_ns = v1.recv_user_ns;
    out.device_time_ns = v1.device_time_ns;
    out.t_ns = v1.t_ns;
    out.seq = v1.seq;
    out.src_port = v1.src_port;
    out.dst_port = v1.dst_port;
    out.src_ip = v1.src_ip;
    out.len = v1.len;
    out.data = std::move(v1.data);
    out.continuity = kContinuityNotJudged;
    out.missing_before = 0;
    return 1;
}

std::optional<rs16::ContinuityResult> judged_continuity(const rig::lidar_packet_t& m) {
    if (m.continuity < 0 || m.continuity > static_cast<int8_t>(rs16::Continuity::kClockStep) ||
        m.missing_before < 0)
        return std::nullopt;
    rs16::ContinuityResult c;
    c.kind = static_cast<rs16::Continuity>(m.continuity);
    c.missing = c.kind == rs16::Continuity::kGap ? static_cast<uint32_t>(m.missing_before) : 0;
    return c;
}

}  // namespace tumble::lcmmsg
