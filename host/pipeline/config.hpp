// rigmap's parameters (plain structs with defaults) and the TOML file that overrides them and
// the rig of the log's calibration message (docs/rigmap.md "Config file"). Parsing is on text:
// the app reads the file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/reader.hpp"
#include "filters/filters.hpp"
#include "map/voxel_map.hpp"
#include "pipeline/imu_buffer.hpp"
#include "pipeline/registration.hpp"
#include "pipeline/scan_assembler.hpp"
#include "rig/rig.hpp"
#include "saave/params.hpp"
#include "time/time_gate.hpp"

namespace tumble::pipeline {

enum class Method : uint8_t { kIcp, kStretch };

struct MapperConfig {
    Method method = Method::kStretch;
    bool saave = true;                  ///< SAAVE-smoothed MTi-30 rates (else bias-corrected gyro)
    std::string imu = "mti30";          ///< the IMU the trajectory rides on: "mti30" or "vn100"
    int32_t imu_baud_bps = 115200;      ///< for the latency floor when t_ns is 0
    std::string channel_prefix;         ///< prepended to every channel name (tests, several rigs)
    filters::PreprocessParams filters;  ///< voxel 0.15 m; cage box replaced by the rig's
    map::VoxelMapParams map;
    double map_keep_radius_m = 150.0;  ///< map cells farther than this from the lidar go
    RegistrationParams reg;
    ImuBufferParams imu_buffer;
    ScanAssemblerParams scans;
    std::size_t min_scan_points = 50;     ///< fewer after the filters: an empty scan (warned)
    double rig_wait_s = 2.0;              ///< no calibration within this much data: the default rig
    double difop_wait_s = 1.5;            ///< MSOP held this long for a DIFOP, then nominal angles
    std::size_t max_pending_scans = 100;  ///< scans waiting for IMU data; beyond: dropped
    /// The rig to take a calibration from ("" = the first one's, docs/host.md): a calibration
    /// of another rig is counted and ignored.
    std::string bind_rig;
    time::TimeGateParams time_gate;  ///< a message far from its stream's time (docs/host.md)
    MapperConfig();
};

/// The config file's rig tables and [saave] (docs/rig.md "The rig file"), applied over the rig
/// of the log's calibration message when it arrives, by the same reader rigd and rigsaave use.
struct RigOverrides {
    std::shared_ptr<const config::Document> doc;
    std::string file;
    bool any() const;  ///< the file has rig tables
    void apply(rigspec::Rig& rig) const;
    void apply_saave(saave::PipelineParams& p) const;
};

/// Parses `text` (the TOML config named `file`) into cfg and rig. Returns the problems, one line
/// each naming file, line and key (unknown keys included); empty on success.
std::vector<std::string> parse_config(std::string_view text,
                                      const std::string& file,
                                      MapperConfig& cfg,
                                      RigOverrides& rig);

const char* method_name(Method m);

}  // namespace tumble::pipeline
