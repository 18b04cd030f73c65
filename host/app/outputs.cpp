#include "outputs.hpp"

#include <filesystem>
#include <utility>

#include "map/pcd_io.hpp"
#include "util/json.hpp"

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
    Json j;
    j["scan"] = static_cast<uint64_t>(r.scan);
    j["lidar_scan"] = static_cast<uint64_t>(r.lidar_scan);
    j["t_start_s"] = r.t_start_s;
    j["t_end_s"] = r.t_end_s;
    j["states"] = static_cast<uint64_t>(r.states.size());
    j["imu_samples"] = static_cast<uint64_t>(r.imu_samples);
    j["points_raw"] = static_cast<uint64_t>(r.points_raw);
    j["points_filtered"] = static_cast<uint64_t>(r.filter.out);
    j["points_in_cage"] = static_cast<uint64_t>(r.filter.in_cage);
    j["points_non_finite"] = static_cast<uint64_t>(r.filter.non_finite);
    j["missing_packets"] = r.missing_packets;
    j["icp_ran"] = r.ran_icp;
    j["accepted"] = r.accepted;
    j["failure"] = r.failure;
    j["stop_reason"] = r.ran_icp ? icp::to_string(r.icp.reason) : "";
    j["iterations"] = static_cast<uint64_t>(r.icp.iterations);
    j["converged"] = r.icp.converged;
    j["rms_residual_m"] = r.icp.rms_residual_m;
    j["inlier_ratio"] = r.icp.inlier_ratio;
    j["trim_ratio"] = r.icp.trim_ratio;
    j["min_rank"] = int64_t{r.icp.min_rank};
    j["stretch_solves"] = int64_t{r.stretch_solves};
    j["stretch_iterations"] = int64_t{r.stretch_iterations};
    j["stretch_time_s"] = r.stretch_time_s;
    j["stretch_end_error_m"] = r.max_stretch_end_error_m;
    j["stretch_fallback"] = r.stretch_fallback;
    j["map_points"] = static_cast<uint64_t>(r.map_points);
    j["time_preprocess_s"] = r.time_preprocess_s;
    j["time_imu_s"] = r.time_imu_s;
    j["time_register_s"] = r.time_register_s;
    j["time_deskew_s"] = r.time_deskew_s;
    j["time_match_s"] = r.icp.time_match_s;
    j["time_minimise_s"] = r.icp.time_minimise_s;
    j["time_place_s"] = r.icp.time_place_s;
    j["time_map_s"] = r.time_map_s;
    j["time_map_insert_s"] = r.time_map_insert_s;
    scan_json_.push_back(std::move(j));
    std::fflush(traj_);
}

