// One rigsim run: sensors on the simulated trajectory, receive stamps on one simulated
// CLOCK_MONOTONIC (kMonoStart + simulation time), the run folder's files (docs/rigsim.md).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "calibration_error.hpp"
#include "imu_model.hpp"
#include "lidar_model.hpp"
#include "scenes.hpp"

namespace tumble::rigsim {

inline constexpr int64_t kMonoStartNs = 1000LL * 1000000000LL;  // the rig's clock at t = 0

struct RunOptions {
    double mti30_gyro_clip_radps = 10.5;
    double imu_rate_hz = 100.0;
    bool lidar = true;
    bool lcm = false;  // also run.lcm
    // The calibration message and rigd.toml as measured (docs/rigsim.md "Calibration as
    // measured"); false: the truth itself.
    bool calibration_errors = true;
    // rigd's times through the passive sync of the device clocks (true), or from the receive
    // stamps alone, as the paper's rig had them (§5): rigd.toml's sync_device_clock keys.
    bool sync_device_clocks = true;
    CalibrationErrorParams calibration;
};

struct RunStats {
    double duration_s = 0.0;
    double max_accel_mps2 = 0.0;       // max |accel| of the VN-100's output samples (as measured)
    double max_accel_axis_mps2 = 0.0;  // max |accel_i| over the VN-100's axes (clips at 16 g)
    double max_accel_true_mps2 = 0.0;  // max |true specific force| at the MTi-30, physics rate
    double max_omega_radps = 0.0;      // max |true angular velocity|
    int mti30_sat_episodes = 0;        // runs of consecutive MTi-30 samples with a gyro clip flag
    double mti30_sat_time_s = 0.0;
    int vn100_accel_clip_samples = 0;
    double rest_s = -1.0;
    double displacement_m = 0.0;
    int64_t msop_packets = 0, rays = 0;
};

struct SerialChunkOut {  // one USB read of a serial device
    int64_t recv_ns;
    std::vector<uint8_t> bytes;
};

struct RunOutput {
    std::map<std::string, std::vector<uint8_t>> files;  // run-folder name -> bytes
    // The true instants, in memory only (tests; the truth files hold what users get): each
    // MSOP's first firing, each MTi-30 and VN-100 frame's sample, in capture order.
    std::vector<int64_t> msop_true_ns, mti30_true_ns, vn100_true_ns;
    RunStats stats;
    double seconds_physics = 0, seconds_imu = 0, seconds_lidar = 0, seconds_write = 0;
};

// Simulates sensors and builds every file of the run folder in memory (run.lcm is written by
// write_run_folder: rigd's replay of the written folder).
RunOutput simulate_run(const Scenario& sc, const RunOptions& opt);

// Writes the files into dir (created); with opt.lcm also dir/run.lcm, the log rigd makes of
// the folder's captures (rigd --replay DIR gives the same bytes).
void write_run_folder(const std::string& dir,
                      const Scenario& sc,
                      const RunOptions& opt,
                      RunOutput& out);

// What `rigsim stats` reads of a run.yaml: the suite and the numbers of the statistics block
// (key -> value; a value that is not a number is left out). Throws std::runtime_error when the
// text is not YAML.
struct RunYaml {
    std::string suite;
    std::map<std::string, double> statistics;
};
RunYaml read_run_yaml(const std::string& run_yaml_text);

}  // namespace tumble::rigsim
