// rigsim's run.yaml: what simulate_run writes, read_run_yaml (rigsim stats) reads back equal,
// and the scene block keeps its types; a malformed file is an error, not zeros.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>

#include "run.hpp"

using namespace tumble::rigsim;

namespace {

std::string run_yaml_text(const RunOutput& out) {
    const auto& b = out.files.at("run.yaml");
    return std::string(b.begin(), b.end());
}

RunOutput short_tigs(uint64_t seed) {
    RunOptions opt;
    opt.lidar = false;  // the statistics and the scene need no ray casting
    return simulate_run(make_tigs(seed, 1.0), opt);
}

}  // namespace

TEST(RunYaml, StatisticsReadBackEqual) {
    const RunOutput out = short_tigs(5);
    const RunStats& st = out.stats;
    const RunYaml y = read_run_yaml(run_yaml_text(out));
    EXPECT_EQ(y.suite, "tigs");
    const auto& m = y.statistics;
    ASSERT_EQ(m.size(), 11u) << run_yaml_text(out);
    // Exactly: every double is written with the digits that read back as the same double.
    EXPECT_EQ(m.at("duration_s"), st.duration_s);
    EXPECT_EQ(m.at("max_accel_mps2"), st.max_accel_mps2);
    EXPECT_EQ(m.at("max_accel_axis_mps2"), st.max_accel_axis_mps2);
    EXPECT_EQ(m.at("max_accel_true_mps2"), st.max_accel_true_mps2);
    EXPECT_EQ(m.at("max_omega_radps"), st.max_omega_radps);
    EXPECT_EQ(m.at("mti30_sat_episodes"), st.mti30_sat_episodes);
    EXPECT_EQ(m.at("mti30_sat_time_s"), st.mti30_sat_time_s);
    EXPECT_EQ(m.at("vn100_accel_clip_samples"), st.vn100_accel_clip_samples);
    EXPECT_EQ(m.at("rest_s"), st.rest_s);
    EXPECT_EQ(m.at("displacement_m"), st.displacement_m);
    EXPECT_EQ(m.at("msop_packets"), static_cast<double>(st.msop_packets));
}

TEST(RunYaml, SceneAndRigKeepTheirValuesAndTypes) {
    const RunOutput out = short_tigs(6);
    const YAML::Node doc = YAML::Load(run_yaml_text(out));
    const Scenario sc = make_tigs(6, 1.0);
    EXPECT_EQ(doc["seed"].as<uint64_t>(), 6u);
    EXPECT_EQ(doc["rig"]["mass_kg"].as<double>(), sc.rig.mass_kg);
    EXPECT_EQ(doc["extrinsics"]["mti30"]["q_wxyz"][0].as<double>(), sc.rig.T_rig_mti30.q.w());
    EXPECT_EQ(doc["sensors"]["rs16"]["ports"][1].as<int>(), 7788);
    const YAML::Node scene = doc["scene"];
    ASSERT_EQ(scene.size(), sc.description.size());
    for (const SceneFact& f : sc.description) {
        const YAML::Node v = scene[f.key];
        ASSERT_TRUE(v.IsDefined()) << f.key;
        if (const auto* d = std::get_if<double>(&f.value)) {
            EXPECT_EQ(v.as<double>(), *d) << f.key;
        } else if (const auto* i = std::get_if<int64_t>(&f.value)) {
            EXPECT_EQ(v.as<int64_t>(), *i) << f.key;
        } else if (const auto* b = std::get_if<bool>(&f.value)) {
            EXPECT_EQ(v.as<bool>(), *b) << f.key;
        } else if (const auto* a = std::get_if<std::vector<double>>(&f.value)) {
            EXPECT_EQ(v.as<std::vector<double>>(), *a) << f.key;
        } else {
            EXPECT_EQ(v.as<std::string>(), std::get<std::string>(f.value)) << f.key;
        }
    }
    // Every float has a '.', so YAML 1.1 readers (PyYAML) read it as a float too.
    const std::string k = scene["contact_k_ground_Npm"].Scalar();
    const std::string n = doc["sensors"]["vn100"]["gyro_noise_density"].Scalar();
    EXPECT_NE(k.find('.'), std::string::npos) << k;
    EXPECT_NE(n.find('.'), std::string::npos) << n;
}

TEST(RunYaml, MalformedTextIsAnError) {
    EXPECT_THROW(read_run_yaml("statistics: [1, 2\n"), std::runtime_error);
    const RunYaml empty = read_run_yaml("# nothing\n");
    EXPECT_TRUE(empty.suite.empty());
    EXPECT_TRUE(empty.statistics.empty());
}
