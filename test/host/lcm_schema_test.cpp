// Schema versions of the messages (docs/lcm.md "Schema versions"): a log of schema 1 (a real
// file cut from an old rigsim log, test/data/lcm/README.md) still decodes and is upgraded; a
// schema-2 calibration carries every rig field through; rigd's continuity verdict in a
// lidar_packet_t is what the scan assembler counts, and without one it applies the rule itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/lcm_log.hpp"
#include "lcm/channels.hpp"
#include "lcm/schema.hpp"
#include "pipeline/scan_assembler.hpp"
#include "rig/calibration_v1_t.hpp"
#include "rig/lidar_packet_v1_t.hpp"
#include "rig/rig_lcm.hpp"

namespace {

using namespace tumble;

const std::string kSchema1Log = std::string(TUMBLE_TEST_DATA) + "/lcm/schema1_tigs_seed4.lcm";

std::vector<uint8_t> encode(const rig::calibration_t& m) {
    std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
}

std::vector<io::LogEvent> events(const std::string& channel) {
    io::LogReader r;
    EXPECT_TRUE(r.open(kSchema1Log));
    std::vector<io::LogEvent> out;
    io::LogEvent e;
    while (r.next(e))
        if (e.channel == channel) out.push_back(e);
    return out;
}

TEST(LcmSchema, OldTypesKeepTheOldFingerprints) {
    // The fingerprints of calibration_t and lidar_packet_t as commit 4c594fe generated them.
    EXPECT_EQ(rig::calibration_v1_t::getHash(), static_cast<int64_t>(0x3b2a04a459d5c31dULL));
    EXPECT_EQ(rig::lidar_packet_v1_t::getHash(), static_cast<int64_t>(0x0614ea06703b5fcbULL));
    EXPECT_NE(rig::calibration_t::getHash(), rig::calibration_v1_t::getHash());
    EXPECT_NE(rig::lidar_packet_t::getHash(), rig::lidar_packet_v1_t::getHash());
}

TEST(LcmSchema, Schema1CalibrationIsUpgraded) {
    const auto cal = events(channels::kCalibration);
    ASSERT_EQ(cal.size(), 1u);
    rig::calibration_t m{};
    ASSERT_EQ(lcmmsg::decode_calibration(cal[0].data, m), 1);
    EXPECT_EQ(m.schema, 1);
    EXPECT_EQ(m.lidar_model, "rs16");
    EXPECT_EQ(m.num_beams, 0);
    ASSERT_EQ(m.num_imus, 2);
    for (const auto& imu : m.imus) {
        EXPECT_EQ(imu.gyro_correction[0], 1.0);
        EXPECT_EQ(imu.gyro_correction[1], 0.0);
        EXPECT_EQ(imu.accel_correction[8], 1.0);
        EXPECT_EQ(imu.gyro_bias_source, 0);
        EXPECT_TRUE(std::isnan(imu.gyro_bias_temperature_c));
    }
    rigspec::Rig r;
    EXPECT_TRUE(rigspec::from_message(m, r).empty());
    EXPECT_EQ(r.lidar_model, "rs16");
    EXPECT_TRUE(r.imu("mti30")->gyro_correction.isIdentity(0.0));
    EXPECT_EQ(r.imu("mti30")->gyro_bias.source, rigspec::GyroBias::Source::kNone);
    // The same message under the new type is refused: the fingerprint guards the layout.
    rig::calibration_t strict{};
    EXPECT_LT(strict.decode(cal[0].data.data(), 0, static_cast<int>(cal[0].data.size())), 0);
}

TEST(LcmSchema, Schema2CalibrationCarriesEveryRigField) {
    rigspec::Rig r = rigspec::default_rig();
    r.com_sigma_m = {0.01, 0.005, 0.01};
    r.sensors[0].serial = "RS16-1234";
    r.beam_elevation_deg.assign(rigspec::kLidarBeams, 0.0);
    r.beam_range_offset_m.assign(rigspec::kLidarBeams, 0.0);
    for (size_t i = 0; i < rigspec::kLidarBeams; ++i) {
        r.beam_elevation_deg[i] = -15.0 + 2.0 * static_cast<double>(i) + 0.01;
        r.beam_range_offset_m[i] = 0.001 * static_cast<double>(i);
    }
    rigspec::ImuCalib& mti = r.imus[0];
    mti.gyro_correction << 1.001, 0.002, 0.0, -0.002, 0.999, 0.001, 0.0, 0.0, 1.0;
    mti.gyro_bias.source = rigspec::GyroBias::Source::kStillEstimate;
    mti.gyro_bias.mono_ns = 123456789;
    mti.gyro_bias.radps = {0.001, -0.002, 0.003};
    mti.gyro_bias.sigma_radps = {1e-4, 1e-4, 2e-4};
    mti.gyro_bias.temperature_c = 31.5;

    rig::calibration_t m{};
    ASSERT_EQ(lcmmsg::decode_calibration(encode(rigspec::to_message(r, 7)), m), 2);
    EXPECT_EQ(m.schema, lcmmsg::kCalibrationSchema);
    rigspec::Rig back;
    ASSERT_TRUE(rigspec::from_message(m, back).empty());
    EXPECT_EQ(back.com_sigma_m, r.com_sigma_m);
    EXPECT_EQ(back.sensors[0].serial, "RS16-1234");
    EXPECT_EQ(back.beam_elevation_deg, r.beam_elevation_deg);
    EXPECT_EQ(back.beam_range_offset_m, r.beam_range_offset_m);
    EXPECT_EQ(back.imus[0].gyro_correction, mti.gyro_correction);
    EXPECT_EQ(back.imus[0].gyro_bias.source, rigspec::GyroBias::Source::kStillEstimate);
    EXPECT_EQ(back.imus[0].gyro_bias.mono_ns, 123456789);
    EXPECT_EQ(back.imus[0].gyro_bias.radps, mti.gyro_bias.radps);
    EXPECT_EQ(back.imus[0].gyro_bias.temperature_c, 31.5);
    EXPECT_EQ(back.imus[1].gyro_bias.source, rigspec::GyroBias::Source::kNone);
}

TEST(LcmSchema, ContinuityVerdictIsReadOrLeftToTheReader) {
    rig::lidar_packet_t m{};
    m.continuity = lcmmsg::kContinuityNotJudged;
    EXPECT_FALSE(lcmmsg::judged_continuity(m));
    m.continuity = static_cast<int8_t>(rs16::Continuity::kGap);
    m.missing_before = 3;
    ASSERT_TRUE(lcmmsg::judged_continuity(m));
    EXPECT_EQ(lcmmsg::judged_continuity(m)->missing, 3u);
    m.continuity = 9;
    EXPECT_FALSE(lcmmsg::judged_continuity(m));
    m.continuity = static_cast<int8_t>(rs16::Continuity::kGap);
    m.missing_before = -1;
    EXPECT_FALSE(lcmmsg::judged_continuity(m));
}

// Feeds the log's MSOP (schema 1) to a scan assembler, each packet's verdict set by `judge`.
template <typename Judge>
uint64_t missing_found(Judge judge) {
    pipeline::ScanAssembler a;
    pipeline::RawScan done;
    int index = 0;
    for (const io::LogEvent& e : events(channels::kRs16Msop)) {
        rig::lidar_packet_t m{};
        EXPECT_EQ(lcmmsg::decode_lidar_packet(e.data, m), 1);
        EXPECT_EQ(m.continuity, lcmmsg::kContinuityNotJudged);
        judge(index++, m);
        bool completed = false;
        EXPECT_EQ(a.add({m.data, m.t_ns, m.recv_ns, lcmmsg::judged_continuity(m)}, done, completed),
                  pipeline::PacketStatus::kOk);
    }
    EXPECT_EQ(index, 40);
    return a.missing_packets();
}

TEST(LcmSchema, AssemblerCountsRigdsVerdictOrItsOwn) {
    // Schema 1: no verdict; the assembler finds the one packet the file lacks (after the 20th).
    EXPECT_EQ(missing_found([](int, rig::lidar_packet_t&) {}), 1u);
    // Schema 2: rigd's verdict decides, even where the header times say otherwise.
    EXPECT_EQ(missing_found([](int i, rig::lidar_packet_t& m) {
                  m.continuity = static_cast<int8_t>(i == 0   ? rs16::Continuity::kFirst
                                                     : i == 7 ? rs16::Continuity::kGap
                                                              : rs16::Continuity::kNext);
                  m.missing_before = i == 7 ? 4 : 0;
              }),
              4u);
}

}  // namespace

