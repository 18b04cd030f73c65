// The message types whose schema changed, read in every schema a log may hold (docs/lcm.md
// "Schema versions"). LCM refuses a message whose fingerprint is not the type's, so an old
// log's message decodes as the old copy (rig.*_v1_t) and is upgraded here, in one place: the
// fields schema 1 lacks take the values that mean "not stated".
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "rig/calibration_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rs16/scan.hpp"

namespace tumble::lcmmsg {

inline constexpr int32_t kCalibrationSchema = 2;

// The schema the bytes were (1 or 2), or 0 when they are neither.
int decode_calibration(std::span<const uint8_t> data, rig::calibration_t& out);
int decode_lidar_packet(std::span<const uint8_t> data, rig::lidar_packet_t& out);

// lidar_packet_t.continuity when rigd did not judge the packet (and in schema-1 logs).
inline constexpr int8_t kContinuityNotJudged = -1;

// rigd's verdict carried in the message; nullopt when it gave none (the reader then applies
// rs16::PacketContinuity itself) or the value is out of range.
std::optional<rs16::ContinuityResult> judged_continuity(const rig::lidar_packet_t& m);

}  // namespace tumble::lcmmsg
