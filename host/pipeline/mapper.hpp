// The scan-to-map loop of rigmap (docs/design.md data flow "rigmap offline"; paper §3.2): LCM
// events in, in log order, to registered scans, the map and the continuous trajectory out. The same
// sequence of events gives the same result whether it comes from a log file or live LCM: every
// decision depends on the events' contents and order only, never on wall time
// (docs/rigmap.md "Determinism"). No I/O: the app reads events and writes files.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "filters/filters.hpp"
#include "link/sequence.hpp"
#include "map/voxel_map.hpp"
#include "pipeline/config.hpp"
#include "pipeline/diagnostics.hpp"
#include "pipeline/imu_buffer.hpp"
#include "pipeline/registration.hpp"
#include "pipeline/scan_assembler.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/rig.hpp"
#include "time/time_gate.hpp"

namespace tumble::pipeline {

/// One state of the lidar frame (docs/rigmap.md "trajectory.tum", "twist.csv").
struct LidarState {
    double t_s = 0.0;  ///< CLOCK_MONOTONIC [s]
    Eigen::Quaterniond q_map_lidar = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_map_lidar_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_map_mps = Eigen::Vector3d::Zero();          ///< lidar origin, map frame
    Eigen::Vector3d omega_lidar_radps = Eigen::Vector3d::Zero();  ///< lidar frame
    Eigen::Matrix3d cov_v_m2ps2 = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d cov_omega_rad2ps2 = Eigen::Matrix3d::Zero();
};

/// One scan's report: the registration's own summary (ICP, stretch, acceptance) and the rest.
struct ScanReport : RegistrationSummary {
    uint64_t scan = 0;               ///< index among processed scans, from 0
    uint64_t lidar_scan = 0;         ///< index from the scan assembler (counts dropped scans too)
    double t_start_s = 0.0;          ///< the previous scan's end (the first: its first point)
    double t_end_s = 0.0;            ///< last point
    std::vector<LidarState> states;  ///< every intra-scan state, first = previous last
    std::size_t points_raw = 0;
    filters::PreprocessCounts filter;
    uint32_t missing_packets = 0;
    std::size_t map_points = 0;
    std::size_t imu_samples = 0;
    // Thread CPU time per stage [s] (docs/rigmap.md "summary.json"). register includes
    // deskew and icp.time_{match,minimise,place}_s; map includes map_insert (the new points,
    // their normals and far-cell removal) and the output states.
    double time_preprocess_s = 0.0, time_imu_s = 0.0, time_register_s = 0.0, time_map_s = 0.0;
    double time_map_insert_s = 0.0;
};

struct MapperTotals {
    uint64_t events = 0, msop = 0, difop = 0, imu = 0, calibration = 0, other = 0;
    uint64_t scans_assembled = 0, scans_processed = 0, scans_failed = 0, scans_dropped = 0;
    uint64_t icp_iterations = 0;
    uint64_t stretch_fallbacks = 0;                ///< scans with ScanReport::stretch_fallback
    double first_data_s = 0.0, last_data_s = 0.0;  ///< data span (lidar and IMU times)
    double time_register_s = 0.0, time_preprocess_s = 0.0, time_map_s = 0.0, time_imu_s = 0.0;
    double time_deskew_s = 0.0, time_match_s = 0.0, time_minimise_s = 0.0, time_place_s = 0.0;
    double time_stretch_s = 0.0, time_map_insert_s = 0.0;
    bool rig_from_message = false;
    int calibration_schema = 0;  ///< of the calibration message taken (0: none taken)
    std::string rig_source;      ///< "calibration message", "default", "+ config"
    std::optional<StaticInit> static_init;
    uint64_t saave_saturated = 0, saave_estimates = 0;
    uint64_t missing_packets = 0;
    uint64_t msop_from_recv = 0;  ///< packets timed by recv_ns (no t_ns)
    // Messages that are not the rig's (docs/host.md): calibrations of another rig, and
    // messages whose time is far from their stream's (time::TimeGate).
    uint64_t calibration_foreign = 0;
    std::string rig_identity;       ///< of the calibration taken (RigIdentity::describe)
    uint64_t far_time_dropped = 0;  ///< spikes and unconfirmed far times, all streams
    uint64_t far_time_steps = 0;    ///< far times confirmed as a step of the stream
    uint64_t imu_damaged = 0;       ///< IMU messages their raw frame does not bear out (dropped)
    uint64_t imu_unchecked = 0;     ///< IMU messages without a raw frame to check
};

/// What rigmap saw of the link on one channel (rigd's sequence numbers, link::SequenceTracker).
struct LinkStream {
    std::string channel;
    link::SequenceTracker seq;
};

class Mapper {
  public:
    using ScanCallback = std::function<void(const ScanReport&)>;
    Mapper(const MapperConfig& cfg, const RigOverrides& rig_overrides, Diagnostics& diag);
    ~Mapper();

