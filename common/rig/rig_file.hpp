// The rig file: one TOML schema for the rig (docs/rig.md "The rig file"), read by rigd, rigmap,
// rigsaave and written by rigsim with the same code. A rigd.toml's [rig] tables are that file.
//
//   [rig]        name, com_rig_m, com_sigma_m, mass_kg, cage_min_lidar_m, cage_max_lidar_m
//   [rig.rs16]   serial, p_rig_m, q_rig_wxyz, rpm, range_resolution_m, beam_elevation_deg,
//                beam_range_offset_m
//   [rig.mti30]  serial, p_rig_m, q_rig_wxyz, rate_hz, gyro_saturation_radps,
//   [rig.vn100]  accel_saturation_mps2, gyro_noise_density, accel_noise_density, gyro_bias_walk,
//                accel_bias_walk, gyro_correction, accel_correction, gyro_bias_radps,
//                gyro_bias_sigma_radps, gyro_bias_temperature_c
//
// and the SAAVE parameters that follow from the rig, derived in one place.
#pragma once

#include <string>

#include "config/reader.hpp"
#include "rig/rig.hpp"
#include "saave/params.hpp"

namespace tumble::rigspec {

// Reads the rig tables over `rig`: a key present replaces the rig's value, an absent one keeps
// it (so the same call reads a whole rig over the default and a few overrides over a log's
// calibration). A table of a sensor the rig lacks adds it. Problems go to the reader's errors.
void read_rig(config::Reader& r, Rig& rig);

// The rig as the tables above; read_rig of the text over any rig gives back an equal rig.
std::string rig_to_toml(const Rig& rig);

// SAAVE's parameters from the rig's MTi-30 (paper §3.1): per-axis saturation, accelerometer
// range, the lever arm t of Eq. 3 from the poses, the gyro's discrete variance from its noise
// density and rate. What the rig does not give keeps `base`'s value.
saave::PipelineParams saave_params_from_rig(const Rig& rig, saave::PipelineParams base = {});

// The [saave] table (rigd, rigmap and rigsaave read the same keys); `lever_arm_imu_m` there
// replaces the lever arm the rig gives (lever_arm_from_config is then true).
void read_saave(config::Reader& r, saave::PipelineParams& p, bool* lever_arm_from_config = nullptr);

}  // namespace tumble::rigspec
