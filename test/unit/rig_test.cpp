#include "rig/rig.hpp"

#include <gtest/gtest.h>

#include "rig/rig_lcm.hpp"

namespace {

using namespace tumble::rigspec;

TEST(Rig, DefaultRigIsValidAndHasThePaperLeverArm) {
    const Rig r = default_rig();
    EXPECT_TRUE(r.validate().empty());
    const auto t = r.lever_arm_imu_m("mti30");
    ASSERT_TRUE(t.has_value());
    // The authors' SAAVE prototype lever arm (docs/method.md), exactly: built from the same
    // numbers.
    EXPECT_NEAR((*t - Eigen::Vector3d(-0.022, -0.085, 0.055)).norm(), 0.0, 1e-15);
}

TEST(Rig, LeverArmIsExpressedInTheImuFrame) {
    Rig r = default_rig();
    // Turn the MTi-30 by 90 deg about z: the rig-frame offset (-0.022, -0.085) becomes
    // (-0.085, 0.022) in the IMU frame.
    for (auto& s : r.sensors)
        if (s.name == "mti30")
            s.q_rig_sensor = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
    const auto t = r.lever_arm_imu_m("mti30");
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR((*t - Eigen::Vector3d(-0.085, 0.022, 0.055)).norm(), 0.0, 1e-12);
}

TEST(Rig, MessageRoundTripAndConsistencyCheck) {
    const Rig r = default_rig();
    auto m = to_message(r, 42);
    EXPECT_EQ(m.num_sensors, 3);
    EXPECT_EQ(m.num_imus, 2);
    Rig back;
    EXPECT_TRUE(from_message(m, back).empty());
    EXPECT_EQ(back.name, r.name);
    EXPECT_EQ(back.imus[1].gyro_saturation_radps, 34.9);
    EXPECT_NEAR((back.sensor("vn100")->p_rig_sensor_m - r.sensor("vn100")->p_rig_sensor_m).norm(),
                0.0,
                0.0);
    m.imus[0].lever_arm_imu_m[0] += 0.01;  // 1 cm off: reported
    const auto problems = from_message(m, back);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("mti30"), std::string::npos);
}

TEST(Rig, ValidateNamesEachProblem) {
    Rig r = default_rig();
    r.sensors.erase(r.sensors.begin() + 2);  // no vn100 pose
    r.cage_min_lidar_m.x() = 1.0;
    r.imus[0].rate_hz = 0;
    const auto p = r.validate();
    ASSERT_EQ(p.size(), 3u);
    EXPECT_NE(p[0].find("vn100"), std::string::npos);
}

}  // namespace

namespace {

TEST(RigIdentity, BindsByNameAndStatedSerials) {
    Rig a = default_rig();
    a.name = "tigs-cage";
    for (auto& s : a.sensors)
        if (s.name == "mti30") s.serial = "03680042";
    const RigIdentity id = RigIdentity::of(a);
    EXPECT_EQ(id.describe(), "name 'tigs-cage', mti30 03680042");
    EXPECT_TRUE(id.admits(RigIdentity::of(a)));

    Rig renamed = a;
    renamed.name = "hrmc-cage";
    EXPECT_FALSE(id.admits(RigIdentity::of(renamed)));

    // A serial stated on one side only says nothing; two stated and different do.
    Rig unstated = a;
    for (auto& s : unstated.sensors) s.serial.clear();
    EXPECT_TRUE(id.admits(RigIdentity::of(unstated)));
    Rig swapped = a;
    for (auto& s : swapped.sensors)
        if (s.name == "mti30") s.serial = "03680043";
    EXPECT_FALSE(id.admits(RigIdentity::of(swapped)));

    // Bound by name only (--rig): any serials.
    const RigIdentity by_name{"tigs-cage", {}};
    EXPECT_TRUE(by_name.admits(RigIdentity::of(swapped)));
    EXPECT_FALSE(by_name.admits(RigIdentity::of(renamed)));
}

}  // namespace
