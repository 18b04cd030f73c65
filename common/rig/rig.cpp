#include "rig/rig.hpp"

#include <cmath>

namespace tumble::rigspec {

Eigen::Isometry3d SensorPose::T_rig_sensor() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_rig_sensor.normalized().toRotationMatrix();
    T.translation() = p_rig_sensor_m;
    return T;
}

const SensorPose* Rig::sensor(const std::string& sensor_name) const {
    for (const auto& s : sensors)
        if (s.name == sensor_name) return &s;
    return nullptr;
}

const ImuCalib* Rig::imu(const std::string& imu_name) const {
    for (const auto& i : imus)
        if (i.name == imu_name) return &i;
    return nullptr;
}

std::optional<Eigen::Vector3d> Rig::lever_arm_imu_m(const std::string& imu_name) const {
    const SensorPose* s = sensor(imu_name);
    if (!s) return std::nullopt;
    return s->q_rig_sensor.normalized().conjugate() * (s->p_rig_sensor_m - com_rig_m);
}

std::optional<Eigen::Isometry3d> Rig::T_lidar_sensor(const std::string& sensor_name) const {
    const SensorPose* lidar = sensor("rs16");
    const SensorPose* s = sensor(sensor_name);
    if (!lidar || !s) return std::nullopt;
    return lidar->T_rig_sensor().inverse() * s->T_rig_sensor();
}

std::vector<std::string> Rig::validate() const {
    std::vector<std::string> problems;
    if (!sensor("rs16")) problems.push_back("no pose for sensor 'rs16'");
    for (const auto& i : imus)
        if (!sensor(i.name)) problems.push_back("IMU '" + i.name + "' has no sensor pose");
    for (const auto& s : sensors)
        if (std::abs(s.q_rig_sensor.norm() - 1.0) > 1e-6)
            problems.push_back("sensor '" + s.name + "': quaternion is not unit");
    for (const auto& i : imus) {
        if (!(i.gyro_saturation_radps > 0))
            problems.push_back("IMU '" + i.name + "': gyro_saturation_radps must be > 0");
        if (!(i.rate_hz > 0)) problems.push_back("IMU '" + i.name + "': rate_hz must be > 0");
    }
    for (const auto& i : imus) {
        for (const auto* C : {&i.gyro_correction, &i.accel_correction}) {
            // A scale-and-misalignment correction is near the identity (datasheet scale errors
            // are under 1 %, misalignments under 1 deg); a determinant far from 1 is a typo.
            if (!C->allFinite() || std::abs(C->determinant() - 1.0) > 0.2)
                problems.push_back("IMU '" + i.name +
                                   "': a correction matrix is not finite or its determinant is "
                                   "not within 0.2 of 1");
        }
        if (!i.gyro_bias.radps.allFinite() || !i.gyro_bias.sigma_radps.allFinite() ||
            (i.gyro_bias.sigma_radps.array() < 0.0).any())
            problems.push_back("IMU '" + i.name + "': gyro bias not finite or sigma negative");
    }
    for (const auto* table : {&beam_elevation_deg, &beam_range_offset_m})
        if (!table->empty() && table->size() != kLidarBeams)
            problems.push_back("beam table: " + std::to_string(table->size()) + " entries, the " +
                               lidar_model + " has " + std::to_string(kLidarBeams));
    if ((com_sigma_m.array() < 0.0).any()) problems.push_back("com_sigma_m must be >= 0");
    if (lidar_model != "rs16")
        problems.push_back("lidar model '" + lidar_model + "': this build decodes the rs16 only");
    if ((cage_min_lidar_m.array() >= cage_max_lidar_m.array()).any())
        problems.push_back("cage box: min must be below max on every axis");
    if (!(mass_kg > 0)) problems.push_back("mass_kg must be > 0");
    return problems;
}

Rig default_rig() {
    Rig r;
    r.com_rig_m = Eigen::Vector3d(0.0, 0.0, -0.06);
    SensorPose lidar{"rs16", Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), ""};
    // The authors' lever arm (docs/method.md, SAAVE prototype), with the MTi-30 axes on the rig's.
    SensorPose mti{"mti30",
                   r.com_rig_m + Eigen::Vector3d(-0.022, -0.085, 0.055),
                   Eigen::Quaterniond::Identity(),
                   ""};
    SensorPose vn{"vn100",
                  r.com_rig_m + Eigen::Vector3d(0.040, 0.070, 0.045),
                  Eigen::Quaterniond::Identity(),
                  ""};
    r.sensors = {lidar, mti, vn};
    ImuCalib mti_cal;
    mti_cal.name = "mti30";
    ImuCalib vn_cal;
    vn_cal.name = "vn100";
    vn_cal.gyro_saturation_radps = 34.9;          // 2000 deg/s (vn100.md §2.5: not confirmed)
    vn_cal.accel_saturation_mps2 = 16 * 9.80665;  // 16 g (vn100.md §2.5: not confirmed)
    // Noise densities: typical VN-100 figures, not confirmed from a datasheet
    // (docs/protocols/vn100.md §2.5).
    vn_cal.gyro_noise_density = 6.11e-5;   // 0.0035 deg/s/sqrt(Hz)
    vn_cal.accel_noise_density = 1.37e-3;  // 0.14 mg/sqrt(Hz)
    r.imus = {mti_cal, vn_cal};
    return r;
}

RigIdentity RigIdentity::of(const Rig& rig) {
    RigIdentity id;
    id.name = rig.name;
    for (const SensorPose& s : rig.sensors)
        if (!s.serial.empty()) id.serials.emplace_back(s.name, s.serial);
    return id;
}

bool RigIdentity::admits(const RigIdentity& other) const {
    if (!name.empty() && name != other.name) return false;
    for (const auto& [sensor, serial] : serials)
        for (const auto& [o_sensor, o_serial] : other.serials)
            if (sensor == o_sensor && serial != o_serial) return false;
    return true;
}

std::string RigIdentity::describe() const {
    std::string s = "name '" + name + "'";
    for (const auto& [sensor, serial] : serials) s += ", " + sensor + " " + serial;
    return s;
}

}  // namespace tumble::rigspec
