#include "pipeline/config.hpp"

#include <cmath>

#include "config/reader.hpp"
#include "rig/rig_file.hpp"

namespace tumble::pipeline {

MapperConfig::MapperConfig() {
    // The voxel grid keeps a measured point with its own time: the deskew needs real times.
    filters.voxel.rule = filters::VoxelRule::kNearestToCentroid;
    filters.voxel.leaf_m = 0.15;  // paper §5.2
    map.normal_knn = 20;          // paper §5.2
}

const char* method_name(Method m) { return m == Method::kIcp ? "icp" : "stretch"; }

bool RigOverrides::any() const {
    if (!doc) return false;
    for (const auto& [key, value] : doc->values)
        if (key.rfind("rig.", 0) == 0) return true;
    return false;
}

void RigOverrides::apply(rigspec::Rig& rig) const {
    if (!doc) return;
    config::Reader r(*doc, file);  // its problems were reported when the file was parsed
    rigspec::read_rig(r, rig);
}

void RigOverrides::apply_saave(saave::PipelineParams& p) const {
    if (!doc) return;
    config::Reader r(*doc, file);
    rigspec::read_saave(r, p);
}

namespace {

void read_mapper(config::Reader& r, MapperConfig& c) {
    std::string s;
    if (r.get_one_of("mapper.registration", s, {"icp", "stretch"}))
        c.method = s == "icp" ? Method::kIcp : Method::kStretch;
    r.get("mapper.saave", c.saave);
    r.get_one_of("mapper.imu", c.imu, {"mti30", "vn100"});
    r.get("mapper.imu_baud_bps", c.imu_baud_bps, 9600, 4000000);
    r.get("mapper.rig_wait_s", c.rig_wait_s, 0.0, 60.0);
    r.get("mapper.rig", c.bind_rig);
    r.get("mapper.far_time_s", c.time_gate.max_forward_s, 0.01, 3600.0);
    r.get("filters.voxel_leaf_m", c.filters.voxel.leaf_m, 0.01, 5.0);
    r.get("filters.min_range_m", c.filters.min_range_m, 0.0, 100.0);
    r.get("filters.max_range_m", c.filters.max_range_m, 1.0, 300.0);
    r.get("filters.remove_cage", c.filters.remove_cage);
    r.get("map.voxel_size_m", c.map.voxel_size_m, 0.05, 10.0);
    r.get("map.normal_max_radius_m", c.map.normal_max_radius_m, 0.05, 10.0);
    r.get("map.keep_radius_m", c.map_keep_radius_m, 1.0, 10000.0);
    int64_t n = 0;
    if (r.get("mapper.min_scan_points", n, 0, 1000000))
        c.min_scan_points = static_cast<std::size_t>(n);
    if (r.get("map.normal_knn", n, 3, 100)) c.map.normal_knn = static_cast<std::size_t>(n);
    if (r.get("map.max_points_per_voxel", n, 1, 1000))
        c.map.max_points_per_voxel = static_cast<std::size_t>(n);
    if (r.get("icp.max_iterations", n, 1, 1000))
        c.reg.icp.checks.max_iterations = static_cast<std::size_t>(n);
    r.get("icp.max_dist_m", c.reg.icp.matcher.max_dist_m, 0.01, 10.0);
    r.get("icp.trim_min_ratio", c.reg.icp.trim.min_ratio, 0.05, 1.0);
    r.get("icp.trim_max_ratio", c.reg.icp.trim.max_ratio, 0.05, 1.0);
    r.get(
        "stretch.velocity_prior_sigma_mps", c.reg.stretcher.velocity_prior_sigma_mps, 1e-6, 100.0);
    r.get("mapper.velocity_feedback_gain", c.reg.velocity_feedback_gain, 0.0, 4.0);
    r.get("stretch.stretch_sigma", c.reg.stretcher.stretch_sigma, 1e-9, 1.0);
    r.get("stretch.max_iterations", c.reg.stretcher.max_iterations, 1, 100);
    r.get("static.max_gyro_radps", c.imu_buffer.stat.max_gyro_radps, 0.0, 10.0);
    r.get("static.max_accel_dev_mps2", c.imu_buffer.stat.max_accel_dev_mps2, 0.0, 10.0);
    r.get("static.min_duration_s", c.imu_buffer.stat.min_duration_s, 0.0, 60.0);
    r.get("static.max_duration_s", c.imu_buffer.stat.max_duration_s, 0.01, 600.0);
    r.get("saave.lead_s", c.imu_buffer.saave_lead_s, 0.0, 10.0);
    r.get("saave.lag_s", c.imu_buffer.saave_lag_s, 0.0, 10.0);
}

}  // namespace

std::vector<std::string> parse_config(std::string_view text,
                                      const std::string& file,
                                      MapperConfig& cfg,
                                      RigOverrides& rig) {
    auto doc = std::make_shared<config::Document>();
    if (const auto err = config::parse(text, *doc)) {
        return {file + ":" + std::to_string(err->line) + ": " + err->message};
    }
    config::Reader r(*doc, file);
    read_mapper(r, cfg);
    // The rig tables and [saave] are checked here over the default rig; they are applied over
    // the log's rig when its calibration arrives.
    rigspec::Rig probe = rigspec::default_rig();
    rigspec::read_rig(r, probe);
    rigspec::read_saave(r, cfg.imu_buffer.saave_params);
    r.check_unknown();
    rig.doc = std::move(doc);
    rig.file = file;
    return r.errors();
}

}  // namespace tumble::pipeline
