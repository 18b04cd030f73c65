// LCM channel names (docs/lcm.md). Every frame and datagram is carried once, on one channel.
#pragma once

namespace tumble::channels {

inline constexpr const char* kRs16Msop = "RS16_MSOP";      // rig.lidar_packet_t
inline constexpr const char* kRs16Difop = "RS16_DIFOP";    // rig.lidar_packet_t
inline constexpr const char* kImuMti30 = "IMU_MTI30";      // rig.imu_sample_t
inline constexpr const char* kImuVn100 = "IMU_VN100";      // rig.imu_sample_t
inline constexpr const char* kSaaveMti30 = "SAAVE_MTI30";  // rig.saave_state_t (rigd, causal)
inline constexpr const char* kSaaveSmoothed = "SAAVE_MTI30_SMOOTHED";  // rigsaave (RTS)
inline constexpr const char* kSaaveLeverArm = "SAAVE_LEVER_ARM";       // rig.lever_arm_t (rigd)
inline constexpr const char* kHealth = "RIG_HEALTH";                   // rig.health_t, 1 Hz
inline constexpr const char* kClock = "RIG_CLOCK";                     // rig.clock_map_t, 1 Hz
inline constexpr const char* kCalibration = "RIG_CALIBRATION";         // rig.calibration_t, 1 Hz
inline constexpr const char* kPose = "RIG_POSE";                       // rig.pose_t (rigmap live)

}  // namespace tumble::channels
