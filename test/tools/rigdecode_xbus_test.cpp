// rigdecode xbus run as a user runs it: on the real captures (every frame and every golden
// value), on a stamped capture, and for its exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "../protocol/xbus_golden.hpp"
#include "capture/serial_capture.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::xbus {
namespace {

// --- a minimal reader for rigdecode's flat JSON lines: numbers, strings, booleans, null
// and arrays of those. Numbers are kept as text so no precision is lost before comparing.
struct Value {
    std::string scalar;  // number text, string contents, "true"/"false"/"null"
    bool is_string = false;
    std::vector<std::string> items;  // array elements (number or boolean text)
    bool is_array = false;
};
using Object = std::map<std::string, Value>;

class Parser {
  public:
    explicit Parser(const std::string& s) : s_(s) {}
    bool object(Object& out) {
        ws();
        if (!eat('{')) return false;
        ws();
        if (eat('}')) return true;
        for (;;) {
            std::string key;
            ws();
            if (!string(key)) return false;
            ws();
            if (!eat(':')) return false;
            ws();
            Value v;
            if (!value(v)) return false;
            out[key] = v;
            ws();
            if (eat('}')) return true;
            if (!eat(',')) return false;
        }
    }

  private:
    bool value(Value& v) {
        if (peek() == '"') {
            v.is_string = true;
            return string(v.scalar);
        }
        if (eat('[')) {
            v.is_array = true;
            ws();
            if (eat(']')) return true;
            for (;;) {
                ws();
                v.items.push_back(token());
                ws();
                if (eat(']')) return true;
                if (!eat(',')) return false;
            }
        }
        v.scalar = token();
        return !v.scalar.empty();
    }
    std::string token() {
        std::string t;
        while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) ||
                                  s_[i_] == '-' || s_[i_] == '+' || s_[i_] == '.'))
            t.push_back(s_[i_++]);
        return t;
    }
    bool string(std::string& out) {
        if (!eat('"')) return false;
        while (i_ < s_.size() && s_[i_] != '"') {
            if (s_[i_] == '\\') ++i_;
            out.push_back(s_[i_++]);
        }
        return eat('"');
    }
    void ws() {
        while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
    bool eat(char c) {
        if (peek() != c) return false;
        ++i_;
        return true;
    }
    const std::string& s_;
    size_t i_ = 0;
};

struct RunResult {
    int rc = -1;
    std::vector<Object> lines;
    std::string stderr_text;
    Object summary;
};

std::string tmp_path(const std::string& name) {
    // Per test: CTest runs the cases of this file in parallel processes.
    return ::testing::TempDir() + "rigdecode_xbus_" + std::to_string(::getpid()) + "_" + name;
}

RunResult run_rigdecode(const std::string& args) {
    const std::string out = tmp_path("out.jsonl"), err = tmp_path("err.txt");
    const std::string cmd = std::string(TUMBLE_BINARY_DIR) + "/tools/rigdecode/rigdecode " + args +
                            " >" + out + " 2>" + err;
    RunResult r;
    const int st = std::system(cmd.c_str());
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    for (const auto& l : golden::read_lines(out)) {
        Object o;
        EXPECT_TRUE(Parser(l).object(o)) << l;
        r.lines.push_back(o);
    }
    const auto errs = golden::read_lines(err);
    for (const auto& l : errs) r.stderr_text += l + "\n";
    if (!errs.empty() && !errs.back().empty() && errs.back()[0] == '{')
        Parser(errs.back()).object(r.summary);
    return r;
}

std::string write_file(const std::string& name, const std::vector<uint8_t>& bytes) {
    const std::string p = tmp_path(name);
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
    return p;
}

std::string norm(std::string_view s) {
    std::string o;
    for (char c : s)
        if (std::isalnum(static_cast<unsigned char>(c)))
            o.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    return o;
}

const FieldInfo* field_for_block(const std::string& name) {
    for (const FieldInfo& fi : field_table())
        if (norm(fi.name) == norm(name)) return &fi;
    return nullptr;
}

uint64_t as_u64(const Object& o, const std::string& key) {
    auto it = o.find(key);
    if (it == o.end()) {
        ADD_FAILURE() << "missing key " << key;
        return ~uint64_t{0};
    }
    return std::stoull(it->second.scalar);
}

