// The rig's description: centre of mass, every sensor's pose, the IMUs' calibration and the
// cage's bounding box. rigd builds it from its configuration and publishes it
// (rig.calibration_t), rigsim writes it first in its logs, rigmap and rigsaave read it back,
// so a log describes its own rig (docs/design.md, "Self-describing logs").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tumble::rigspec {

// Beams of the lidars the rig file knows (the RS-16: 16 channels).
inline constexpr std::size_t kLidarBeams = 16;

struct SensorPose {
    std::string name;  // "rs16", "mti30", "vn100"
    Eigen::Vector3d p_rig_sensor_m = Eigen::Vector3d::Zero();
    Eigen::Quaterniond q_rig_sensor = Eigen::Quaterniond::Identity();
    std::string serial;  // the unit's serial number; "" = not stated

    Eigen::Isometry3d T_rig_sensor() const;
};

// The last known gyro bias, subtracted after the correction.
struct GyroBias {
    enum class Source : int8_t { kNone = 0, kRigFile = 1, kStillEstimate = 2 };
    Source source = Source::kNone;
    int64_t mono_ns = 0;  // when rigd estimated it (kStillEstimate), rig clock [ns]
    Eigen::Vector3d radps = Eigen::Vector3d::Zero();
    Eigen::Vector3d sigma_radps = Eigen::Vector3d::Zero();            // 1-sigma per axis
    double temperature_c = std::numeric_limits<double>::quiet_NaN();  // NaN: not measured
};

struct ImuCalib {
    std::string name;                       // matches a SensorPose
    double gyro_saturation_radps = 10.5;    // configured saturation point per axis
    double accel_saturation_mps2 = 200.0;   // accelerometer range per axis
    double gyro_noise_density = 5.236e-4;   // rad/s/sqrt(Hz): MTi-30, 0.03 deg/s/sqrt(Hz)
    double accel_noise_density = 5.886e-4;  // m/s^2/sqrt(Hz): MTi-30, 60 ug/sqrt(Hz)
    double gyro_bias_walk = 1.0e-5;         // rad/s^2/sqrt(Hz)
    double accel_bias_walk = 1.0e-4;        // m/s^3/sqrt(Hz)
    double rate_hz = 100.0;                 // output rate
    // Scale factor and misalignment as calibrated: corrected = C * measured, applied after the
    // saturation check (saturation belongs to the raw axes). Identity: not calibrated.
    Eigen::Matrix3d gyro_correction = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d accel_correction = Eigen::Matrix3d::Identity();
    GyroBias gyro_bias;
};

struct Rig {
    std::string name = "tumble-cage";
    Eigen::Vector3d com_rig_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d com_sigma_m = Eigen::Vector3d::Zero();  // 1-sigma per axis; 0: not stated
    double mass_kg = 6.0;
    std::vector<SensorPose> sensors;
    std::vector<ImuCalib> imus;
    double lidar_rpm = 600.0;
    double lidar_range_resolution_m = 0.0;  // 0: from DIFOP (docs/protocols/rs16.md §1.3)
    std::string lidar_model = "rs16";
    // A per-beam calibration over the lidar's own, one entry per channel or none: the
    // vertical angle replaces the DIFOP's, the offset is added to every range of the beam.
    std::vector<double> beam_elevation_deg;
    std::vector<double> beam_range_offset_m;
    Eigen::Vector3d cage_min_lidar_m{-0.5, -0.4, -0.27};
    Eigen::Vector3d cage_max_lidar_m{0.5, 0.4, 0.23};

    const SensorPose* sensor(const std::string& sensor_name) const;
    const ImuCalib* imu(const std::string& imu_name) const;
    // t of paper Eq. 3: centre of mass -> IMU origin, expressed in the IMU frame. Derived from
    // the poses so that it can never disagree with them.
    std::optional<Eigen::Vector3d> lever_arm_imu_m(const std::string& imu_name) const;
    // T_lidar_imu, the extrinsic the mapper uses.
    std::optional<Eigen::Isometry3d> T_lidar_sensor(const std::string& sensor_name) const;
    // Empty when consistent; otherwise one line per problem (missing sensor pose for an IMU,
    // non-unit quaternion, inverted cage box, ...).
    std::vector<std::string> validate() const;
};

// Who a rig is (docs/host.md "Messages that are not the rig's"): its name and the serial
// numbers of its sensors. LCM has no sender address, so a mapper binds to the rig by what its
// calibration says.
struct RigIdentity {
    std::string name;                                          // "" = any name
    std::vector<std::pair<std::string, std::string>> serials;  // (sensor, serial), stated only

    static RigIdentity of(const Rig& rig);
    // Whether `other` can be this rig: the same name (when this one states one) and no sensor
    // whose serial both state and they differ.
    bool admits(const RigIdentity& other) const;
    // "name 'x', rs16 1234, mti30 03680042".
    std::string describe() const;
};

// The default rig, after the paper's (§5, Fig. 7): an RS-16 at the rig origin inside a cage
// of 1.0 x 0.8 x 0.5 m, an MTi-30 whose lever arm from the centre of mass is the authors'
// (-0.022, -0.085, 0.055) m, and a VN-100 on the other side. docs/rig.md lists every value.
Rig default_rig();

}  // namespace tumble::rigspec
