// MSOP to points: per-point laser, ring, interpolated azimuth, time offset, range and XYZ in
// the lidar frame (docs/protocols/rs16.md §1.3, §1.5, §2.2). No allocation: fixed arrays of 384
// points.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "rs16/angles.hpp"
#include "rs16/constants.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"

namespace tumble::rs16 {

enum class RangeResolution : uint8_t { kAuto, k5mm, k10mm };

// User-facing decode parameters; a DIFOP fills what kAuto leaves open.
struct DecodeParams {
    double min_range_m = 0.4;  // §1.3: ROS limits; raw 0 (no return) always falls below
    double max_range_m = 200.0;
    RangeResolution resolution = RangeResolution::kAuto;  // kAuto: DIFOP TOP_FRM rule, else 5 mm
    std::optional<ReturnMode> return_mode;  // override; default DIFOP byte 300, else strongest
};

// Everything the conversion needs, resolved once per DIFOP (not per packet).
struct SensorModel {
    VerticalAngles angles = nominal_vertical_angles();
    double range_resolution_m = 0.005;
    ReturnMode mode = ReturnMode::kStrongest;
    double rpm = 600.0;
    uint16_t fov_start_cdeg = 0;
    uint16_t fov_end_cdeg = 36000;
    double min_range_m = 0.4;
    double max_range_m = 200.0;
    // A per-beam range calibration added to every range of the laser id (the rig file's
    // beam_range_offset_m); zero: none.
    std::array<double, kLasers> range_offset_m{};
};

// Without a DIFOP: nominal angles, 5 mm unless overridden, strongest unless overridden.
SensorModel make_sensor_model(const DecodeParams& p, const Difop* difop = nullptr);

// §2.2 BLOCK_AZ_DURATION = round(36000 * rps * 55.5 µs), in 0.01° (20 at 600 rpm).
int block_az_duration_cdeg(double rpm);
// §2.2 blind zone width in 0.01°: (start - end) mod 36000; 0 for a full circle.
int fov_blind_range_cdeg(uint16_t fov_start_cdeg, uint16_t fov_end_cdeg);

struct Point {
    double x_m = 0, y_m = 0, z_m = 0;  // lidar frame, §1.5 (clockwise seen from above)
    double range_m = 0;
    double azimuth_deg = 0;      // interpolated, [0, 360)
    int64_t time_offset_ns = 0;  // from the header time (first firing)
    uint8_t laser = 0;           // record % 16
    uint8_t ring = 0;            // 0 = lowest beam
    uint8_t intensity = 0;
    uint8_t return_index = 0;  // 0 in single mode; dual: 0 first, 1 second return
    bool valid = false;        // inside [min_range_m, max_range_m]
};

struct MsopPoints {
    std::optional<int64_t> header_utc_ns;  // nullopt when the YMD fields are out of range
    double temperature_c = 0;
    ReturnMode mode = ReturnMode::kStrongest;
    std::array<Point, kPointsPerPacket> points{};  // index = block * 32 + record
    uint16_t n_valid = 0;
    uint8_t blind_blocks = 0;  // blocks whose Δ > 1° took the blind-zone rule
};

void convert_msop(const MsopRaw& raw, const SensorModel& model, MsopPoints& out);

// §2.2 offset of record `rec` in its block, single return: 0..42.0 µs, then +55.5 µs.
int64_t firing_offset_ns(size_t rec);

}  // namespace tumble::rs16