// One golden block against the line's keys. Tolerance as in the library test: float32 0
// (both sides are the float widened to double), fp12.20 2^-20 (the format's resolution).
void expect_block(const Object& o, const golden::Block& b, double tol) {
    SCOPED_TRACE(b.name);
    const FieldInfo* fi = field_for_block(b.name);
    ASSERT_NE(fi, nullptr);
    const std::string key(fi->key);
    switch (fi->field) {
        case Field::kPacketCounter:
        case Field::kSampleTimeFine: EXPECT_EQ(as_u64(o, key), std::stoull(b.values.at(0))); return;
        case Field::kUtcTime:
            ASSERT_TRUE(o.count(key));
            EXPECT_EQ(o.at(key).scalar, b.values.at(0));
            return;
        case Field::kStatusWord:
        case Field::kStatusByte:
            EXPECT_EQ(as_u64(o, key), golden::parse_binary(b.values.at(0)));
            return;
        case Field::kGnssPvt:
            ASSERT_EQ(b.kv.size(), kGnssPvtFieldCount);
            for (size_t k = 0; k < kGnssPvtFieldCount; ++k) {
                const std::string jk = "gnss_pvt_" + std::string(gnss_pvt_names()[k]);
                ASSERT_TRUE(o.count(jk)) << jk;
                EXPECT_EQ(std::stoll(o.at(jk).scalar), std::stoll(b.kv[k].second)) << jk;
            }
            return;
        default: break;
    }
    std::vector<std::string> want;
    for (const auto& kv : b.kv) want.push_back(kv.second);
    for (const auto& v : b.values) want.push_back(v);
    ASSERT_TRUE(o.count(key)) << key;
    const Value& v = o.at(key);
    std::vector<std::string> got = v.is_array ? v.items : std::vector<std::string>{v.scalar};
    ASSERT_EQ(got.size(), want.size()) << key;
    for (size_t k = 0; k < want.size(); ++k)
        EXPECT_NEAR(std::stod(got[k]), std::stod(want[k]), tol) << key << "[" << k << "]";
    if (b.qualifiers.find("EastNorthUp") != std::string::npos) {
        ASSERT_TRUE(o.count(key + "_frame"));
        EXPECT_EQ(o.at(key + "_frame").scalar, "ENU");
    }
}

struct CaptureCase {
    const char* dir;
    double tol;
};
const CaptureCase kCaptures[] = {{"xsens-mtig710-float32", 0.0},
                                 {"xsens-mtig710-fp1220", 1.0 / 1048576.0}};

class RigdecodeXbusGolden : public ::testing::TestWithParam<CaptureCase> {};

TEST_P(RigdecodeXbusGolden, PrintsEveryFrameAndEveryGoldenValue) {
    const std::string dir = golden::data_dir() + GetParam().dir;
    const RunResult r = run_rigdecode("xbus " + dir + "/output.bin");
    ASSERT_EQ(r.rc, 0) << r.stderr_text;
    const auto hex_lines = golden::read_lines(dir + "/messages.golden");
    const auto msgs = golden::read_output_golden(dir + "/output.golden");
    ASSERT_EQ(r.lines.size(), hex_lines.size());
    ASSERT_EQ(msgs.size(), hex_lines.size());
    for (size_t i = 0; i < r.lines.size(); ++i) {
        SCOPED_TRACE("frame " + std::to_string(i));
        const Object& o = r.lines[i];
        EXPECT_EQ(o.at("hex").scalar, hex_lines[i]);
        EXPECT_EQ(as_u64(o, "mid"), 0x36u);
        EXPECT_EQ(o.at("message").scalar, "MTData2");
        EXPECT_FALSE(o.count("recv_ns"));  // a raw stream has no stamps
        EXPECT_FALSE(o.count("error"));
        for (const auto& b : msgs[i]) expect_block(o, b, GetParam().tol);
        if (o.count("status_word")) {
            const std::vector<std::string> none = {"false", "false", "false"};
            EXPECT_EQ(o.at("gyro_clip").items, none);
            EXPECT_EQ(o.at("accel_clip").items, none);
        }
    }
    EXPECT_EQ(as_u64(r.summary, "frames"), 100u);
    EXPECT_EQ(as_u64(r.summary, "checksum_errors"), 0u);
    EXPECT_EQ(as_u64(r.summary, "length_errors"), 0u);
    EXPECT_EQ(as_u64(r.summary, "resync_bytes"), 0u);
    EXPECT_EQ(as_u64(r.summary, "unknown_ids"), 0u);
    EXPECT_EQ(as_u64(r.summary, "count_MTData2"), 100u);
}

