// Calibration as measured (docs/rigsim.md): the log's calibration message differs from the
// truth in run.yaml by exactly the errors run.yaml records; the errors are of the documented
// size, the same for the same seed, and zero with the exact calibration.
#include "calibration_error.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "io/lcm_log.hpp"
#include "lcm/channels.hpp"
#include "lcm/schema.hpp"
#include "rig/rig_lcm.hpp"
#include "run.hpp"

using namespace tumble;
using namespace tumble::rigsim;

namespace {

struct Logged {
    YAML::Node yaml;
    rigspec::Rig rig;  // from the log's calibration message
};

Logged run(uint64_t seed, bool errors) {
    RunOptions opt;
    opt.lidar = false;
    opt.lcm = true;
    opt.calibration_errors = errors;
    const Scenario sc = make_tigs(seed, 0.5);
    RunOutput out = simulate_run(sc, opt);
    const auto dir = std::filesystem::temp_directory_path() /
                     ("tumble_calerr_" + std::to_string(::getpid()) + "_" + std::to_string(seed));
    write_run_folder(dir.string(), sc, opt, out);
    Logged l;
    const auto& y = out.files.at("run.yaml");
    l.yaml = YAML::Load(std::string(y.begin(), y.end()));
    io::LogReader log;
    EXPECT_TRUE(log.open((dir / "run.lcm").string()));
    io::LogEvent e;
    EXPECT_TRUE(log.next(e));
    EXPECT_EQ(e.channel, channels::kCalibration);
    rig::calibration_t m{};
    EXPECT_EQ(lcmmsg::decode_calibration(e.data, m), 2);
    EXPECT_TRUE(rigspec::from_message(m, l.rig).empty());
    std::filesystem::remove_all(dir);
    return l;
}

Eigen::Vector3d vec(const YAML::Node& n) {
    return {n[0].as<double>(), n[1].as<double>(), n[2].as<double>()};
}

Eigen::Quaterniond quat(const YAML::Node& n) {
    return {n[0].as<double>(), n[1].as<double>(), n[2].as<double>(), n[3].as<double>()};
}

TEST(CalibrationError, MessageIsTruthPlusTheRecordedErrors) {
    const Logged l = run(3, true);
    EXPECT_EQ(l.yaml["calibration"].as<std::string>(), "measured");
    const YAML::Node err = l.yaml["calibration_error"];
    const Eigen::Vector3d com_true = vec(l.yaml["rig"]["com_rig_m"]);
    EXPECT_LT((l.rig.com_rig_m - (com_true + vec(err["com_m"]))).norm(), 1e-12);
    for (const char* name : {"rs16", "mti30", "vn100"}) {
        const YAML::Node truth = l.yaml["extrinsics"][name];
        const rigspec::SensorPose* s = l.rig.sensor(name);
        ASSERT_NE(s, nullptr) << name;
        EXPECT_LT((s->p_rig_sensor_m - (vec(truth["p_m"]) + vec(err[name]["p_m"]))).norm(), 1e-12)
            << name;
        // q_meas = q_true * exp(r): the relative rotation is the recorded rotation vector.
        const Eigen::AngleAxisd d(quat(truth["q_wxyz"]).conjugate() * s->q_rig_sensor);
        const Eigen::Vector3d r_deg = d.axis() * d.angle() * 180.0 / M_PI;
        EXPECT_LT((r_deg - vec(err[name]["rot_deg"])).norm(), 1e-6) << name;
        EXPECT_GT(vec(err[name]["rot_deg"]).norm(), 0.0) << name;
    }
    EXPECT_GT(vec(err["com_m"]).norm(), 0.0);
}

TEST(CalibrationError, ExactCalibrationIsTheTruth) {
    const Logged l = run(3, false);
    EXPECT_EQ(l.yaml["calibration"].as<std::string>(), "exact");
    EXPECT_EQ(l.rig.com_rig_m, vec(l.yaml["rig"]["com_rig_m"]));
    EXPECT_EQ(vec(l.yaml["calibration_error"]["com_m"]), Eigen::Vector3d::Zero());
}

TEST(CalibrationError, DrawsHaveTheDocumentedSize) {
    // Over many seeds: the COM error per axis has sigma sqrt(w^2/12/n + s^2) (docs/rigsim.md),
    // the mount errors stay within their half-widths and fill them.
    const CalibrationErrorParams p;
    const double want = std::sqrt(p.balance_contact_width_m * p.balance_contact_width_m / 12.0 /
                                      p.balances_per_axis +
                                  p.com_measure_sigma_m * p.com_measure_sigma_m);
    double sum2 = 0.0, max_p = 0.0, max_r = 0.0;
    const int n = 2000;
    for (int seed = 0; seed < n; ++seed) {
        const CalibrationError e =
            draw_calibration_error(p, static_cast<uint64_t>(seed), {"rs16", "mti30"});
        sum2 += e.com_m.squaredNorm();
        for (const auto& s : e.sensors) {
            max_p = std::max(max_p, s.p_m.cwiseAbs().maxCoeff());
            max_r = std::max(max_r, s.rot_deg.cwiseAbs().maxCoeff());
        }
    }
    EXPECT_NEAR(std::sqrt(sum2 / (3.0 * n)), want, 0.05 * want);
    EXPECT_LE(max_p, p.mount_translation_halfwidth_m);
    EXPECT_GT(max_p, 0.99 * p.mount_translation_halfwidth_m);
    EXPECT_LE(max_r, p.mount_rotation_halfwidth_deg);
    EXPECT_GT(max_r, 0.99 * p.mount_rotation_halfwidth_deg);
    // The same seed, the same errors.
    const auto a = draw_calibration_error(p, 7, {"rs16"});
    const auto b = draw_calibration_error(p, 7, {"rs16"});
    EXPECT_EQ(a.com_m, b.com_m);
    EXPECT_EQ(a.sensors[0].rot_deg, b.sensors[0].rot_deg);
}

}  // namespace
