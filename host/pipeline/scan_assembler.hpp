// Scan assembly from raw RS-16 MSOP datagrams (docs/protocols/rs16.md §2.2 "Frame split"), every
// point with its own time on the system clock (docs/rigmap.md "Scan times"):
//   t_point = base + firing offset,  base = lidar_packet_t.t_ns when set (rigd's passive sync
//   filter, latency floor removed), else recv_ns - packet duration (1.332 ms single return,
//   0.666 ms dual: an MSOP datagram leaves the sensor one packet after its first firing).
// No I/O. The scan buffers are reused between scans.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"
#include "rs16/scan.hpp"

namespace tumble::pipeline {

struct TimedPoint {
    Eigen::Vector3d p_lidar_m = Eigen::Vector3d::Zero();
    int64_t t_ns = 0;  ///< CLOCK_MONOTONIC [ns]
    float intensity = 0.0F;
};

struct RawScan {
    uint64_t index = 0;      ///< 0 = the first complete scan
    int64_t t_first_ns = 0;  ///< earliest point time [ns]
    int64_t t_last_ns = 0;   ///< latest point time [ns]
    uint32_t packets = 0;
    uint32_t missing_packets = 0;  ///< gaps inside the scan (ScanSplitter) and link losses
    std::vector<TimedPoint> points;
};

struct PacketTime {
    int64_t base_ns = 0;     ///< system-clock time of the packet's first firing [ns]
    bool from_sync = false;  ///< true: lidar_packet_t.t_ns; false: recv_ns - duration
};

/// The rule above for one datagram.
PacketTime packet_base_time(int64_t t_ns, int64_t recv_ns, rs16::ReturnMode mode);

struct ScanAssemblerParams {
    rs16::DecodeParams decode;
    /// A scan spanning more than this is closed (stalled motor, clock step) [s].
    double max_scan_duration_s = 0.25;
    /// A packet whose base time precedes the previous one by more than this is refused [ns].
    int64_t backwards_tolerance_ns = 1'000'000;
};

/// One MSOP datagram as the log carries it (the fields of rig.lidar_packet_t used here).
struct MsopIn {
    std::span<const uint8_t> data;
    int64_t t_ns = 0;
    int64_t recv_ns = 0;
    /// rigd's verdict on its header time's continuity; nullopt (old logs): decided here.
    std::optional<rs16::ContinuityResult> judged;
    /// MSOP datagrams the link from rigd lost just before this one (rigd's seq): missing from
    /// the scan as much as those the lidar's link lost.
    uint32_t link_missing_before = 0;
};

enum class PacketStatus : uint8_t {
    kOk,
    kDecodeError,    ///< not a valid MSOP (size, magic, flags, azimuth, tail)
    kTimeBackwards,  ///< refused: earlier than the previous packet
};

class ScanAssembler {
  public:
    explicit ScanAssembler(const ScanAssemblerParams& params = {});

    /// Sensor model from a DIFOP (vertical angles, resolution, return mode); before the first
    /// one the nominal model is used.
    void set_difop(const rs16::Difop& difop);
    /// Forces the range resolution (the rig's lidar_range_resolution_m when non-zero).
    void set_range_resolution(double resolution_m);
    bool has_difop() const { return has_difop_; }
    /// The rig's per-beam calibration (calibration_t's beam tables, one entry per laser id or
    /// empty for none): the elevations replace the DIFOP's, the offsets are added to ranges.
    /// Returns false (nothing changed) when a table has neither 0 nor 16 entries.
    bool set_beam_calibration(const std::vector<double>& elevation_deg,
                              const std::vector<double>& range_offset_m);

    /// One datagram. When it completes a scan, `done` receives it and true is returned in
    /// `completed`. The partial scan before the first split is dropped (it is not a rotation).
    PacketStatus add(const MsopIn& in,
                     RawScan& done,
                     bool& completed,
                     rs16::DecodeStatus* decode_status = nullptr);

    uint64_t packets() const { return packets_; }
    uint64_t packets_from_recv() const { return packets_from_recv_; }
    uint64_t missing_packets() const { return splitter_.missing_packets(); }
    uint64_t scans() const { return next_index_; }
    const rs16::SensorModel& model() const { return model_; }

  private:
    void close(RawScan& done, bool& completed);
    void append(const rs16::MsopPoints& pts, int64_t base_ns, size_t first_block, size_t end_block);

    ScanAssemblerParams params_;
    rs16::SensorModel model_;
    std::optional<double> forced_resolution_m_;
    std::optional<std::array<double, rs16::kLasers>> beam_elevation_deg_;
    std::array<double, rs16::kLasers> beam_range_offset_m_{};
    void apply_beam_calibration();
    bool has_difop_ = false;
    rs16::ScanSplitter splitter_;
    rs16::MsopRaw raw_{};
    rs16::MsopPoints pts_{};
    RawScan current_;
    bool started_ = false;  // the first split has been seen
    bool span_empty_ = true;
    int64_t span_first_ns_ = 0, span_last_ns_ = 0;  // firing times covered by the scan
    std::optional<int64_t> last_base_ns_;
    uint64_t next_index_ = 0;
    uint64_t packets_ = 0;
    uint64_t packets_from_recv_ = 0;
};

}  // namespace tumble::pipeline
