// The rig file (common/rig/rig_file): what rig_to_toml writes, read_rig reads back exactly, and
// a file of a few keys changes those and nothing else.
#include "rig/rig_file.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using namespace tumble;

rigspec::Rig read_over(const std::string& text,
                       rigspec::Rig rig,
                       std::vector<std::string>* errors) {
    config::Document doc;
    const auto err = config::parse(text, doc);
    EXPECT_FALSE(err.has_value()) << (err ? err->message : "");
    config::Reader r(doc, "rig.toml");
    rigspec::read_rig(r, rig);
    r.check_unknown();
    *errors = r.errors();
    return rig;
}

void expect_equal(const rigspec::Rig& a, const rigspec::Rig& b) {
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.com_rig_m, b.com_rig_m);
    EXPECT_EQ(a.mass_kg, b.mass_kg);
    EXPECT_EQ(a.cage_min_lidar_m, b.cage_min_lidar_m);
    EXPECT_EQ(a.cage_max_lidar_m, b.cage_max_lidar_m);
    EXPECT_EQ(a.lidar_rpm, b.lidar_rpm);
    EXPECT_EQ(a.lidar_range_resolution_m, b.lidar_range_resolution_m);
    ASSERT_EQ(a.sensors.size(), b.sensors.size());
    for (const auto& s : a.sensors) {
        const rigspec::SensorPose* t = b.sensor(s.name);
        ASSERT_NE(t, nullptr) << s.name;
        EXPECT_EQ(s.p_rig_sensor_m, t->p_rig_sensor_m) << s.name;
        EXPECT_EQ(s.q_rig_sensor.coeffs(), t->q_rig_sensor.coeffs()) << s.name;
        EXPECT_EQ(s.serial, t->serial) << s.name;
    }
    EXPECT_EQ(a.com_sigma_m, b.com_sigma_m);
    EXPECT_EQ(a.lidar_model, b.lidar_model);
    EXPECT_EQ(a.beam_elevation_deg, b.beam_elevation_deg);
    EXPECT_EQ(a.beam_range_offset_m, b.beam_range_offset_m);
    ASSERT_EQ(a.imus.size(), b.imus.size());
    for (const auto& i : a.imus) {
        const rigspec::ImuCalib* j = b.imu(i.name);
        ASSERT_NE(j, nullptr) << i.name;
        EXPECT_EQ(i.rate_hz, j->rate_hz);
        EXPECT_EQ(i.gyro_saturation_radps, j->gyro_saturation_radps);
        EXPECT_EQ(i.accel_saturation_mps2, j->accel_saturation_mps2);
        EXPECT_EQ(i.gyro_noise_density, j->gyro_noise_density);
        EXPECT_EQ(i.accel_noise_density, j->accel_noise_density);
        EXPECT_EQ(i.gyro_bias_walk, j->gyro_bias_walk);
        EXPECT_EQ(i.accel_bias_walk, j->accel_bias_walk);
        EXPECT_EQ(i.gyro_correction, j->gyro_correction);
        EXPECT_EQ(i.accel_correction, j->accel_correction);
        EXPECT_EQ(i.gyro_bias.radps, j->gyro_bias.radps);
        EXPECT_EQ(i.gyro_bias.sigma_radps, j->gyro_bias.sigma_radps);
        EXPECT_EQ(std::isnan(i.gyro_bias.temperature_c), std::isnan(j->gyro_bias.temperature_c));
        if (!std::isnan(i.gyro_bias.temperature_c)) {
            EXPECT_EQ(i.gyro_bias.temperature_c, j->gyro_bias.temperature_c);
        }
    }
}

