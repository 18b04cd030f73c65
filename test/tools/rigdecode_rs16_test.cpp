// rigdecode rs16 run as a user runs it, on a pcap the library writes: exit codes, counts, and
// printed points equal to the library's.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "pcap/pcap.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"
#include "rs16/ucwp.hpp"

namespace {

// Per process: CTest runs the cases of this file in parallel processes.
std::string tmp_dir() { return ::testing::TempDir() + "rd_" + std::to_string(::getpid()) + "_"; }

using namespace tumble;
using namespace tumble::rs16;

const std::string kRigdecode = TUMBLE_BINARY_DIR "/tools/rigdecode/rigdecode";
constexpr int64_t kT0 = 1709294400LL * 1000000000LL;

struct ToolRun {
    int rc = -1;
    std::string out, err;
};

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

ToolRun rigdecode(const std::string& args) {
    const std::string dir = tmp_dir();
    const std::string o = dir + "rd_rs16.out", e = dir + "rd_rs16.err";
    const int st = std::system((kRigdecode + " " + args + " >" + o + " 2>" + e).c_str());
    ToolRun r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
}

void write_file(const std::string& path, const std::vector<uint8_t>& b) {
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// One JSON line (rigdecode's output), parsed; a line that is not JSON fails the test.
nlohmann::json parsed(const std::string& line) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << line;
    return j;
}

// Integer or double value of "key" in a flat JSON line.
double field(const std::string& line, const std::string& key) {
    const auto j = parsed(line);
    EXPECT_TRUE(j.contains(key) && j[key].is_number()) << key << " in " << line;
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : -1;
}

// The text of a string or the JSON text of another value ("true") of "key".
std::string text(const std::string& line, const std::string& key) {
    const auto j = parsed(line);
    EXPECT_TRUE(j.contains(key)) << key << " in " << line;
    if (!j.contains(key)) return "";
    return j[key].is_string() ? j[key].get<std::string>() : j[key].dump();
}

std::vector<std::string> lines(const std::string& s) {
    std::vector<std::string> v;
    std::istringstream in(s);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
}

Difop test_difop() {
    Difop d;
    d.top_frm = {0x06, 0x00, 0x00, 0x00, 0xA0};  // 1 cm (§1.3 rule)
    std::array<double, 16> deg{};
    for (size_t i = 0; i < 16; ++i)
        deg[i] = (i < 8 ? -1.0 : 1.0) * (15.0 - 2.0 * static_cast<double>(i % 8)) + 0.0123;
    d.vert_angle_raw = vert_angles_to_raw(deg);
    return d;
}

MsopRaw test_msop(int k) {
    MsopBuildInput in;
    in.header_utc_ns = kT0 + k * 1332000LL;
    in.start_azimuth_cdeg = 35000 + 480.0 * k;
    in.range_resolution_m = 0.01;
    for (size_t f = 0; f < 24; ++f)
        for (size_t l = 0; l < 16; ++l)
            in.range_m[f][l] = 3.0 + 0.5 * static_cast<double>(l) + 0.01 * static_cast<double>(f);
    return build_msop(in);
}

class RigdecodeRs16 : public ::testing::Test {
  protected:
    void SetUp() override {
        pcap::Writer w(pcap::TimeResolution::kNano);
        std::array<uint8_t, kPacketBytes> b{};
        pcap::UdpFrameSpec difop_spec;
        difop_spec.src_port = difop_spec.dst_port = kDifopPort;
        encode_difop(test_difop(), b);
        w.append_udp(kT0 - 1000000, difop_spec, b);
        pcap::UdpFrameSpec msop_spec;
        for (int k : {0, 1, 2, 4}) {  // packet 3 lost: one gap
            encode_msop(test_msop(k), b);
            w.append_udp(kT0 + k * 1332000LL + 1332000 + 500, msop_spec, b);
        }
        encode_msop(test_msop(5), b);
        b[1247] = 0xFE;  // bad tail
        w.append_udp(kT0 + 9000000, msop_spec, b);
        const std::vector<uint8_t> other(100, 0x42);
        pcap::UdpFrameSpec other_spec;
        other_spec.dst_port = 5000;
        w.append_udp(kT0 + 9100000, other_spec, other);
        std::vector<uint8_t> arp(60, 0);
        arp[12] = 0x08;
        arp[13] = 0x06;
        w.append(kT0 + 9200000, arp);
        const auto u = ucwp_from_difop(test_difop(), 1200);
        encode_ucwp(*u, b);
        w.append_udp(kT0 + 9300000, difop_spec, b);
        path_ = tmp_dir() + "rd_rs16.pcap";
        write_file(path_, w.bytes());
    }
    std::string path_;
};

TEST_F(RigdecodeRs16, CountsAndPacketLines) {
    const ToolRun r = rigdecode("rs16 " + path_);
    ASSERT_EQ(r.rc, 0) << r.err;
    const auto out = lines(r.out);
    ASSERT_EQ(out.size(), 7u) << r.out;  // difop, 4 msop, bad msop, ucwp
    EXPECT_EQ(text(out[0], "type"), "difop");
    EXPECT_EQ(text(out[0], "src"), "192.168.1.200:7788") << out[0];
    EXPECT_DOUBLE_EQ(field(out[0], "resolution_m"), 0.01);
    EXPECT_EQ(text(out[0], "angles_flashed"), "true");
    EXPECT_EQ(text(out[1], "header_time"), "2024-03-01T12:00:00.000000Z") << out[1];
    EXPECT_EQ(field(out[1], "recv_ns"), static_cast<double>(kT0 + 1332000 + 500));
    EXPECT_DOUBLE_EQ(field(out[1], "first_azimuth_deg"), 350.0);
    EXPECT_EQ(field(out[1], "points"), 384);
    EXPECT_EQ(field(out[4], "missing_before"), 1);
    EXPECT_EQ(text(out[5], "error"), "bad tail") << out[5];
    EXPECT_EQ(text(out[6], "type"), "ucwp");
    EXPECT_EQ(field(out[6], "rpm"), 1200);
    const std::string sum = lines(r.err).back();
    EXPECT_EQ(field(sum, "frames"), 6);
    EXPECT_EQ(field(sum, "msop"), 4);
    EXPECT_EQ(field(sum, "difop"), 1);
    EXPECT_EQ(field(sum, "ucwp"), 1);
    EXPECT_EQ(field(sum, "non_rs16"), 1);
    EXPECT_EQ(field(sum, "non_udp"), 1);
    EXPECT_EQ(field(sum, "checksum_errors"), 1);
    EXPECT_EQ(field(sum, "resync_bytes"), 0);
    EXPECT_EQ(field(sum, "points"), 4 * 384);
    EXPECT_EQ(field(sum, "gaps"), 1);
}

TEST_F(RigdecodeRs16, PrintedPointsEqualTheLibrary) {
    const ToolRun r = rigdecode("rs16 " + path_ + " --points");
    ASSERT_EQ(r.rc, 0) << r.err;
    const auto out = lines(r.out);
    ASSERT_EQ(out.size(), 1u + 4 * 384 + 2);  // difop + points + bad msop + ucwp
    // The library decodes packet 1 with the DIFOP's model: compare its point 77 exactly
    // (the line has a round-trip form, so parsing gives the same double back).
    MsopPoints pts;
    const Difop d = test_difop();
    convert_msop(test_msop(1), make_sensor_model({}, &d), pts);
    const Point& p = pts.points[77];
    const std::string& l = out[1 + 384 + 77];
    EXPECT_EQ(field(l, "x"), p.x_m) << l;
    EXPECT_EQ(field(l, "y"), p.y_m);
    EXPECT_EQ(field(l, "z"), p.z_m);
    EXPECT_EQ(field(l, "range_m"), p.range_m);
    EXPECT_EQ(field(l, "azimuth_deg"), p.azimuth_deg);
    EXPECT_EQ(field(l, "laser"), p.laser);
    EXPECT_EQ(field(l, "ring"), p.ring);
    EXPECT_EQ(field(l, "t_ns"), static_cast<double>(kT0 + 1332000 + p.time_offset_ns));
}

TEST(RigdecodeRs16Errors, ExitCodes) {
    const std::string dir = tmp_dir();
    EXPECT_EQ(rigdecode("rs16 " + dir + "does_not_exist.pcap").rc, 2);  // bad input
    write_file(dir + "rd_empty.pcap", {});
    EXPECT_EQ(rigdecode("rs16 " + dir + "rd_empty.pcap").rc, 2);
    write_file(dir + "rd_text.pcap", {'h', 'e', 'l', 'l', 'o', '\n'});
    const ToolRun r = rigdecode("rs16 " + dir + "rd_text.pcap");
    EXPECT_EQ(r.rc, 2);
    EXPECT_NE(r.err.find("not a pcap"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("at byte 0"), std::string::npos) << r.err;
}

TEST(RigdecodeRs16Errors, TruncatedFileWarnsAndKeepsRecords) {
    pcap::Writer w;
    std::array<uint8_t, kPacketBytes> b{};
    encode_msop(test_msop(0), b);
    w.append_udp(kT0, pcap::UdpFrameSpec{}, b);
    w.append_udp(kT0 + 1332000, pcap::UdpFrameSpec{}, b);
    auto bytes = w.bytes();
    bytes.resize(bytes.size() - 100);
    const std::string path = tmp_dir() + "rd_trunc.pcap";
    write_file(path, bytes);
    const ToolRun r = rigdecode("rs16 " + path);
    EXPECT_EQ(r.rc, 0);
    EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
    EXPECT_EQ(field(lines(r.err).back(), "msop"), 1);
}

}  // namespace
