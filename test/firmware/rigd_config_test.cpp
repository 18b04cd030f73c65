// rigd's configuration: the shipped example is valid, and each kind of bad input gets one
// line naming the file, the line and the key.
#include <gtest/gtest.h>

#include <fstream>

#include "daemon/config.hpp"

namespace {

using tumble::rigd::RigdConfig;

std::vector<std::string> parse(const std::string& text, RigdConfig& c) {
    std::vector<std::string> e;
    tumble::rigd::parse_config(text, "rigd.toml", c, e);
    return e;
}

TEST(RigdConfig, ShippedExampleIsValid) {
    RigdConfig c;
    std::vector<std::string> e;
    tumble::rigd::load_config(
        std::string(TUMBLE_TEST_DATA) + "/../../firmware/deploy/rigd.toml", c, e);
    ASSERT_TRUE(e.empty()) << e.front();
    EXPECT_EQ(c.rs16.rpm, 600);
    EXPECT_EQ(c.mti30.baud, 115200);
    // SAAVE takes the lever arm derived from the poses: the authors' (-0.022, -0.085, 0.055).
    EXPECT_NEAR(c.saave.imu.lever_arm_imu_m[0], -0.022, 1e-12);
    EXPECT_NEAR(c.saave.imu.lever_arm_imu_m[1], -0.085, 1e-12);
    EXPECT_NEAR(c.saave.imu.lever_arm_imu_m[2], 0.055, 1e-12);
    EXPECT_EQ(c.saave.imu.gyro_saturation_radps[2], 10.5);
    // 0.03 deg/s/sqrt(Hz) at 100 Hz is the paper's 2.74e-5 rad^2/s^2 (Table 3), to 3 digits.
    EXPECT_NEAR(c.saave.smoother.gyro_var_rad2ps2, 2.74e-5, 0.01e-5);
}

TEST(RigdConfig, EmptyFileGivesTheDefaults) {
    RigdConfig c;
    EXPECT_TRUE(parse("", c).empty());
    EXPECT_EQ(c.rs16.msop_port, 6699);
    EXPECT_EQ(c.rs16.difop_port, 7788);
}

struct Bad {
    const char* text;
    const char* expected;
};

TEST(RigdConfig, EachBadInputIsOneLineNamingFileLineAndKey) {
    const Bad cases[] = {
        {"[mti30]\nbaud = 115201\n",
         "rigd.toml:2: key 'mti30.baud': baud rate 115201 is not one the device accepts"},
        {"[vn100]\nbaud = 128001\n", "rigd.toml:2: key 'vn100.baud': baud rate 128001"},
        {"[rs16]\nmsop_prot = 6699\n", "rigd.toml:2: unknown key 'rs16.msop_prot'"},
        {"[rig.rs16]\nrpm = 700\n", "rigd.toml:2: key 'rig.rs16.rpm': must be 300, 600 or 1200"},
        {"[rig.mti30]\nrate_hz = 400.0\n", "key 'mti30.baud': baud 115200 cannot carry 400 Hz"},
        {"[rig.mti30]\nrate_hz = 800.0\n[mti30]\nbaud = 921600\n",
         "rigd.toml:2: key 'rig.mti30.rate_hz': the device streams at most 400 Hz"},
        {"[mti30]\nrate_hz = 100.0\n", "rigd.toml:2: unknown key 'mti30.rate_hz'"},
        {"[rig.mti30]\nrate_hz = \"fast\"\n",
         "rigd.toml:2: key 'rig.mti30.rate_hz': expected a number, got a string"},
        {"[rs16]\nenabled = false\n[mti30]\nenabled = false\n[vn100]\nenabled = false\n",
         "rigd.toml: no device enabled"},
        {"[mti30]\ndevice = \"\"\n", "rigd.toml: an enabled IMU needs a 'device' path"},
        {"[rig.mti30]\nq_rig_wxyz = [1.0, 1.0, 0.0, 0.0]\n",
         "rigd.toml:2: key 'rig.mti30.q_rig_wxyz': quaternion is not unit"},
        {"[rig\n", "rigd.toml:1: "},
    };
    for (const auto& b : cases) {
        SCOPED_TRACE(b.text);
        RigdConfig c;
        const auto e = parse(b.text, c);
        ASSERT_EQ(e.size(), 1u) << b.text
                                << (e.empty() ? ""
                                              : " -> " + e[0] + (e.size() > 1 ? " | " + e[1] : ""));
        EXPECT_NE(e[0].find(b.expected), std::string::npos) << e[0];
    }
}

// The rig file's tables come through to what rigd publishes and drives.
TEST(RigdConfig, RigTablesSetTheRigAndTheDevices) {
    RigdConfig c;
    const auto e = parse(
        "[rig]\nname = 'lab cage'\ncom_rig_m = [0.01, 0.0, -0.05]\n"
        "[rig.rs16]\nrpm = 1200\nrange_resolution_m = 0.01\n"
        "[rig.mti30]\nrate_hz = 200.0\np_rig_m = [0.0, 0.1, 0.0]\n[mti30]\nbaud = 460800\n",
        c);
    ASSERT_TRUE(e.empty()) << e.front();
    EXPECT_EQ(c.rig.name, "lab cage");
    EXPECT_EQ(c.rs16.rpm, 1200);
    EXPECT_EQ(c.rs16.range_resolution_m, 0.01);
    EXPECT_EQ(c.mti30.rate_hz, 200.0);
    EXPECT_NEAR(c.saave.imu.lever_arm_imu_m[0], -0.01, 1e-12);
    EXPECT_NEAR(c.saave.imu.lever_arm_imu_m[1], 0.1, 1e-12);
    EXPECT_NEAR(c.saave.imu.lever_arm_imu_m[2], 0.05, 1e-12);
}

TEST(RigdConfig, MissingFileIsOneError) {
    RigdConfig c;
    std::vector<std::string> e;
    tumble::rigd::load_config("/nonexistent/rigd.toml", c, e);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].find("/nonexistent/rigd.toml: cannot read"), std::string::npos);
}

TEST(RigdConfig, FourHundredHertzWithTheBaudToCarryIt) {
    RigdConfig c;
    EXPECT_TRUE(parse("[rig.mti30]\nrate_hz = 400.0\n[mti30]\nbaud = 460800\n", c).empty());
    // N^2 f_s at 400 Hz: four times the 100 Hz variance (docs/method.md).
    EXPECT_NEAR(c.saave.smoother.gyro_var_rad2ps2, 4 * 2.742e-5, 0.01e-4);
}

}  // namespace
