// Bad input to the mapper (docs/rigmap.md "Bad input"): each case gives its warning naming
// what and when, and no crash; the mapper keeps mapping what it can.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pipeline/mapper.hpp"
#include "pipeline_synth.hpp"

namespace tumble::pipeline {
namespace {

struct Result {
    std::vector<ScanReport> scans;
    std::map<std::string, uint64_t> warnings;
    std::vector<std::string> lines;
    MapperTotals totals;
    bool ok = false;
    bool has_line(const std::string& needle) const {
        for (const auto& l : lines)
            if (l.find(needle) != std::string::npos) return true;
        return false;
    }
};

Result run(const testing::SynthLog& log, MapperConfig cfg = {}) {
    cfg.method = Method::kIcp;  // the cheaper method: these tests are about the input
    Result r;
    Diagnostics diag([&r](std::string_view l) { r.lines.emplace_back(l); });
    Mapper m(cfg, RigOverrides{}, diag);
    m.set_scan_callback([&r](const ScanReport& s) { r.scans.push_back(s); });
    int64_t n = 0;
    for (const auto& e : log.events) m.on_event(e.channel, e.data, n++, e.recv_ns / 1000);
    r.ok = m.finish();
    r.warnings = diag.counts();
    r.totals = m.totals();
    return r;
}

testing::SynthOptions short_run() {
    testing::SynthOptions o;
    o.duration_s = 1.6;  // 1 s static, 0.6 s moving: 13 scans
    return o;
}

template <class Msg>
bool rewrite(testing::SynthEvent& e, const std::function<void(Msg&)>& f) {
    Msg m{};
    m.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
    f(m);
    e = testing::make_event(e.recv_ns, e.channel, m);
    return true;
}

void expect_continuous(const Result& r) {
    for (std::size_t k = 1; k < r.scans.size(); ++k)
        EXPECT_EQ(r.scans[k - 1].states.back().t_s, r.scans[k].states.front().t_s);
}

TEST(PipelineBadInput, CleanRunHasNoWarnings) {
    const Result r = run(testing::make_synth_log(short_run()));
    EXPECT_TRUE(r.ok);
    EXPECT_TRUE(r.warnings.empty()) << (r.lines.empty() ? "" : r.lines.front());
    EXPECT_GE(r.scans.size(), 12U);
}

TEST(PipelineBadInput, CorruptedMsopIsDroppedWithAWarning) {
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kRs16Msop && ++n % 100 == 50) {
            return rewrite<rig::lidar_packet_t>(e,
                                                [](rig::lidar_packet_t& m) { m.data[0] ^= 0xFF; });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_GE(r.warnings.at("bad-packet"), 10U);
    EXPECT_TRUE(r.has_line("channel RS16_MSOP event")) << r.lines.front();
    EXPECT_TRUE(r.has_line("bad magic") || r.has_line("magic"));
    EXPECT_GE(r.scans.size(), 12U);
}

TEST(PipelineBadInput, UndecodableMessageIsDropped) {
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kImuMti30 && ++n == 40) e.data.resize(10);  // truncated message
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("decode"), 1U);
    EXPECT_TRUE(r.has_line("cannot decode rig.imu_sample_t"));
}

TEST(PipelineBadInput, NanImuSampleIsDropped) {
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kImuMti30 && ++n == 120) {
            return rewrite<rig::imu_sample_t>(e, [](rig::imu_sample_t& m) {
                m.gyro_radps[1] = std::numeric_limits<double>::quiet_NaN();
            });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("non-finite"), 1U);
    EXPECT_TRUE(r.has_line("channel IMU_MTI30 event")) << r.lines.front();
    expect_continuous(r);
}

TEST(PipelineBadInput, ImuTimeGoingBackwardsIsDropped) {
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kImuMti30 && ++n == 130) {
            return rewrite<rig::imu_sample_t>(e,
                                              [](rig::imu_sample_t& m) { m.t_ns -= 50'000'000; });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("time-backwards"), 1U);
    EXPECT_TRUE(r.has_line("IMU time not after"));
}

TEST(PipelineBadInput, LidarTimeGoingBackwardsIsDropped) {
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kRs16Msop && ++n == 900) {
            return rewrite<rig::lidar_packet_t>(
                e, [](rig::lidar_packet_t& m) { m.t_ns -= 300'000'000; });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("time-backwards"), 1U);
    EXPECT_TRUE(r.has_line("packet time earlier"));
}

