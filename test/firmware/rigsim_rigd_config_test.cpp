// rigsim writes a rigd.toml beside each run: rigd reading it must publish the very calibration
// that rigsim put first in run.lcm (docs/rigsim.md, "Run folder"). Runs the built rigsim as a
// user does, parses its rigd.toml with rigd's own loader and compares the two messages.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "daemon/config.hpp"
#include "lcm/channels.hpp"
#include "rig/calibration_t.hpp"
#include "rig/rig_lcm.hpp"

namespace {

const std::string kRigsim = std::string(TUMBLE_BINARY_DIR) + "/tools/rigsim/rigsim";

// The calibration rigsim wrote first in DIR/run.lcm.
bool first_calibration(const std::string& lcm_path, rig::calibration_t* out) {
    lcm::LogFile log(lcm_path, "r");
    if (!log.good()) return false;
    const lcm::LogEvent* e = log.readNextEvent();
    if (e == nullptr || e->channel != tumble::channels::kCalibration) return false;
    return out->decode(e->data, 0, e->datalen) == e->datalen;
}

void expect_vec_eq(const double* a, const double* b, int n, const std::string& what) {
    for (int i = 0; i < n; ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

// Exact equality: rigsim writes every number as the shortest decimal that reads back as the
// same double, and both sides derive the lever arms with the same function from the same
// numbers, so nothing may differ even in the last bit.
void expect_same(const rig::calibration_t& a, const rig::calibration_t& b) {
    EXPECT_EQ(a.rig_name, b.rig_name);
    expect_vec_eq(a.com_rig_m, b.com_rig_m, 3, "com_rig_m");
    EXPECT_EQ(a.mass_kg, b.mass_kg);
    ASSERT_EQ(a.num_sensors, b.num_sensors);
    for (int32_t i = 0; i < a.num_sensors; ++i) {
        const auto& s = a.sensors[static_cast<size_t>(i)];
        const auto& t = b.sensors[static_cast<size_t>(i)];
        EXPECT_EQ(s.name, t.name);
        expect_vec_eq(s.p_rig_sensor_m, t.p_rig_sensor_m, 3, s.name + " p_rig_sensor_m");
        expect_vec_eq(s.q_rig_sensor_wxyz, t.q_rig_sensor_wxyz, 4, s.name + " q_rig_sensor_wxyz");
    }
    ASSERT_EQ(a.num_imus, b.num_imus);
    for (int32_t i = 0; i < a.num_imus; ++i) {
        const auto& s = a.imus[static_cast<size_t>(i)];
        const auto& t = b.imus[static_cast<size_t>(i)];
        EXPECT_EQ(s.name, t.name);
        expect_vec_eq(s.lever_arm_imu_m, t.lever_arm_imu_m, 3, s.name + " lever_arm_imu_m");
        EXPECT_EQ(s.gyro_saturation_radps, t.gyro_saturation_radps) << s.name;
        EXPECT_EQ(s.accel_saturation_mps2, t.accel_saturation_mps2) << s.name;
        EXPECT_EQ(s.gyro_noise_density, t.gyro_noise_density) << s.name;
        EXPECT_EQ(s.accel_noise_density, t.accel_noise_density) << s.name;
        EXPECT_EQ(s.gyro_bias_walk, t.gyro_bias_walk) << s.name;
        EXPECT_EQ(s.accel_bias_walk, t.accel_bias_walk) << s.name;
        EXPECT_EQ(s.rate_hz, t.rate_hz) << s.name;
    }
    EXPECT_EQ(a.lidar_rpm, b.lidar_rpm);
    EXPECT_EQ(a.lidar_range_resolution_m, b.lidar_range_resolution_m);
    expect_vec_eq(a.cage_min_lidar_m, b.cage_min_lidar_m, 3, "cage_min_lidar_m");
    expect_vec_eq(a.cage_max_lidar_m, b.cage_max_lidar_m, 3, "cage_max_lidar_m");
}

void check_run(const std::string& suite, const std::string& extra) {
    if (!std::filesystem::exists(kRigsim)) GTEST_SKIP() << kRigsim << " not built";
    const std::string dir = (std::filesystem::temp_directory_path() /
                             ("rigsim_rigd_" + suite + "_" + std::to_string(getpid())))
                                .string();
    std::filesystem::remove_all(dir);
    const std::string cmd = kRigsim + " " + suite + " --seed 5 --duration 1 --lcm " + extra +
                            " --out " + dir + " 2>/dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

    tumble::rigd::RigdConfig cfg;
    std::vector<std::string> errors;
    tumble::rigd::load_config(dir + "/rigd.toml", cfg, errors);
    ASSERT_TRUE(errors.empty()) << errors.front();
    rig::calibration_t logged{};
    ASSERT_TRUE(first_calibration(dir + "/run.lcm", &logged));
    // what rigd publishes (Daemon::publish_calibration) against what rigsim logged
    expect_same(tumble::rigspec::to_message(cfg.rig, logged.mono_ns), logged);
    // and the replay's addresses: RS-16 datagrams from localhost on the RS-16's ports
    EXPECT_EQ(cfg.rs16.lidar_address, "127.0.0.1");
    EXPECT_EQ(cfg.rs16.msop_port, 6699);
    EXPECT_EQ(cfg.rs16.difop_port, 7788);
    std::filesystem::remove_all(dir);
}

}  // namespace

TEST(RigsimRigdConfig, TigsRunConfiguresRigdWithTheLoggedCalibration) { check_run("tigs", ""); }

TEST(RigsimRigdConfig, HrmcRunWithOtherClipAndRateToo) {
    // a non-default saturation point and a rate that needs the faster baud
    check_run("hrmc", "--mti-gyro-clip 9.25 --imu-rate 200");
}