INSTANTIATE_TEST_SUITE_P(Captures,
                         RigdecodeXbusGolden,
                         ::testing::ValuesIn(kCaptures),
                         [](const ::testing::TestParamInfo<CaptureCase>& p) {
                             std::string s = p.param.dir;
                             for (char& c : s)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return s;
                         });

TEST(RigdecodeXbus, StampedCaptureCarriesRecvNsOfTheCompletingChunk) {
    // GoToConfigAck split across two reads, then a SetBaudrate and an Error in a third.
    std::array<uint8_t, 64> a{}, b{}, c{};
    const size_t na = encode_go_to_config_ack(a);
    const size_t nb = encode_set_baudrate(921600, b);
    const uint8_t extra[] = {1, 2, 3, 4, 5};
    const size_t nc = encode_error(error_code::kDeviceError, extra, c);
    capture::Writer w;
    w.append(1000, std::span(a.data(), 2));
    w.append(2000, std::span(a.data() + 2, na - 2));
    std::vector<uint8_t> rest(b.begin(), b.begin() + static_cast<long>(nb));
    rest.insert(rest.end(), c.begin(), c.begin() + static_cast<long>(nc));
    w.append(3000, rest);
    const RunResult r = run_rigdecode("xbus " + write_file("stamped.cap", w.bytes()));
    ASSERT_EQ(r.rc, 0) << r.stderr_text;
    ASSERT_EQ(r.lines.size(), 3u);
    EXPECT_EQ(r.lines[0].at("message").scalar, "GoToConfigAck");
    EXPECT_EQ(as_u64(r.lines[0], "recv_ns"), 2000u);
    EXPECT_EQ(r.lines[1].at("message").scalar, "SetBaudrate");
    EXPECT_EQ(as_u64(r.lines[1], "baud_bps"), 921600u);
    EXPECT_EQ(r.lines[1].at("hex").scalar, "faff18018068");  // xbus.md §1.2 verified frame
    EXPECT_EQ(as_u64(r.lines[1], "recv_ns"), 3000u);
    EXPECT_EQ(r.lines[2].at("message").scalar, "Error");
    EXPECT_EQ(as_u64(r.lines[2], "error_code"), 40u);
    EXPECT_EQ(r.lines[2].at("error_extra_hex").scalar, "0102030405");
    EXPECT_EQ(as_u64(r.summary, "frames"), 3u);
    EXPECT_EQ(as_u64(r.summary, "count_GoToConfigAck"), 1u);
}

TEST(RigdecodeXbus, ExitCodes) {
    EXPECT_EQ(run_rigdecode("xbus " + tmp_path("does-not-exist.bin")).rc, 2);  // bad input
    EXPECT_EQ(run_rigdecode("xbus " + write_file("empty.bin", {})).rc, 2);
    const std::string real = golden::data_dir() + "xsens-mtig710-float32/output.bin";
    EXPECT_EQ(run_rigdecode("xsens " + real).rc, 2);
    EXPECT_EQ(run_rigdecode("xbus").rc, 2);
}

TEST(RigdecodeXbus, GarbageOnlyFileIsReadWithNoFrames) {
    // Text like a logger's records, with 100 frame-shaped candidates whose checksum is off
    // by one. No other byte is 0xFA, so no candidate can pass. (Random noise is not used:
    // a random candidate passes the 8-bit checksum one time in 256.)
    std::vector<uint8_t> junk;
    const std::string text = "M,12345\r\n$GPGGA,123519,4807.038,N,01131.000,E*47\r\n";
    for (int i = 0; i < 100; ++i) {
        junk.insert(junk.end(), text.begin(), text.end());
        std::array<uint8_t, 16> f{};
        const uint8_t data[5] = {static_cast<uint8_t>(i), 1, 2, 3, 4};
        const size_t n = encode_frame(mid::kMtData2, data, f);
        f[n - 1] = static_cast<uint8_t>(f[n - 1] + 1);
        junk.insert(junk.end(), f.begin(), f.begin() + static_cast<long>(n));
    }
    const RunResult r = run_rigdecode("xbus " + write_file("junk.bin", junk));
    ASSERT_EQ(r.rc, 0) << r.stderr_text;
    EXPECT_TRUE(r.lines.empty());
    EXPECT_EQ(as_u64(r.summary, "frames"), 0u);
    EXPECT_EQ(as_u64(r.summary, "checksum_errors"), 100u);
    // Every byte was dropped while hunting; none is left pending after the end of file.
    EXPECT_EQ(as_u64(r.summary, "resync_bytes"), junk.size());
}

}  // namespace
}  // namespace tumble::xbus
