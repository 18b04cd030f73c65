#include "outputs.hpp"

#include <filesystem>

#include "map/pcd_io.hpp"
#include "util/json_line.hpp"

namespace tumble::rigmap {

std::string tum_line(double t_s, const Eigen::Vector3d& p, const Eigen::Quaterniond& q_in) {
    Eigen::Quaterniond q = q_in;
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one sign for the same rotation
    char b[256];
    std::snprintf(b,
                  sizeof b,
                  "%.9f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n",
                  t_s,
                  p.x(),
                  p.y(),
                  p.z(),
                  q.x(),
                  q.y(),
                  q.z(),
                  q.w());
    return b;
}

Outputs::~Outputs() {
    for (std::FILE* f : {traj_, scans_, twist_})
        if (f) std::fclose(f);
}

bool Outputs::open(const std::string& dir) {
    dir_ = dir;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
        error_ = "cannot create " + dir + ": " + ec.message();
        return false;
    }
    traj_ = std::fopen((dir + "/trajectory.tum").c_str(), "w");
    scans_ = std::fopen((dir + "/scans.tum").c_str(), "w");
    twist_ = std::fopen((dir + "/twist.csv").c_str(), "w");
    if (!traj_ || !scans_ || !twist_) {
        error_ = "cannot write in " + dir;
        return false;
    }
    std::fputs(
        "t_s,scan,v_map_x_mps,v_map_y_mps,v_map_z_mps,omega_lidar_x_radps,omega_lidar_y_radps,"
        "omega_lidar_z_radps",
        twist_);
    for (const char* a : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
        std::fprintf(twist_, ",cov_v_%s_m2ps2", a);
    for (const char* a : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
        std::fprintf(twist_, ",cov_omega_%s_rad2ps2", a);
    std::fputc('\n', twist_);
    return true;
}

void Outputs::scan(const pipeline::ScanReport& r) {
    for (const pipeline::LidarState& s : r.states) {
        std::fputs(tum_line(s.t_s, s.p_map_lidar_m, s.q_map_lidar).c_str(), traj_);
        std::fprintf(twist_,
                     "%.9f,%llu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g",
                     s.t_s,
                     static_cast<unsigned long long>(r.scan),
                     s.v_map_mps.x(),
                     s.v_map_mps.y(),
                     s.v_map_mps.z(),
                     s.omega_lidar_radps.x(),
                     s.omega_lidar_radps.y(),
                     s.omega_lidar_radps.z());
        for (int i = 0; i < 9; ++i) std::fprintf(twist_, ",%.9g", s.cov_v_m2ps2(i / 3, i % 3));
        for (int i = 0; i < 9; ++i)
            std::fprintf(twist_, ",%.9g", s.cov_omega_rad2ps2(i / 3, i % 3));
        std::fputc('\n', twist_);
    }
    if (!r.states.empty()) {
        const pipeline::LidarState& s0 = r.states.front();
        std::fputs(tum_line(s0.t_s, s0.p_map_lidar_m, s0.q_map_lidar).c_str(), scans_);
    }
    JsonLine j;
    j.num("scan", static_cast<uint64_t>(r.scan))
        .num("lidar_scan", static_cast<uint64_t>(r.lidar_scan))
        .num("t_start_s", r.t_start_s)
        .num("t_end_s", r.t_end_s)
        .num("states", static_cast<uint64_t>(r.states.size()))
        .num("imu_samples", static_cast<uint64_t>(r.imu_samples))
        .num("points_raw", static_cast<uint64_t>(r.points_raw))
        .num("points_filtered", static_cast<uint64_t>(r.filter.out))
        .num("points_in_cage", static_cast<uint64_t>(r.filter.in_cage))
        .num("points_non_finite", static_cast<uint64_t>(r.filter.non_finite))
        .num("missing_packets", r.missing_packets)
        .boolean("icp_ran", r.ran_icp)
        .boolean("accepted", r.accepted)
        .str("failure", r.failure)
        .str("stop_reason", r.ran_icp ? icp::to_string(r.icp.reason) : "")
        .num("iterations", static_cast<uint64_t>(r.icp.iterations))
        .boolean("converged", r.icp.converged)
        .num("rms_residual_m", r.icp.rms_residual_m)
        .num("inlier_ratio", r.icp.inlier_ratio)
        .num("trim_ratio", r.icp.trim_ratio)
        .num("min_rank", int64_t{r.icp.min_rank})
        .num("stretch_solves", int64_t{r.stretch_solves})
        .num("stretch_iterations", int64_t{r.stretch_iterations})
        .num("stretch_time_s", r.stretch_time_s)
        .num("stretch_end_error_m", r.max_stretch_end_error_m)
        .boolean("stretch_fallback", r.stretch_fallback)
        .num("map_points", static_cast<uint64_t>(r.map_points))
        .num("time_preprocess_s", r.time_preprocess_s)
        .num("time_imu_s", r.time_imu_s)
        .num("time_register_s", r.time_register_s)
        .num("time_deskew_s", r.time_deskew_s)
        .num("time_match_s", r.icp.time_match_s)
        .num("time_minimise_s", r.icp.time_minimise_s)
        .num("time_place_s", r.icp.time_place_s)
        .num("time_map_s", r.time_map_s)
        .num("time_map_insert_s", r.time_map_insert_s);
    scan_json_.push_back(j.finish());
    std::fflush(traj_);
}

bool Outputs::finish(const pipeline::Mapper& m,
                     const pipeline::Diagnostics& d,
                     const RunInfo& info) {
    for (std::FILE** f : {&traj_, &scans_, &twist_}) {
        if (*f && std::fclose(*f) != 0) error_ = "write error in " + dir_;
        *f = nullptr;
    }
    bool ok = error_.empty();
    if (m.map().size() > 0 && !map::save_map_pcd(dir_ + "/map.pcd", m.map())) {
        error_ = "cannot write " + dir_ + "/map.pcd";
        ok = false;
    }
    const pipeline::MapperTotals& t = m.totals();
    const double data_s = t.last_data_s - t.first_data_s;
    JsonLine tot;
    tot.str("input", info.input)
        .str("registration", info.registration)
        .boolean("saave", info.saave)
        .boolean("ok", info.ok)
        .str("rig", t.rig_source)
        .num("events", t.events)
        .num("msop_packets", t.msop)
        .num("msop_timed_by_recv_ns", t.msop_from_recv)
        .num("difop_packets", t.difop)
        .num("imu_samples", t.imu)
        .num("calibration_messages", t.calibration)
        .num("other_events", t.other)
        .num("missing_packets", t.missing_packets)
        .num("scans_assembled", t.scans_assembled)
        .num("scans_processed", t.scans_processed)
        .num("scans_failed", t.scans_failed)
        .num("scans_dropped", t.scans_dropped)
        .num("icp_iterations", t.icp_iterations)
        .num("stretch_fallbacks", t.stretch_fallbacks)
        .num("saave_saturated_samples", t.saave_saturated)
        .num("saave_estimates", t.saave_estimates)
        .num("map_points", static_cast<uint64_t>(m.map().size()))
        .num("data_s", data_s)
        .num("wall_s", info.wall_s)
        .num("cpu_s", info.cpu_s)
        .num("real_time_factor", info.wall_s > 0.0 ? data_s / info.wall_s : 0.0)
        .num("scans_per_s",
             info.wall_s > 0.0 ? static_cast<double>(t.scans_processed) / info.wall_s : 0.0)
        .num("time_preprocess_s", t.time_preprocess_s)
        .num("time_imu_s", t.time_imu_s)
        .num("time_register_s", t.time_register_s)
        .num("time_map_s", t.time_map_s)
        .num("time_deskew_s", t.time_deskew_s)
        .num("time_match_s", t.time_match_s)
        .num("time_minimise_s", t.time_minimise_s)
        .num("time_place_s", t.time_place_s)
        .num("time_stretch_s", t.time_stretch_s)
        .num("time_map_insert_s", t.time_map_insert_s)
        .num("peak_rss_kb", int64_t{info.peak_rss_kb});
    if (t.static_init) {
        const auto& s = *t.static_init;
        const double bias[3] = {
            s.gyro_bias_radps.x(), s.gyro_bias_radps.y(), s.gyro_bias_radps.z()};
        tot.num("static_begin_s", s.t_begin_s)
            .num("static_end_s", s.t_end_s)
            .boolean("static_found", s.found_static)
            .array("gyro_bias_radps", bias)
            .num("gravity_mps2", s.mean_accel_imu_mps2.norm());
    }
    JsonLine w;
    for (const auto& [kind, n] : d.counts()) w.num(kind, n);
    tot.raw("warnings", w.finish());
    std::string errs = "[";
    for (std::size_t i = 0; i < d.errors().size(); ++i) {
        JsonLine e;
        e.str("message", d.errors()[i]);
        if (i) errs += ", ";
        errs += e.finish();
    }
    for (const auto& lw : info.log_warnings) {
        JsonLine e;
        e.str("log", lw);
        if (errs.size() > 1) errs += ", ";
        errs += e.finish();
    }
    errs += "]";
    tot.raw("errors", errs);
    std::FILE* f = std::fopen((dir_ + "/summary.json").c_str(), "w");
    if (!f) {
        error_ = "cannot write " + dir_ + "/summary.json";
        return false;
    }
    std::fprintf(f, "{\"totals\": %s,\n\"scans\": [\n", tot.finish().c_str());
    for (std::size_t i = 0; i < scan_json_.size(); ++i)
        std::fprintf(f, "%s%s\n", scan_json_[i].c_str(), i + 1 < scan_json_.size() ? "," : "");
    std::fputs("]}\n", f);
    if (std::fclose(f) != 0) {
        error_ = "write error in " + dir_ + "/summary.json";
        ok = false;
    }
    return ok;
}

}  // namespace tumble::rigmap
