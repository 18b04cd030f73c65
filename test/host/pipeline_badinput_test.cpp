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
    std::vector<LinkStream> links;
    std::vector<std::string> degraded;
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
    r.links = m.links();
    r.degraded = m.degraded_reasons();
    return r;
}

const LinkStream& link_of(const Result& r, const std::string& channel) {
    for (const auto& l : r.links)
        if (l.channel == channel) return l;
    ADD_FAILURE() << "no link stream " << channel;
    return r.links.front();
}

// Two runs gave the same trajectory, state for state.
void expect_same_trajectory(const Result& a, const Result& b) {
    ASSERT_EQ(a.scans.size(), b.scans.size());
    for (std::size_t k = 0; k < a.scans.size(); ++k) {
        ASSERT_EQ(a.scans[k].states.size(), b.scans[k].states.size()) << "scan " << k;
        for (std::size_t i = 0; i < a.scans[k].states.size(); ++i) {
            EXPECT_EQ(a.scans[k].states[i].t_s, b.scans[k].states[i].t_s);
            EXPECT_EQ(a.scans[k].states[i].p_map_lidar_m, b.scans[k].states[i].p_map_lidar_m);
        }
    }
}

// A calibration of another rig: another name and the IMU turned the other way (applied, it
// would wreck the map).
testing::SynthEvent foreign_calibration(const std::string& name, int64_t recv_ns) {
    rigspec::Rig other = testing::synth_rig();
    other.name = name;
    for (auto& s : other.sensors)
        if (s.name == "mti30")
            s.q_rig_sensor = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ());
    return testing::make_event(
        recv_ns, channels::kCalibration, rigspec::to_message(other, recv_ns));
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
                testing::put_mti30_frame(m);  // the device sent it so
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

TEST(PipelineBadInput, DamagedImuMessageIsDropped) {
    // One sample's gyro changed after rigd (its frame still says the old value), another's frame
    // byte flipped: each costs that sample alone.
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel != channels::kImuMti30) return true;
        ++n;
        if (n == 90)
            return rewrite<rig::imu_sample_t>(e,
                                              [](rig::imu_sample_t& m) { m.gyro_radps[0] += 1; });
        if (n == 91)
            return rewrite<rig::imu_sample_t>(e, [](rig::imu_sample_t& m) { m.raw[20] ^= 0x01; });
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.totals.imu_damaged, 2U);
    EXPECT_EQ(r.warnings.at("imu-integrity"), 2U);
    EXPECT_TRUE(r.has_line("a field differs from the frame"));
    EXPECT_TRUE(r.has_line("the frame does not verify"));
    EXPECT_EQ(r.totals.imu_unchecked, 0U);
    EXPECT_FALSE(r.degraded.empty());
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

