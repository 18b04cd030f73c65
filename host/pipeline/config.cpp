#include "pipeline/config.hpp"

#include <cmath>

#include "config/toml_lite.hpp"

namespace tumble::pipeline {

MapperConfig::MapperConfig() {
    // The voxel grid keeps a measured point with its own time: the deskew needs real times.
    filters.voxel.rule = filters::VoxelRule::kNearestToCentroid;
    filters.voxel.leaf_m = 0.15;  // paper §5.2
    map.normal_knn = 20;          // paper §5.2
}

const char* method_name(Method m) { return m == Method::kIcp ? "icp" : "stretch"; }

bool RigOverrides::any() const {
    return cage_min_lidar_m || cage_max_lidar_m || lidar_rpm || lidar_range_resolution_m ||
           !sensors.empty() || !gyro_saturation_radps.empty() || !noise_density.empty();
}

void RigOverrides::apply(rigspec::Rig& rig) const {
    if (cage_min_lidar_m) rig.cage_min_lidar_m = *cage_min_lidar_m;
    if (cage_max_lidar_m) rig.cage_max_lidar_m = *cage_max_lidar_m;
    if (lidar_rpm) rig.lidar_rpm = *lidar_rpm;
    if (lidar_range_resolution_m) rig.lidar_range_resolution_m = *lidar_range_resolution_m;
    for (const auto& [name, pose] : sensors) {
        rigspec::SensorPose* s = nullptr;
        for (auto& x : rig.sensors)
            if (x.name == name) s = &x;
        if (!s) {
            rig.sensors.push_back({name, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()});
            s = &rig.sensors.back();
        }
        if (pose.p_rig_sensor_m) s->p_rig_sensor_m = *pose.p_rig_sensor_m;
        if (pose.q_rig_sensor) s->q_rig_sensor = *pose.q_rig_sensor;
    }
    const auto imu = [&](const std::string& name) -> rigspec::ImuCalib& {
        for (auto& x : rig.imus)
            if (x.name == name) return x;
        rig.imus.push_back({});
        rig.imus.back().name = name;
        return rig.imus.back();
    };
    for (const auto& [name, v] : gyro_saturation_radps) imu(name).gyro_saturation_radps = v;
    for (const auto& [name, v] : noise_density) {
        imu(name).gyro_noise_density = v[0];
        imu(name).accel_noise_density = v[1];
    }
}

namespace {

void read_rig(config::Reader& r, RigOverrides& rig) {
    double v3[3];
    if (r.get_vec("rig.cage_min_lidar_m", v3, 3))
        rig.cage_min_lidar_m = Eigen::Vector3d(v3[0], v3[1], v3[2]);
    if (r.get_vec("rig.cage_max_lidar_m", v3, 3))
        rig.cage_max_lidar_m = Eigen::Vector3d(v3[0], v3[1], v3[2]);
    double d = 0.0;
    if (r.get("rig.lidar_rpm", d, 300.0, 1200.0)) rig.lidar_rpm = d;
    if (r.get("rig.lidar_range_resolution_m", d, 0.0, 0.01)) rig.lidar_range_resolution_m = d;
    for (const char* name : {"rs16", "mti30", "vn100"}) {
        const std::string base = std::string("rig.") + name;
        RigOverrides::Pose pose;
        if (r.get_vec(base + ".p_rig_sensor_m", v3, 3))
            pose.p_rig_sensor_m = Eigen::Vector3d(v3[0], v3[1], v3[2]);
        double q[4];
        if (r.get_vec(base + ".q_rig_sensor_wxyz", q, 4)) {
            const Eigen::Quaterniond qq(q[0], q[1], q[2], q[3]);
            if (std::fabs(qq.norm() - 1.0) > 1e-6)
                r.error(base + ".q_rig_sensor_wxyz", "not a unit quaternion");
            pose.q_rig_sensor = qq.normalized();
        }
        if (pose.p_rig_sensor_m || pose.q_rig_sensor) rig.sensors[name] = pose;
        if (r.get(base + ".gyro_saturation_radps", d, 0.1, 100.0))
            rig.gyro_saturation_radps[name] = d;
        double nd[2];
        if (r.get_vec(base + ".noise_density", nd, 2)) rig.noise_density[name] = {nd[0], nd[1]};
    }
}

void read_mapper(config::Reader& r, MapperConfig& c) {
    std::string s;
    if (r.get_one_of("mapper.registration", s, {"icp", "stretch"}))
        c.method = s == "icp" ? Method::kIcp : Method::kStretch;
    r.get("mapper.saave", c.saave);
    r.get_one_of("mapper.imu", c.imu, {"mti30", "vn100"});
    r.get("mapper.imu_baud_bps", c.imu_baud_bps, 9600, 4000000);
    r.get("mapper.rig_wait_s", c.rig_wait_s, 0.0, 60.0);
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
    // Used by both registrations; the [stretch] key is its first name, still read.
    r.get("stretch.velocity_feedback_gain", c.reg.velocity_feedback_gain, 0.0, 4.0);
    r.get("mapper.velocity_feedback_gain", c.reg.velocity_feedback_gain, 0.0, 4.0);
    r.get("stretch.stretch_sigma", c.reg.stretcher.stretch_sigma, 1e-9, 1.0);
    r.get("stretch.max_iterations", c.reg.stretcher.max_iterations, 1, 100);
    r.get("static.max_gyro_radps", c.imu_buffer.stat.max_gyro_radps, 0.0, 10.0);
    r.get("static.max_accel_dev_mps2", c.imu_buffer.stat.max_accel_dev_mps2, 0.0, 10.0);
    r.get("static.min_duration_s", c.imu_buffer.stat.min_duration_s, 0.0, 60.0);
    r.get("static.max_duration_s", c.imu_buffer.stat.max_duration_s, 0.01, 600.0);
    r.get("saave.lead_s", c.imu_buffer.saave_lead_s, 0.0, 10.0);
    r.get("saave.lag_s", c.imu_buffer.saave_lag_s, 0.0, 10.0);
    r.get("saave.jerk_psd_rad2ps5", c.imu_buffer.saave_params.smoother.jerk_psd_rad2ps5, 1.0, 1e12);
    r.get("saave.estimate_var_rad2ps2",
          c.imu_buffer.saave_params.smoother.estimate_var_rad2ps2,
          1e-6,
          1e6);
}

}  // namespace

std::vector<std::string> parse_config(std::string_view text,
                                      const std::string& file,
                                      MapperConfig& cfg,
                                      RigOverrides& rig) {
    config::Document doc;
    if (const auto err = config::parse(text, doc)) {
        return {file + ":" + std::to_string(err->line) + ": " + err->message};
    }
    config::Reader r(doc, file);
    read_mapper(r, cfg);
    read_rig(r, rig);
    r.check_unknown();
    return r.errors();
}

}  // namespace tumble::pipeline