namespace {

// The 384 points (valid or not) of the fixture's first MSOP, decoded with the model a scan
// assembler holds after the beam calibration and then the log's DIFOP (which must not undo it).
std::vector<tumble::rs16::Point> points(const std::vector<double>& elevation_deg,
                                        const std::vector<double>& offset_m) {
    using namespace tumble;
    pipeline::ScanAssembler a;
    EXPECT_TRUE(a.set_beam_calibration(elevation_deg, offset_m));
    rig::lidar_packet_t difop{}, msop{};
    EXPECT_EQ(lcmmsg::decode_lidar_packet(events(channels::kRs16Difop).at(0).data, difop), 1);
    EXPECT_EQ(lcmmsg::decode_lidar_packet(events(channels::kRs16Msop).at(0).data, msop), 1);
    rs16::Difop d;
    EXPECT_EQ(rs16::decode_difop(difop.data, d), rs16::DecodeStatus::kOk);
    a.set_difop(d);
    rs16::MsopRaw raw{};
    EXPECT_EQ(rs16::decode_msop(msop.data, raw), rs16::DecodeStatus::kOk);
    rs16::MsopPoints pts{};
    rs16::convert_msop(raw, a.model(), pts);
    return {pts.points.begin(), pts.points.end()};
}

TEST(LcmSchema, BeamCalibrationMovesEveryPoint) {
    const auto plain = points({}, {});
    const auto valid = std::count_if(plain.begin(), plain.end(), [](auto& p) { return p.valid; });
    ASSERT_GT(valid, 100);
    // All beams level: every point lies in the sensor's horizontal plane (z = the receiver's
    // fixed offset, docs/protocols/rs16.md §1.5).
    const auto level = points(std::vector<double>(16, 0.0), {});
    const auto first = std::find_if(level.begin(), level.end(), [](auto& p) { return p.valid; });
    ASSERT_NE(first, level.end());
    for (const auto& p : level) {
        if (p.valid) {
            EXPECT_NEAR(p.z_m, first->z_m, 1e-12);
        }
    }
    // The DIFOP's own angles again and every range 0.1 m longer: each point moves 0.1 m along
    // its own beam.
    tumble::pipeline::ScanAssembler with_difop;
    rig::lidar_packet_t difop{};
    ASSERT_EQ(
        tumble::lcmmsg::decode_lidar_packet(events(tumble::channels::kRs16Difop).at(0).data, difop),
        1);
    tumble::rs16::Difop d;
    ASSERT_EQ(tumble::rs16::decode_difop(difop.data, d), tumble::rs16::DecodeStatus::kOk);
    with_difop.set_difop(d);
    const auto& own = with_difop.model().angles.elevation_deg;
    const auto longer =
        points(std::vector<double>(own.begin(), own.end()), std::vector<double>(16, 0.1));
    for (size_t i = 0; i < longer.size(); ++i) {
        if (!plain[i].valid) continue;  // a short return may become valid 0.1 m further out
        EXPECT_TRUE(longer[i].valid);
        const Eigen::Vector3d a(plain[i].x_m, plain[i].y_m, plain[i].z_m);
        const Eigen::Vector3d b(longer[i].x_m, longer[i].y_m, longer[i].z_m);
        EXPECT_NEAR((b - a).norm(), 0.1, 1e-9);
        EXPECT_NEAR(longer[i].range_m - plain[i].range_m, 0.1, 1e-12);
    }
    // A wrong-sized table is refused.
    tumble::pipeline::ScanAssembler a;
    EXPECT_FALSE(a.set_beam_calibration(std::vector<double>(15, 0.0), {}));
}

}  // namespace

namespace {

// rigmap as a user runs it on the schema-1 log: its summary names the schema it read and the
// packet its own rule found missing (too short a log to map: no scan completes).
TEST(LcmSchema, RigmapReadsASchema1Log) {
    const auto out =
        std::filesystem::temp_directory_path() /
        ("tumble_schema1_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
    std::filesystem::remove_all(out);
    const std::string cmd = std::string(TUMBLE_BINARY_DIR) + "/host/app/rigmap " + kSchema1Log +
                            " --out " + out.string() + " >/dev/null 2>&1";
    ASSERT_NE(std::system(cmd.c_str()), -1);
    std::ifstream f(out / "summary.json");
    ASSERT_TRUE(f.good());
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string js = ss.str();
    EXPECT_NE(js.find("\"calibration_schema\": 1"), std::string::npos) << js;
    EXPECT_NE(js.find("\"missing_packets\": 1,"), std::string::npos) << js;
    std::filesystem::remove_all(out);
}

}  // namespace
