// The scan-to-map loop on synthetic logs (pipeline_synth.hpp): Stretch-ICP continuity at every
// scan boundary, Stretch-ICP against ICP with a perfect IMU, ICP recovering a known motion,
// and the static start.
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "pipeline/mapper.hpp"
#include "pipeline_synth.hpp"

namespace tumble::pipeline {
namespace {

using testing::SynthLog;

struct MapperRun {
    std::vector<ScanReport> scans;
    MapperTotals totals;
    std::map<std::string, uint64_t> warnings;
    std::vector<std::string> lines;
    bool ok = false;
};

MapperRun run_mapper(const SynthLog& log, Method method, bool saave, MapperConfig cfg = {}) {
    cfg.method = method;
    cfg.saave = saave;
    MapperRun r;
    Diagnostics diag([&r](std::string_view l) { r.lines.emplace_back(l); });
    Mapper m(cfg, RigOverrides{}, diag);
    m.set_scan_callback([&r](const ScanReport& s) { r.scans.push_back(s); });
    int64_t n = 0;
    for (const auto& e : log.events) m.on_event(e.channel, e.data, n++, e.recv_ns / 1000);
    r.ok = m.finish();
    r.totals = m.totals();
    r.warnings = diag.counts();
    return r;
}

Eigen::Isometry3d iso(const LidarState& s) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = s.q_map_lidar.toRotationMatrix();
    T.translation() = s.p_map_lidar_m;
    return T;
}

double angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// Start-to-state error of the estimate against the truth: both as the transform from the
// first state, so the map frame's choice (gravity, yaw, origin) cancels.
struct RelErr {
    double trans_m = 0.0, rot_rad = 0.0, truth_trans_m = 0.0;
};
RelErr relative_error(const SynthLog& log, const LidarState& first, const LidarState& s) {
    const Eigen::Isometry3d est = iso(first).inverse() * iso(s);
    const Eigen::Isometry3d tru = log.T_w_lidar(SynthLog::run_time(first.t_s)).inverse() *
                                  log.T_w_lidar(SynthLog::run_time(s.t_s));
    const Eigen::Isometry3d E = tru.inverse() * est;
    return {E.translation().norm(), angle(E.linear()), tru.translation().norm()};
}

const SynthLog& perfect_log() {
    static const SynthLog log = testing::make_synth_log();
    return log;
}

TEST(PipelineMapper, StaticStartGivesGravityAndZeroBias) {
    const MapperRun r = run_mapper(perfect_log(), Method::kIcp, false);
    ASSERT_TRUE(r.ok);
    ASSERT_TRUE(r.totals.static_init);
    const StaticInit& si = *r.totals.static_init;
    EXPECT_TRUE(si.found_static);
    // Perfect IMU, static for 1 s: the average is exact to rounding.
    EXPECT_NEAR(si.mean_accel_imu_mps2.norm(), 9.80665, 1e-9);
    EXPECT_LT(si.gyro_bias_radps.norm(), 1e-12);
    // The motion starts at 1.0 s: the interval stops settle_s (0.1 s) before it.
    EXPECT_NEAR(si.t_end_s - si.t_begin_s, 0.89, 0.011);
}

TEST(PipelineMapper, StretchFirstPoseIsThePreviousLastPose) {
    for (const bool saave : {false, true}) {
        const MapperRun r = run_mapper(perfect_log(), Method::kStretch, saave);
        ASSERT_TRUE(r.ok);
        ASSERT_GE(r.scans.size(), 25U);
        for (std::size_t k = 1; k < r.scans.size(); ++k) {
            const LidarState& a = r.scans[k - 1].states.back();
            const LidarState& b = r.scans[k].states.front();
            ASSERT_TRUE(r.scans[k].ran_icp) << k;
            EXPECT_EQ(a.t_s, b.t_s) << "scan " << k;  // identical timestamps
            // B is a constant parameter block: the pose is carried bit for bit; 1e-9 is the
            // issue's bound (the conversion to the lidar frame is the same arithmetic).
            EXPECT_LT((a.p_map_lidar_m - b.p_map_lidar_m).norm(), 1e-9) << "scan " << k;
            EXPECT_LT(a.q_map_lidar.angularDistance(b.q_map_lidar), 1e-9) << "scan " << k;
        }
    }
}

TEST(PipelineMapper, IcpJumpsAtBoundariesWhereStretchDoesNot) {
    // With a biased accelerometer the IMU prior is wrong: ICP moves each scan rigidly, so its
    // first pose leaves the previous last pose (the paper's boundary jumps); Stretch does not.
    testing::SynthOptions o;
    o.accel_bias_after_start_mps2 = Eigen::Vector3d(0.3, -0.2, 0.0);
    const SynthLog log = testing::make_synth_log(o);
    const MapperRun icp = run_mapper(log, Method::kIcp, false);
    double max_jump = 0.0;
    for (std::size_t k = 1; k < icp.scans.size(); ++k)
        max_jump = std::max(max_jump,
                            (icp.scans[k - 1].states.back().p_map_lidar_m -
                             icp.scans[k].states.front().p_map_lidar_m)
                                .norm());
    std::printf("ICP largest boundary jump with a 0.36 m/s^2 accel bias: %.4f m\n", max_jump);
    EXPECT_GT(max_jump, 1e-3);
}

TEST(PipelineMapper, PerfectImuStretchAgreesWithIcp) {
    const MapperRun icp = run_mapper(perfect_log(), Method::kIcp, false);
    const MapperRun st = run_mapper(perfect_log(), Method::kStretch, false);
    ASSERT_EQ(icp.scans.size(), st.scans.size());
    double max_t = 0.0, max_r = 0.0;
    for (std::size_t k = 0; k < icp.scans.size(); ++k) {
        ASSERT_EQ(icp.scans[k].states.size(), st.scans[k].states.size());
        for (std::size_t i = 0; i < icp.scans[k].states.size(); ++i) {
            const LidarState& a = icp.scans[k].states[i];
            const LidarState& b = st.scans[k].states[i];
            ASSERT_EQ(a.t_s, b.t_s);
            max_t = std::max(max_t, (a.p_map_lidar_m - b.p_map_lidar_m).norm());
            max_r = std::max(max_r, a.q_map_lidar.angularDistance(b.q_map_lidar));
        }
    }
    std::printf("perfect IMU: Stretch vs ICP max difference %.2e m, %.2e rad over %zu scans\n",
                max_t,
                max_r,
                icp.scans.size());
    for (const MapperRun* r : {&icp, &st}) {
        double wt = 0.0, wr = 0.0;
        for (const auto& s : r->scans) {
            const RelErr e =
                relative_error(perfect_log(), r->scans.front().states.front(), s.states.back());
            wt = std::max(wt, e.trans_m);
            wr = std::max(wr, e.rot_rad);
        }
        std::printf("  %s against the truth: worst %.4f m %.4f deg\n",
                    r == &icp ? "icp" : "stretch",
                    wt,
                    wr * 180 / std::numbers::pi);
        // Each within its own registration noise of the truth (measured 0.6 cm / 0.25 deg for
        // ICP, 1.3 cm / 0.5 deg for Stretch, whose (t/T)^2 weights leave fewer effective points).
        EXPECT_LT(wt, 0.02);
        EXPECT_LT(wr, 0.75 * std::numbers::pi / 180.0);
    }
    // With a perfect IMU both priors are exact: what is left is each method's registration
    // noise (5 mm range quantisation, 0.15 m voxels, the map built from earlier scans),
    // accumulated over 29 scans. Measured 1.5 cm and 0.45 deg; bound 3 cm and 1 deg, the sum of
    // the two methods' bounds against the truth below.
    EXPECT_LT(max_t, 0.03);
    EXPECT_LT(max_r, 1.0 * std::numbers::pi / 180.0);
}

TEST(PipelineMapper, IcpRecoversKnownMotionDespiteABiasedImu) {
    // 2 s of constant rate (0.63 rad/s) and, after 0.5 s of acceleration, constant velocity
    // (1.04 m/s), in the walled yard. The accelerometer is biased by 0.36 m/s^2 after the
    // static start, so dead reckoning alone would be 0.5 * 0.36 * 2^2 = 0.72 m off at the end.
    testing::SynthOptions o;
    o.accel_bias_after_start_mps2 = Eigen::Vector3d(0.3, -0.2, 0.0);
    const SynthLog log = testing::make_synth_log(o);
    for (const Method m : {Method::kIcp, Method::kStretch}) {
        const MapperRun r = run_mapper(log, m, false);
        ASSERT_TRUE(r.ok);
        ASSERT_GE(r.scans.size(), 25U);
        EXPECT_EQ(r.totals.scans_failed, 0U);
        const LidarState& first = r.scans.front().states.front();
        RelErr worst;
        for (const auto& s : r.scans) {
            const RelErr e = relative_error(log, first, s.states.back());
            if (e.trans_m > worst.trans_m) worst = e;
            worst.rot_rad = std::max(worst.rot_rad, e.rot_rad);
        }
        const RelErr end = relative_error(log, first, r.scans.back().states.back());
        std::printf("%s: end error %.4f m %.4f deg after %.2f m; worst %.4f m %.4f deg\n",
                    method_name(m),
                    end.trans_m,
                    end.rot_rad * 180 / std::numbers::pi,
                    end.truth_trans_m,
                    worst.trans_m,
                    worst.rot_rad * 180 / std::numbers::pi);
        // 5 cm and 0.3 deg, 14 times below the 0.72 m of dead reckoning. Measured 3.0 cm for ICP
        // (the baseline never corrects the velocity, so each prior is ~6 cm off and the
        // Differential checker's 1 cm leaves part of it) and 0.2 cm for Stretch.
        EXPECT_LT(end.trans_m, 0.05);
        EXPECT_LT(end.rot_rad, 0.3 * std::numbers::pi / 180.0);
    }
}

TEST(PipelineMapper, StatesAreInTimeOrderAtTheImuRate) {
    const MapperRun r = run_mapper(perfect_log(), Method::kStretch, true);
    ASSERT_TRUE(r.ok);
    double prev = -1.0;
    std::size_t n = 0;
    for (const auto& s : r.scans) {
        for (std::size_t i = 0; i < s.states.size(); ++i) {
            if (i == 0 && prev >= 0.0)
                EXPECT_EQ(s.states[i].t_s, prev);
            else
                EXPECT_GT(s.states[i].t_s, prev);
            prev = s.states[i].t_s;
            ++n;
        }
        // 0.1 s scans at 100 Hz: 9 or 10 samples inside, plus the two ends.
        EXPECT_GE(s.states.size(), 10U);
        EXPECT_LE(s.states.size(), 12U);
    }
    EXPECT_GT(n, 10U * r.scans.size());
}

}  // namespace
}  // namespace tumble::pipeline