TEST(PipelineBadInput, LinkLossIsCountedBySequence) {
    // Every 37th IMU sample and every 53rd MSOP datagram lost on the link: rigd's sequence
    // numbers say how many, the run is degraded and says so, and mapping goes on.
    testing::SynthOptions o = short_run();
    int n_imu = 0, n_msop = 0, lost_imu = 0, lost_msop = 0;
    o.edit = [&](testing::SynthEvent& e) {
        if (e.channel == channels::kImuMti30 && ++n_imu % 37 == 0) return ++lost_imu, false;
        if (e.channel == channels::kRs16Msop && ++n_msop % 53 == 0) return ++lost_msop, false;
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    ASSERT_GT(lost_imu, 2);
    const LinkStream& imu = link_of(r, channels::kImuMti30);
    const LinkStream& msop = link_of(r, channels::kRs16Msop);
    EXPECT_EQ(imu.seq.missing(), static_cast<uint64_t>(lost_imu));
    EXPECT_EQ(msop.seq.missing(), static_cast<uint64_t>(lost_msop));
    EXPECT_EQ(imu.seq.gap_count(), static_cast<uint64_t>(lost_imu));
    EXPECT_EQ(r.warnings.at("link-gap"), static_cast<uint64_t>(lost_imu + lost_msop));
    EXPECT_NEAR(imu.seq.missing_share(), 1.0 / 37.0, 0.01);
    ASSERT_FALSE(r.degraded.empty());
    EXPECT_NE(r.degraded.front().find("messages missing by rigd's seq"), std::string::npos)
        << r.degraded.front();
    EXPECT_GE(r.scans.size(), 12U);
    expect_continuous(r);
    // The scans say what they miss, the link's losses with the lidar's: all but those before
    // the first whole scan (the partial rotation dropped) and after the last.
    uint64_t in_scans = 0;
    for (const ScanReport& s : r.scans) in_scans += s.missing_packets;
    EXPECT_LE(in_scans, static_cast<uint64_t>(lost_msop));
    EXPECT_GE(in_scans, static_cast<uint64_t>(lost_msop) - 3);
}

TEST(PipelineBadInput, CleanRunIsNotDegraded) {
    const Result r = run(testing::make_synth_log(short_run()));
    EXPECT_TRUE(r.degraded.empty()) << r.degraded.front();
    for (const auto& l : r.links) {
        EXPECT_EQ(l.seq.missing(), 0U) << l.channel;
        EXPECT_GT(l.seq.received(), 0U) << l.channel;
    }
}

TEST(PipelineBadInput, ForeignCalibrationBeforeTheRigsIsIgnored) {
    // Bound to the rig by name ([mapper] rig), another rig's calibration that comes first is
    // counted and never applied: the trajectory is the clean run's.
    const Result clean = run(testing::make_synth_log(short_run()));
    testing::SynthLog log = testing::make_synth_log(short_run());
    log.events.insert(log.events.begin(),
                      foreign_calibration("other-cage", testing::kSynthStartNs - 1000));
    MapperConfig cfg;
    cfg.bind_rig = testing::synth_rig().name;
    const Result r = run(log, cfg);
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.totals.calibration_foreign, 1U);
    EXPECT_EQ(r.warnings.at("foreign-calibration"), 1U);
    EXPECT_TRUE(r.has_line("other-cage"));
    EXPECT_NE(r.totals.rig_identity.find(testing::synth_rig().name), std::string::npos);
    expect_same_trajectory(clean, r);
    // Unbound, the first calibration is taken: the foreign one, and the trajectory changes.
    const Result unbound = run(log);
    EXPECT_EQ(unbound.totals.calibration_foreign, 1U);  // the rig's own is now the foreign one
    EXPECT_NE(unbound.totals.rig_identity.find("other-cage"), std::string::npos);
    ASSERT_FALSE(unbound.scans.empty());
    EXPECT_NE(unbound.scans.back().states.back().p_map_lidar_m,
              clean.scans.back().states.back().p_map_lidar_m);
}

TEST(PipelineBadInput, ForeignCalibrationAfterTheRigsIsIgnored) {
    const Result clean = run(testing::make_synth_log(short_run()));
    testing::SynthLog log = testing::make_synth_log(short_run());
    log.events.insert(log.events.begin() + static_cast<std::ptrdiff_t>(log.events.size() / 2),
                      foreign_calibration("other-cage", log.events[log.events.size() / 2].recv_ns));
    const Result r = run(log);
    EXPECT_EQ(r.totals.calibration_foreign, 1U);
    EXPECT_EQ(r.warnings.at("foreign-calibration"), 1U);
    expect_same_trajectory(clean, r);
}

TEST(PipelineBadInput, FarImuTimeCostsOneSample) {
    // One IMU time 40681 s ahead (a foreign or damaged message): held, then dropped when the
    // stream goes on from where it was; no time-backwards for what follows.
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kImuMti30 && ++n == 70) {
            return rewrite<rig::imu_sample_t>(
                e, [](rig::imu_sample_t& m) { m.t_ns += 40'681'000'000'000LL; });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.totals.far_time_dropped, 1U);
    EXPECT_EQ(r.warnings.at("far-time"), 1U);
    EXPECT_EQ(r.warnings.count("time-backwards"), 0U);
    EXPECT_LT(r.totals.last_data_s - r.totals.first_data_s, 2.0);
    EXPECT_GE(r.scans.size(), 12U);
    expect_continuous(r);
}

TEST(PipelineBadInput, FarLidarTimeCostsOnePacket) {
    testing::SynthOptions o = short_run();
    int n = 0;
    o.edit = [&n](testing::SynthEvent& e) {
        if (e.channel == channels::kRs16Msop && ++n == 700) {
            return rewrite<rig::lidar_packet_t>(
                e, [](rig::lidar_packet_t& m) { m.t_ns += 40'681'000'000'000LL; });
        }
        return true;
    };
    const Result r = run(testing::make_synth_log(o));
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.totals.far_time_dropped, 1U);
    EXPECT_EQ(r.warnings.count("time-backwards"), 0U);
    EXPECT_LT(r.totals.last_data_s - r.totals.first_data_s, 2.0);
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
