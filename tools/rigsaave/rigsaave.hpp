// rigsaave's core (docs/saave.md, docs/saave-evaluation.md): read an LCM log, take the rig from
// its calibration message (a TOML file overrides it), run SAAVE with the full RTS smoother over
// the MTi-30 stream, and write the corrected stream as CSV and as an LCM log. rigeval links the
// same code, so the evaluation measures exactly what the tool writes.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rig/calibration_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/rig.hpp"
#include "saave/estimator.hpp"
#include "saave/lever_arm.hpp"
#include "saave/params.hpp"

namespace tumble::rigsaave {

/// What SAAVE needs from a log: the first calibration message and both IMU streams in log order.
struct LogData {
    std::optional<rig::calibration_t> calibration;
    std::vector<rig::imu_sample_t> mti30;
    std::vector<rig::imu_sample_t> vn100;
    std::size_t events = 0;         // events read
    std::size_t decode_errors = 0;  // events on a known channel that did not decode
    bool truncated = false;         // bytes after the last complete event
    std::uint64_t bytes_read = 0;   // end of the last complete event
    std::uint64_t file_bytes = 0;
    std::vector<std::string> warnings;  // the reader's: corrupt spans skipped, a cut tail
};

/// Reads `path`. Throws std::runtime_error when the file cannot be opened or is not an LCM log
/// (no complete event). A truncated tail sets `truncated` and keeps what was read.
LogData read_log(const std::string& path);

/// Where the lever arm came from (for the summary line and the tests).
enum class LeverArmSource { kCalibration, kConfigCom, kConfigLeverArm, kPriorFile };
const char* lever_arm_source_name(LeverArmSource s);

/// The SAAVE set-up of one run: parameters and the rig they came from.
struct Setup {
    saave::PipelineParams params;
    std::optional<rigspec::Rig> rig;  // when the log or the config describes one
    LeverArmSource lever_arm_source = LeverArmSource::kCalibration;
    std::vector<std::string> warnings;
};

/// Builds the set-up from the calibration message (may be null) and the text of a TOML config
/// file (may be empty; `file` names it in errors). Throws ConfigError with one line per
/// problem (file:line: key ...) for a bad or unknown key, or when neither the calibration nor
/// the config gives the MTi-30 lever arm.
struct ConfigError {
    std::vector<std::string> lines;
};
/// The command line's word, over the config's: --com (rig frame, m; the same as [rig]
/// com_rig_m: the lever arm is re-derived from it unless [saave] lever_arm_imu_m is given) and
/// --lever-arm (the same as [saave] lever_arm).
struct Overrides {
    std::optional<Eigen::Vector3d> com_rig_m;
    std::optional<saave::LeverArmMode> lever_arm_mode;
    /// --lever-arm-prior: a lever arm (IMU frame, m) and its σ from an earlier run's
    /// lever_arm.json, over everything above.
    std::optional<Eigen::Vector3d> lever_arm_imu_m;
    std::optional<double> lever_arm_sigma_m;
};

/// Reads lever_arm.json (lever_arm_m, lever_arm_sigma_m: the largest σ is taken) into the
/// overrides. Throws std::runtime_error naming the file and the key.
void read_lever_arm_prior(const std::string& path, Overrides& ov);
Setup make_setup(const rig::calibration_t* calibration,
                 const std::string& config_text,
                 const std::string& file,
                 const Overrides& overrides = {});

/// One smoothed MTi-30 sample (the content of one CSV row and one saave_state_t).
struct SmoothedSample {
    std::int64_t t_ns = 0;  // measurement instant on the log's clock
    std::int64_t recv_ns = 0;
    std::int32_t packet_counter = -1;
    std::size_t input_index = 0;                   // index into LogData::mti30
    std::array<double, 3> omega_radps{};           // RTS smoothed, IMU frame
    std::array<double, 9> cov_rad2ps2{};           // row-major, diagonal
    std::array<double, 3> raw_radps{};             // gyro reading, or the estimate (Eq. 6)
    std::array<double, 3> estimate_var_rad2ps2{};  // the estimate's own variance (0: none)
    std::array<double, 3> gyro_radps{};            // the reading as logged (clipped)
    std::array<bool, 3> saturated{false, false, false};
    std::array<saave::AxisSource, 3> source{
        saave::AxisSource::kGyro, saave::AxisSource::kGyro, saave::AxisSource::kGyro};
    saave::RejectReason reason = saave::RejectReason::kNone;
};

struct SmoothCounters {
    std::size_t samples = 0;            // smoothed
    std::size_t saturated = 0;          // with at least one saturated axis
    std::size_t estimated = 0;          // saturated and estimated (no rejection)
    std::size_t dropped_time = 0;       // measurement instant not after the previous one
    std::size_t dropped_nonfinite = 0;  // NaN or infinity in the sample
    std::size_t dropped_far_time = 0;   // time far ahead of the stream's, not followed (a spike)
    std::size_t far_time_steps = 0;     // far times that the samples after confirmed (a step)
    std::size_t dropped_damaged = 0;    // its raw device frame does not bear it out
    std::size_t recv_time_used = 0;     // t_ns was 0: recv_ns taken as the instant
    std::array<std::size_t, saave::kRejectReasonCount> rejected{};
};

/// The lever arm SAAVE used (docs/saave.md "Lever arm from the data").
struct LeverArmSummary {
    saave::LeverArmMode mode = saave::LeverArmMode::kFixed;
    Eigen::Vector3d prior_m = Eigen::Vector3d::Zero();  // the calibration's (or config's) t
    double prior_sigma_m = 0.0;
    /// The whole log's estimate (the forward filter at the end: every block) and its
    /// covariance; the prior when fixed.
    saave::LeverArmState estimate;
    Eigen::Vector3d discrepancy_sigmas = Eigen::Vector3d::Zero();
    saave::LeverArmCounters counters;
};

struct SmoothResult {
    std::vector<SmoothedSample> samples;
    SmoothCounters counters;
    LeverArmSummary lever_arm;
};

/// The lever arm at each of `samples` (in time order) from a forward and a backward pass of
/// the lever-arm filter, combined (a two-filter smoother; the backward pass starts from a 1 m
/// prior, whose information is taken out again), and the forward filter at the end: the whole
/// log's estimate.
struct LeverArmTrack {
    std::vector<Eigen::Vector3d> t_m;
    std::vector<Eigen::Matrix3d> cov_m2;
    saave::LeverArmState final_state;
    saave::LeverArmCounters counters;
};
LeverArmTrack smooth_lever_arm(const std::vector<saave::LeverArmSample>& samples,
                               const saave::PipelineParams& params);

/// The lever-arm filter's input from an MTi-30 stream, exactly as smooth_stream takes it
/// (finite samples with strictly increasing instants, detected, corrected).
std::vector<saave::LeverArmSample> lever_arm_samples(const std::vector<rig::imu_sample_t>& mti30,
                                                     const saave::PipelineParams& params);

/// lever_arm.json: the summary as one JSON object.
std::string lever_arm_json(const LeverArmSummary& s);

/// Detector → estimator → RTS smoother over the whole stream (docs/design.md "SAAVE": the host runs
/// the full smoother). The instant is t_ns (recv_ns when t_ns is 0); samples out of time order
/// or with non-finite values are dropped and counted.
SmoothResult smooth_stream(const std::vector<rig::imu_sample_t>& mti30,
                           const saave::PipelineParams& params);

/// The CSV of docs/saave-evaluation.md: header row, one row per smoothed sample.
std::string csv_header();
std::string csv_row(const SmoothedSample& s);

/// Copies every event of `in_path` to `out_path` and writes one saave_state_t on
/// `channels::kSaaveSmoothed` right after each MTi-30 event that was smoothed (same event
/// timestamp). Events already on that channel are not copied (they would be stale); their
/// count is returned in `replaced`. The log is read by the same reader as read_log, so the
/// events are the same ones.
struct WriteCounts {
    std::size_t copied = 0;
    std::size_t smoothed = 0;
    std::size_t replaced = 0;
};
WriteCounts write_lcm(const std::string& in_path,
                      const std::string& out_path,
                      const SmoothResult& result);

}  // namespace tumble::rigsaave
