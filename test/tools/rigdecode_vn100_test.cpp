// rigdecode vn100 run as a user runs it: on the real SD-card log and its packets-only file, on
// a stamped capture, on synthetic ASCII and rig packets (key names), and for its exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "capture/serial_capture.hpp"
#include "vn100/vn_ascii.hpp"
#include "vn100/vn_binary.hpp"

namespace tumble::vn100 {
namespace {

using Bytes = std::vector<uint8_t>;

// A flat JSON object as rigdecode prints it: key -> raw value text (strings unquoted, arrays
// kept as their element texts). Enough for our own output; not a general JSON parser.
struct Json {
    std::map<std::string, std::string> scalar;
    std::map<std::string, std::vector<std::string>> array;
    bool has(const std::string& k) const { return scalar.count(k) || array.count(k); }
    double num(const std::string& k) const { return std::strtod(scalar.at(k).c_str(), nullptr); }
};

bool parse_flat(const std::string& s, Json& out) {
    size_t i = 0;
    const auto ws = [&] {
        while (i < s.size() && s[i] == ' ') ++i;
    };
    const auto str = [&](std::string& v) {
        if (s[i] != '"') return false;
        for (++i; i < s.size() && s[i] != '"'; ++i) {
            if (s[i] == '\\') ++i;
            v.push_back(s[i]);
        }
        return s[i++] == '"';
    };
    const auto tok = [&] {
        const size_t b = i;
        while (i < s.size() && s[i] != ',' && s[i] != ']' && s[i] != '}') ++i;
        return s.substr(b, i - b);
    };
    ws();
    if (s[i++] != '{') return false;
    for (;;) {
        ws();
        std::string k;
        if (!str(k)) return false;
        ws();
        if (s[i++] != ':') return false;
        ws();
        if (s[i] == '"') {
            std::string v;
            if (!str(v)) return false;
            out.scalar[k] = v;
        } else if (s[i] == '[') {
            ++i;
            auto& a = out.array[k];
            for (ws(); s[i] != ']'; ws()) {
                a.push_back(tok());
                if (s[i] == ',') ++i;
                ws();
            }
            ++i;
        } else {
            out.scalar[k] = tok();
        }
        ws();
        if (s[i] == '}') return true;
        if (s[i++] != ',') return false;
    }
}

struct RunResult {
    int rc = -1;
    std::vector<Json> lines;
    Json summary;
};

std::string tmp(const std::string& name) {
    // Per test: CTest runs the cases of this file in parallel processes.
    return ::testing::TempDir() + "rigdecode_vn100_" + std::to_string(::getpid()) + "_" + name;
}

std::string write_file(const std::string& name, const Bytes& b) {
    const std::string p = tmp(name);
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    return p;
}

RunResult rigdecode(const std::string& file) {
    const std::string out = tmp("out.jsonl"), err = tmp("err.txt");
    const std::string cmd = std::string(TUMBLE_BINARY_DIR) + "/tools/rigdecode/rigdecode vn100 '" +
                            file + "' >'" + out + "' 2>'" + err + "'";
    RunResult r;
    const int st = std::system(cmd.c_str());
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::ifstream o(out);
    for (std::string line; std::getline(o, line);) {
        Json j;
        EXPECT_TRUE(parse_flat(line, j)) << line;
        r.lines.push_back(j);
    }
    std::ifstream e(err);
    std::string last;
    for (std::string line; std::getline(e, line);) last = line;
    if (!last.empty() && last[0] == '{') {
        EXPECT_TRUE(parse_flat(last, r.summary)) << last;
    }
    return r;
}

Bytes read_data(const std::string& rel) {
    std::ifstream f(std::string(TUMBLE_TEST_DATA) + "/" + rel, std::ios::binary);
    EXPECT_TRUE(f) << rel;
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string hex(const Bytes& b, size_t from = 0, size_t n = SIZE_MAX) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string s;
    for (size_t i = from; i < b.size() && i - from < n; ++i) {
        s.push_back(kHex[b[i] >> 4]);
        s.push_back(kHex[b[i] & 15]);
    }
    return s;
}

float f32(const std::string& s) { return std::strtof(s.c_str(), nullptr); }

TEST(RigdecodeVn100, FieldLog) {
    const Bytes only = read_data("imu/vn100-field-log/F00294_vn100_packets_only.bin");
    const RunResult r = rigdecode(std::string(TUMBLE_TEST_DATA) + "/imu/vn100-field-log/F00294");
    ASSERT_EQ(r.rc, 0);
    ASSERT_EQ(r.lines.size(), 120u);
    std::string binary_hex;
    size_t n_bin = 0, n_ascii = 0;
    for (const Json& j : r.lines) {
        if (j.scalar.at("type") == "ascii") {
            ++n_ascii;
            EXPECT_EQ(j.scalar.at("checksum_ok"), "true");
            EXPECT_EQ(j.scalar.at("talker"), "GP");
            continue;
        }
        ASSERT_EQ(j.scalar.at("type"), "binary");
        const size_t k = n_bin++;
        binary_hex += j.scalar.at("hex");
        EXPECT_EQ(j.num("groups"), 20);
        ASSERT_EQ(j.array.at("group_fields"), (std::vector<std::string>{"62", "58"}));

        // The printed floats are the packet's float32 values exactly.
        Packet p;
        ASSERT_EQ(decode_packet({only.data() + 124 * k, 124}, p), DecodeStatus::kOk);
        const auto& acc = j.array.at("imu_uncomp_accel");
        ASSERT_EQ(acc.size(), 3u);
        for (size_t i = 0; i < 3; ++i)
            EXPECT_EQ(std::bit_cast<uint32_t>(f32(acc[i])),
                      std::bit_cast<uint32_t>(p.imu.uncomp_accel_mps2[i]));
        EXPECT_EQ(std::bit_cast<uint32_t>(f32(j.scalar.at("imu_temp"))),
                  std::bit_cast<uint32_t>(p.imu.temp_degc));
        ASSERT_EQ(j.array.at("attitude_dcm").size(), 9u);

        // Physical sanity (docs/protocols/vn100.md §3.3): a still logger indoors. Tolerances as in
        // vn100_binary_test: 0.1 m/s², 0.5 °C, 0.1 kPa around the spec's figures.
        double g2 = 0;
        for (const auto& a : acc) g2 += std::pow(std::strtod(a.c_str(), nullptr), 2);
        EXPECT_NEAR(std::sqrt(g2), 9.80665, 0.1);
        EXPECT_NEAR(j.num("imu_temp"), 19.6, 0.5);
        EXPECT_NEAR(j.num("imu_pres"), 102.1, 0.1);
        EXPECT_FALSE(j.has("recv_ns"));  // a raw file has no stamps
    }
    EXPECT_EQ(n_bin, 99u);
    EXPECT_EQ(n_ascii, 21u);
    EXPECT_EQ(binary_hex, hex(only));  // the packets-only file, byte for byte, in order

    EXPECT_EQ(r.summary.num("frames"), 120);
    EXPECT_EQ(r.summary.num("binary_frames"), 99);
    EXPECT_EQ(r.summary.num("ascii_lines"), 21);
    EXPECT_EQ(r.summary.num("checksum_errors"), 0);
    EXPECT_EQ(r.summary.num("length_errors"), 0);
    EXPECT_EQ(r.summary.num("resync_bytes"), 1828);  // the logger's own text records
}

TEST(RigdecodeVn100, PacketsOnly) {
    const RunResult r = rigdecode(std::string(TUMBLE_TEST_DATA) +
                                  "/imu/vn100-field-log/F00294_vn100_packets_only.bin");
    ASSERT_EQ(r.rc, 0);
    EXPECT_EQ(r.lines.size(), 99u);
    EXPECT_EQ(r.summary.num("frames"), 99);
    EXPECT_EQ(r.summary.num("binary_frames"), 99);
    EXPECT_EQ(r.summary.num("ascii_lines"), 0);
    EXPECT_EQ(r.summary.num("checksum_errors"), 0);
    EXPECT_EQ(r.summary.num("length_errors"), 0);
    EXPECT_EQ(r.summary.num("resync_bytes"), 0);
}

// A frame carries the stamp of the chunk that completed it.
TEST(RigdecodeVn100, StampedCapture) {
    const Bytes only = read_data("imu/vn100-field-log/F00294_vn100_packets_only.bin");
    capture::Writer w;
    // Chunks of 100 bytes: packet k (124 B) ends in chunk (124k + 123) / 100.
    for (size_t at = 0, c = 0; at < 3 * 124; at += 100, ++c)
        w.append(static_cast<int64_t>(1000 * (c + 1)),
                 {only.data() + at, std::min<size_t>(100, 3 * 124 - at)});
    const RunResult r = rigdecode(write_file("stamped.cap", w.bytes()));
    ASSERT_EQ(r.rc, 0);
    ASSERT_EQ(r.lines.size(), 3u);
    for (size_t k = 0; k < 3; ++k) {
        EXPECT_EQ(r.lines[k].num("recv_ns"), 1000.0 * double((124 * k + 123) / 100 + 1)) << k;
        EXPECT_EQ(r.lines[k].scalar.at("hex"), hex(only, 124 * k, 124));
    }
}

// The rig's own packet and ASCII replies: the key rule of docs/protocols/vn100.md.
TEST(RigdecodeVn100, KeysOfRigPacketAndReplies) {
    Packet p;
    p.sel.add(kCommon,
              common::kTimeStartup | common::kAngularRate | common::kAccel | common::kMagPres);
    p.sel.add(kImu, imu::kAccel | imu::kAngularRate | imu::kSensSat | imu::kDeltaTheta);
    p.sel.add(kAttitude, attitude::kAccelNed | attitude::kYawPitchRoll | attitude::kQuaternion);
    p.common.time_startup_ns = 18446744073709551000ull;  // beyond double's exact integers
    p.common.angular_rate_radps[2] = 0.1f;
    p.imu.angular_rate_radps[2] = -34.9f;
    p.imu.sens_sat = 0x0100;  // gyro Z
    p.common.pres_kpa = 101.325f;
    Bytes pk(200);
    pk.resize(encode_packet(p, pk));
    ASSERT_GT(pk.size(), 0u);
    const Command err = make_command("VNERR,3", ChecksumMode::kXor8);
    const Command crc = read_register(75, ChecksumMode::kCrc16);
    Bytes file(err.buf.begin(), err.buf.begin() + static_cast<long>(err.len));
    file.insert(file.end(), pk.begin(), pk.end());
    file.insert(file.end(), crc.buf.begin(), crc.buf.begin() + static_cast<long>(crc.len));
    const std::string bypass = "$VNWRG,75,2,16,01,0029*XX\r\n";
    file.insert(file.end(), bypass.begin(), bypass.end());

    const RunResult r = rigdecode(write_file("keys.bin", file));
    ASSERT_EQ(r.rc, 0);
    ASSERT_EQ(r.lines.size(), 4u);
    const Json& e = r.lines[0];
    EXPECT_EQ(e.scalar.at("type"), "ascii");
    EXPECT_EQ(e.scalar.at("sentence"), std::string(err.str().substr(0, err.len - 2)));
    EXPECT_EQ(e.scalar.at("command"), "ERR");
    EXPECT_EQ(e.num("error_code"), 3);
    EXPECT_EQ(e.scalar.at("error_name"), "invalid checksum");

    const Json& b = r.lines[1];
    EXPECT_EQ(b.scalar.at("type"), "binary");
    EXPECT_EQ(b.scalar.at("time_startup"), "18446744073709551000");  // integer, not a double
    for (const char* k : {"angular_rate",
                          "accel",
                          "mag",
                          "temp",
                          "pres",
                          "imu_accel",
                          "imu_angular_rate",
                          "imu_sens_sat",
                          "imu_delta_time",
                          "imu_delta_theta",
                          "attitude_accel_ned",
                          "attitude_yaw_pitch_roll",
                          "attitude_quaternion"})
        EXPECT_TRUE(b.has(k)) << k;
    for (const char* k : {"imu_mag", "imu_temp", "delta_theta", "attitude_dcm", "quaternion"})
        EXPECT_FALSE(b.has(k)) << k;
    EXPECT_EQ(b.array.at("imu_angular_rate")[2], "-34.9");  // float32 shortest round trip
    EXPECT_EQ(b.array.at("angular_rate")[2], "0.1");
    EXPECT_EQ(b.scalar.at("pres"), "101.325");
    EXPECT_EQ(b.num("imu_sens_sat"), 256);
    EXPECT_EQ(b.array.at("attitude_quaternion").size(), 4u);

    EXPECT_EQ(r.lines[2].scalar.at("checksum"), "crc16");
    EXPECT_EQ(r.lines[2].scalar.at("checksum_ok"), "true");
    EXPECT_EQ(r.lines[2].num("register"), 75);
    EXPECT_EQ(r.lines[3].scalar.at("checksum"), "bypass");
    EXPECT_EQ(r.summary.num("frames"), 4);
    EXPECT_EQ(r.summary.num("binary_frames"), 1);
    EXPECT_EQ(r.summary.num("ascii_lines"), 3);
    EXPECT_EQ(r.summary.num("vnerr_replies"), 1);
}

TEST(RigdecodeVn100, ExitCodes) {
    EXPECT_EQ(rigdecode(tmp("does-not-exist.bin")).rc, 2);  // bad input
    EXPECT_EQ(rigdecode(write_file("empty.bin", {})).rc, 2);
    Bytes junk;
    for (int i = 0; i < 1000; ++i) junk.push_back(static_cast<uint8_t>('a' + i % 26));
    const RunResult r = rigdecode(write_file("junk.bin", junk));
    EXPECT_EQ(r.rc, 0);
    EXPECT_TRUE(r.lines.empty());
    EXPECT_EQ(r.summary.num("frames"), 0);
    EXPECT_EQ(r.summary.num("resync_bytes"), 1000);
}

}  // namespace
}  // namespace tumble::vn100