namespace {

// What the flat keys of summary.json's "totals" are computed from.
struct TotalsSource {
    const pipeline::MapperTotals& t;
    const RunInfo& info;
    uint64_t map_points;
    double data_s;
    std::vector<std::string> degraded;
};
using Src = const TotalsSource&;

double per_wall_s(Src s, double amount) {
    return s.info.wall_s > 0.0 ? amount / s.info.wall_s : 0.0;
}

// The flat keys of "totals" (docs/rigmap.md "Outputs"), in their order (ordered_json keeps it).
constexpr std::pair<const char*, Json (*)(Src)> kTotals[] = {
    {"input", [](Src s) -> Json { return s.info.input; }},
    {"registration", [](Src s) -> Json { return s.info.registration; }},
    {"saave", [](Src s) -> Json { return s.info.saave; }},
    {"ok", [](Src s) -> Json { return s.info.ok; }},
    {"degraded", [](Src s) -> Json { return !s.degraded.empty(); }},
    {"degraded_reasons", [](Src s) -> Json { return s.degraded; }},
    {"rig", [](Src s) -> Json { return s.t.rig_source; }},
    {"calibration_schema", [](Src s) -> Json { return s.t.calibration_schema; }},
    {"events", [](Src s) -> Json { return s.t.events; }},
    {"msop_packets", [](Src s) -> Json { return s.t.msop; }},
    {"msop_timed_by_recv_ns", [](Src s) -> Json { return s.t.msop_from_recv; }},
    {"difop_packets", [](Src s) -> Json { return s.t.difop; }},
    {"imu_samples", [](Src s) -> Json { return s.t.imu; }},
    {"calibration_messages", [](Src s) -> Json { return s.t.calibration; }},
    {"other_events", [](Src s) -> Json { return s.t.other; }},
    {"rig_identity", [](Src s) -> Json { return s.t.rig_identity; }},
    {"calibration_foreign", [](Src s) -> Json { return s.t.calibration_foreign; }},
    {"far_time_dropped", [](Src s) -> Json { return s.t.far_time_dropped; }},
    {"far_time_steps", [](Src s) -> Json { return s.t.far_time_steps; }},
    {"imu_damaged", [](Src s) -> Json { return s.t.imu_damaged; }},
    {"imu_unchecked", [](Src s) -> Json { return s.t.imu_unchecked; }},
    {"missing_packets", [](Src s) -> Json { return s.t.missing_packets; }},
    {"scans_assembled", [](Src s) -> Json { return s.t.scans_assembled; }},
    {"scans_processed", [](Src s) -> Json { return s.t.scans_processed; }},
    {"scans_failed", [](Src s) -> Json { return s.t.scans_failed; }},
    {"scans_dropped", [](Src s) -> Json { return s.t.scans_dropped; }},
    {"icp_iterations", [](Src s) -> Json { return s.t.icp_iterations; }},
    {"stretch_fallbacks", [](Src s) -> Json { return s.t.stretch_fallbacks; }},
    {"saave_saturated_samples", [](Src s) -> Json { return s.t.saave_saturated; }},
    {"saave_estimates", [](Src s) -> Json { return s.t.saave_estimates; }},
    {"map_points", [](Src s) -> Json { return s.map_points; }},
    {"data_s", [](Src s) -> Json { return s.data_s; }},
    {"wall_s", [](Src s) -> Json { return s.info.wall_s; }},
    {"cpu_s", [](Src s) -> Json { return s.info.cpu_s; }},
    {"real_time_factor", [](Src s) -> Json { return per_wall_s(s, s.data_s); }},
    {"scans_per_s",
     [](Src s) -> Json { return per_wall_s(s, static_cast<double>(s.t.scans_processed)); }},
    {"time_preprocess_s", [](Src s) -> Json { return s.t.time_preprocess_s; }},
    {"time_imu_s", [](Src s) -> Json { return s.t.time_imu_s; }},
    {"time_register_s", [](Src s) -> Json { return s.t.time_register_s; }},
    {"time_map_s", [](Src s) -> Json { return s.t.time_map_s; }},
    {"time_deskew_s", [](Src s) -> Json { return s.t.time_deskew_s; }},
    {"time_match_s", [](Src s) -> Json { return s.t.time_match_s; }},
    {"time_minimise_s", [](Src s) -> Json { return s.t.time_minimise_s; }},
    {"time_place_s", [](Src s) -> Json { return s.t.time_place_s; }},
    {"time_stretch_s", [](Src s) -> Json { return s.t.time_stretch_s; }},
    {"time_map_insert_s", [](Src s) -> Json { return s.t.time_map_insert_s; }},
    {"peak_rss_kb", [](Src s) -> Json { return int64_t{s.info.peak_rss_kb}; }},
};

void put_static_init(const pipeline::MapperTotals& t, Json& tot) {
    if (!t.static_init) return;
    const auto& s = *t.static_init;
    tot["static_begin_s"] = s.t_begin_s;
    tot["static_end_s"] = s.t_end_s;
    tot["static_found"] = s.found_static;
    tot["gyro_bias_radps"] = {s.gyro_bias_radps.x(), s.gyro_bias_radps.y(), s.gyro_bias_radps.z()};
    tot["gravity_mps2"] = s.mean_accel_imu_mps2.norm();
}

// What the link lost per channel, from rigd's sequence numbers (docs/host.md "Loss").
void put_link(const pipeline::Mapper& m, Json& tot) {
    Json& link = tot["link"] = Json::object();
    uint64_t missing = 0, expected = 0;
    for (const pipeline::LinkStream& l : m.links()) {
        Json gaps = Json::array();
        for (const auto& g : l.seq.gaps())
            gaps.push_back(
                Json{{"t_s", g.t_s}, {"after_seq", g.after_seq}, {"missing", g.missing}});
        link[l.channel] = Json{{"received", l.seq.received()},
                               {"missing", l.seq.missing()},
                               {"missing_share", l.seq.missing_share()},
                               {"gaps", l.seq.gap_count()},
                               {"duplicates", l.seq.duplicates()},
                               {"damaged_seq", l.seq.damaged()},
                               {"late", l.seq.late()},
                               {"restarts", l.seq.restarts()},
                               {"first_gaps", std::move(gaps)}};
        missing += l.seq.missing();
        expected += l.seq.received() - l.seq.duplicates() + l.seq.missing();
    }
    tot["link_missing_share"] =
        expected > 0 ? static_cast<double>(missing) / static_cast<double>(expected) : 0.0;
}

void put_diagnostics(const pipeline::Diagnostics& d, const RunInfo& info, Json& tot) {
    Json& warnings = tot["warnings"] = Json::object();
    for (const auto& [kind, n] : d.counts()) warnings[kind] = n;
    Json& errors = tot["errors"] = Json::array();
    for (const std::string& e : d.errors()) errors.push_back(Json{{"message", e}});
    for (const std::string& lw : info.log_warnings) errors.push_back(Json{{"log", lw}});
}

// summary.json's "totals": the flat keys, then the static initialisation and the diagnostics.
Json totals_json(const pipeline::Mapper& m, const pipeline::Diagnostics& d, const RunInfo& info) {
    const pipeline::MapperTotals& t = m.totals();
    const TotalsSource src{t,
                           info,
                           static_cast<uint64_t>(m.map().size()),
                           t.last_data_s - t.first_data_s,
                           m.degraded_reasons()};
    Json tot;
    for (const auto& [key, value] : kTotals) tot[key] = value(src);
    put_link(m, tot);
    put_static_init(t, tot);
    put_diagnostics(d, info, tot);
    return tot;
}

}  // namespace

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
    std::FILE* f = std::fopen((dir_ + "/summary.json").c_str(), "w");
    if (!f) {
        error_ = "cannot write " + dir_ + "/summary.json";
        return false;
    }
    Json doc;
    doc["totals"] = totals_json(m, d, info);
    doc["scans"] = std::move(scan_json_);
    scan_json_ = Json::array();
    std::fputs(json_pretty(doc).c_str(), f);
    if (std::fclose(f) != 0) {
        error_ = "write error in " + dir_ + "/summary.json";
        ok = false;
    }
    return ok;
}

}  // namespace tumble::rigmap