TEST(RigFile, WrittenRigReadsBackExactly) {
    rigspec::Rig rig = rigspec::default_rig();
    rig.name = "a \"quoted\" cage";
    rig.com_rig_m = Eigen::Vector3d(0.1, 1.0 / 3.0, -0.06);  // digits that need all 17
    rig.sensors[1].q_rig_sensor = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
    rig.imus[0].rate_hz = 400.0;
    rig.com_sigma_m = Eigen::Vector3d(0.01, 0.01, 0.02);
    rig.sensors[0].serial = "RS16-0042";
    rig.beam_elevation_deg.assign(16, -1.0 / 3.0);
    rig.beam_range_offset_m.assign(16, 0.002);
    rig.imus[0].gyro_correction(0, 1) = 1e-3;
    rig.imus[1].accel_correction(2, 2) = 1.003;
    rig.imus[0].gyro_bias.source = rigspec::GyroBias::Source::kRigFile;
    rig.imus[0].gyro_bias.radps = Eigen::Vector3d(1e-3, -2e-3, 0.0);
    rig.imus[0].gyro_bias.sigma_radps = Eigen::Vector3d(1e-4, 1e-4, 1e-4);
    rig.imus[0].gyro_bias.temperature_c = 24.5;
    std::vector<std::string> errors;
    const rigspec::Rig back = read_over(rigspec::rig_to_toml(rig), rigspec::Rig{}, &errors);
    EXPECT_TRUE(errors.empty()) << errors.front();
    expect_equal(rig, back);
}

TEST(RigFile, AFewKeysChangeOnlyThemselves) {
    const rigspec::Rig base = rigspec::default_rig();
    std::vector<std::string> errors;
    const rigspec::Rig r =
        read_over("[rig]\ncom_rig_m = [0, 0, -0.05]\n[rig.mti30]\ngyro_saturation_radps = 8.7\n",
                  base,
                  &errors);
    EXPECT_TRUE(errors.empty());
    EXPECT_EQ(r.com_rig_m.z(), -0.05);
    EXPECT_EQ(r.imu("mti30")->gyro_saturation_radps, 8.7);
    rigspec::Rig expected = base;
    expected.com_rig_m = r.com_rig_m;
    expected.imus[0].gyro_saturation_radps = 8.7;
    expect_equal(expected, r);
    // The lever arm t (paper Eq. 3) follows the centre of mass: 1 cm higher COM, 1 cm lower t.
    const auto p = rigspec::saave_params_from_rig(r);
    EXPECT_NEAR(p.imu.lever_arm_imu_m[2], base.lever_arm_imu_m("mti30")->z() - 0.01, 1e-12);
    EXPECT_EQ(p.imu.gyro_saturation_radps[1], 8.7);
}

TEST(RigFile, ProblemsNameLineAndKey) {
    std::vector<std::string> errors;
    read_over(
        "[rig.mti30]\nq_rig_wxyz = [1, 1, 0, 0]\nrate_hz = 0.5\n[rig.rs16]\nrpm = 700\n"
        "[rig.vn100]\np_rig = [0, 0, 0]\n",
        rigspec::default_rig(),
        &errors);
    ASSERT_EQ(errors.size(), 4U);
    // The lidar's tables are read before the IMUs'.
    EXPECT_NE(errors[0].find("rig.toml:5: key 'rig.rs16.rpm'"), std::string::npos) << errors[0];
    EXPECT_NE(errors[1].find("rig.toml:2: key 'rig.mti30.q_rig_wxyz': quaternion is not unit"),
              std::string::npos)
        << errors[1];
    EXPECT_NE(errors[2].find("rig.toml:3: key 'rig.mti30.rate_hz'"), std::string::npos);
    EXPECT_EQ(errors[3], "rig.toml:7: unknown key 'rig.vn100.p_rig'");
}

TEST(RigFile, ASensorTableAddsTheSensor) {
    std::vector<std::string> errors;
    const rigspec::Rig r =
        read_over("[rig.mti30]\np_rig_m = [0.1, 0, 0]\n", rigspec::Rig{}, &errors);
    ASSERT_NE(r.sensor("mti30"), nullptr);
    ASSERT_NE(r.imu("mti30"), nullptr);
    EXPECT_EQ(r.sensor("mti30")->p_rig_sensor_m.x(), 0.1);
    EXPECT_EQ(r.imu("mti30")->gyro_saturation_radps, rigspec::ImuCalib{}.gyro_saturation_radps);
}

TEST(RigFile, ABeamTableHasSixteenEntries) {
    std::vector<std::string> errors;
    read_over("[rig.rs16]\nbeam_range_offset_m = [0.0, 0.1]\n", rigspec::default_rig(), &errors);
    ASSERT_FALSE(errors.empty());
    EXPECT_NE(errors.front().find("beam_range_offset_m"), std::string::npos) << errors.front();
}

}  // namespace