    /// One LCM event (log or live). `event_num` and `log_time_us` only name it in warnings.
    void on_event(std::string_view channel,
                  std::span<const uint8_t> data,
                  int64_t event_num,
                  int64_t log_time_us);
    /// End of input: the waiting scans are processed with the data there is. Returns false
    /// (with errors in Diagnostics) when nothing could be mapped (no lidar, no IMU).
    bool finish();

    void set_scan_callback(ScanCallback cb) { on_scan_ = std::move(cb); }
    const map::VoxelMap& map() const { return map_; }
    const MapperTotals& totals() const { return totals_; }
    const rigspec::Rig& rig() const { return rig_; }
    const MapperConfig& config() const { return cfg_; }
    /// The link per channel read: lidar MSOP, DIFOP, the IMU mapped.
    const std::vector<LinkStream>& links() const { return links_; }
    /// Why the result is degraded (lost messages, lost lidar packets, far times dropped); empty
    /// when it is whole. Valid after finish().
    std::vector<std::string> degraded_reasons() const;

  private:
    struct HeldImu {
        RawImu s;
        std::string at;
    };
    struct HeldMsop {
        rig::lidar_packet_t m;
        int64_t event;
        std::string at;
    };
    // A stream behind its time gate, with the messages the gate holds.
    template <class Held>
    struct GatedStream {
        time::TimeGate gate;
        std::vector<Held> held;
        std::string name;  // in warnings: "IMU", "MSOP"
    };
    struct PendingMsop {
        std::vector<uint8_t> data;
        int64_t t_ns, recv_ns, event;
        std::optional<rs16::ContinuityResult> judged;
    };
    std::string where(std::string_view channel, int64_t event, double t_s) const;
    void on_calibration(std::span<const uint8_t> data, const std::string& at);
    void on_difop(std::span<const uint8_t> data, const std::string& at);
    void on_msop(std::span<const uint8_t> data, int64_t event, const std::string& at);
    void accept_msop(rig::lidar_packet_t& m, int64_t event, const std::string& at);
    void feed_msop(const MsopIn& in, int64_t event);
    void on_imu(std::span<const uint8_t> data, int64_t event, const std::string& at);
    void accept_imu(const RawImu& s, const std::string& here);
    bool bound_to(const rigspec::Rig& r, const std::string& at);
    void see_seq(LinkStream& l, int64_t seq, double t_s, const std::string& at);
    template <class Held, class Use>
    void through_gate(GatedStream<Held>& g, double t_s, Held now, Use use);
    template <class Held>
    void end_gate(GatedStream<Held>& g);
    void flush_msop();
    void see_time(double t_s);
    void settle_rig(bool final_call);
    void configure_from_rig();
    void pump(bool final_call);
    bool initial_state(const RawScan& scan, imu::NavState& x);
    void process(RawScan& scan);
    void to_lidar_states(const RegistrationOutput& out,
                         std::span<const imu::ImuSample> samples,
                         std::vector<LidarState>& states) const;

    MapperConfig cfg_;
    RigOverrides overrides_;
    Diagnostics& diag_;
    ScanCallback on_scan_;
    std::string ch_msop_, ch_difop_, ch_imu_, ch_calib_;

    rigspec::Rig rig_;
    bool rig_ready_ = false;
    Eigen::Isometry3d T_imu_lidar_ = Eigen::Isometry3d::Identity();
    ScanAssembler assembler_;
    std::vector<PendingMsop> msop_wait_;  // held until the first DIFOP
    bool msop_flushed_ = false;
    double first_msop_s_ = 0.0;
    ImuBuffer imu_;
    std::deque<RawScan> pending_;
    RawScan done_;
    std::unique_ptr<Registration> reg_;
    map::VoxelMap map_;
    std::optional<imu::NavState> prev_end_;
    bool have_time_ = false;

    // The link and the stream times (docs/host.md): per channel, and messages held by a gate.
    std::vector<LinkStream> links_;
    std::optional<rigspec::RigIdentity> bound_;
    GatedStream<HeldImu> imu_gate_;
    GatedStream<HeldMsop> msop_gate_;
    uint32_t msop_link_lost_ = 0;  // MSOP the link lost, not yet given to a scan

    // Per-scan working memory, reused.
    filters::Scan work_, filtered_;
    filters::VoxelScratch voxel_scratch_;
    std::vector<imu::ImuSample> samples_;
    RegistrationOutput reg_out_;
    ScanReport report_;
    MapperTotals totals_;
};

}  // namespace tumble::pipeline