TEST(PipelineBadInput, ImuGapIsWarnedAndBridged) {
    testing::SynthOptions o = short_run();
    o.edit = [](testing::SynthEvent& e) {
        if (e.channel != channels::kImuMti30) return true;
        const double t = static_cast<double>(e.recv_ns - testing::kSynthStartNs) * 1e-9;
        return !(t > 1.2 && t < 1.35);  // 150 ms without samples while moving
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("imu-gap"), 1U);
    EXPECT_TRUE(r.has_line("without IMU samples"));
    EXPECT_GE(r.scans.size(), 12U);
    expect_continuous(r);
}

TEST(PipelineBadInput, EmptyScanKeepsTheTrajectoryGoing) {
    testing::SynthOptions o = short_run();
    o.edit = [](testing::SynthEvent& e) {
        if (e.channel != channels::kRs16Msop) return true;
        const double t = static_cast<double>(e.recv_ns - testing::kSynthStartNs) * 1e-9;
        if (t > 1.21 && t < 1.42) {  // two rotations with no return at all
            return rewrite<rig::lidar_packet_t>(e, [](rig::lidar_packet_t& m) {
                for (std::size_t b = 0; b < 12; ++b)
                    for (std::size_t i = 0; i < 96; ++i) m.data[42 + b * 100 + 4 + i] = 0;
            });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_GE(r.warnings.at("empty-scan"), 1U);
    EXPECT_TRUE(r.has_line("points after the filters"));
    expect_continuous(r);
    EXPECT_GE(r.scans.size(), 12U);
}

TEST(PipelineBadInput, MissingCalibrationUsesTheDefaultRig) {
    testing::SynthOptions o = short_run();
    o.calibration = false;
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("missing-channel"), 1U);
    EXPECT_TRUE(r.has_line("no RIG_CALIBRATION"));
    EXPECT_EQ(r.totals.rig_source, "default");
}

TEST(PipelineBadInput, MissingDifopUsesNominalAngles) {
    testing::SynthOptions o = short_run();
    o.difop = false;
    MapperConfig cfg;
    const Result r = run(testing::make_synth_log(o), cfg);
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.warnings.at("missing-channel"), 1U);
    EXPECT_TRUE(r.has_line("no RS16_DIFOP"));
}

TEST(PipelineBadInput, MissingImuIsAClearError) {
    testing::SynthOptions o = short_run();
    o.edit = [](testing::SynthEvent& e) { return e.channel != channels::kImuMti30; };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(r.has_line("no IMU_MTI30 events"));
    EXPECT_TRUE(r.scans.empty());
}

TEST(PipelineBadInput, MissingLidarIsAClearError) {
    testing::SynthOptions o = short_run();
    o.edit = [](testing::SynthEvent& e) { return e.channel != channels::kRs16Msop; };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(r.has_line("no RS16_MSOP events"));
}

TEST(PipelineBadInput, RecvOnlyTimesStillMap) {
    // No t_ns anywhere: lidar packets timed by recv_ns - 1.332 ms, IMU by recv_ns minus the
    // 54-byte frame at 115200 baud; the synthetic receive stamps follow exactly those floors.
    testing::SynthOptions o = short_run();
    o.lidar_t_ns = false;
    o.imu_t_ns = false;
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_TRUE(r.warnings.empty()) << (r.lines.empty() ? "" : r.lines.front());
    EXPECT_GT(r.totals.msop_from_recv, 1000U);
    EXPECT_GE(r.scans.size(), 12U);
}

TEST(PipelineBadInput, BadConfigNamesTheKey) {
    MapperConfig cfg;
    RigOverrides rig;
    const auto errs = parse_config(
        "[mapper]\nregistration = \"fast\"\n[filters]\nvoxel_leef_m = 0.2\n", "x.toml", cfg, rig);
    ASSERT_EQ(errs.size(), 2U);
    EXPECT_NE(errs[0].find("mapper.registration"), std::string::npos) << errs[0];
    EXPECT_NE(errs[1].find("voxel_leef_m"), std::string::npos) << errs[1];
    const auto ok = parse_config(
        "[mapper]\nregistration = \"icp\"\nsaave = false\n[rig]\n"
        "cage_min_lidar_m = [-1, -1, -1]\n",
        "y.toml",
        cfg,
        rig);
    EXPECT_TRUE(ok.empty());
    EXPECT_EQ(cfg.method, Method::kIcp);
    EXPECT_FALSE(cfg.saave);
    ASSERT_TRUE(rig.any());
    rigspec::Rig applied = rigspec::default_rig();
    rig.apply(applied);
    EXPECT_EQ(applied.cage_min_lidar_m.x(), -1.0);
    EXPECT_EQ(applied.cage_max_lidar_m, rigspec::default_rig().cage_max_lidar_m);
}

}  // namespace
}  // namespace tumble::pipeline
