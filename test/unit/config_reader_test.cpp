#include <gtest/gtest.h>

#include <cmath>

#include "config/reader.hpp"

namespace {

using namespace tumble::config;

TEST(ConfigReader, ParsesTablesScalarsAndArrays) {
    const char* text = R"(# rig
name = "paper cage"   # trailing comment
[rs16]
msop_port = 6699
rpm = 600
enabled = true
[mti30]
device = "/dev/serial/by-id/usb-Xsens"
baud = 115_200
lever_arm_m = [-0.022, -0.085,
               0.055]
gyro_saturation_radps = 10.5
noise = 2.74e-5
mask = 0x2000
)";
    Document d;
    ASSERT_FALSE(parse(text, d).has_value());
    EXPECT_EQ(d.values.at("name").str, "paper cage");
    EXPECT_EQ(d.values.at("rs16.msop_port").i, 6699);
    EXPECT_TRUE(d.values.at("rs16.enabled").b);
    EXPECT_EQ(d.values.at("mti30.baud").i, 115200);
    EXPECT_EQ(d.values.at("mti30.mask").i, 0x2000);
    EXPECT_DOUBLE_EQ(d.values.at("mti30.noise").f, 2.74e-5);
    ASSERT_EQ(d.values.at("mti30.lever_arm_m").array.size(), 3u);
    EXPECT_EQ(d.values.at("mti30.gyro_saturation_radps").line, 12);
}

struct BadCase {
    const char* text;
    int line;
    const char* needle;
};

TEST(ConfigReader, ErrorsNameTheLineAndTheProblem) {
    // toml++'s own messages for the syntax; tumble's for what its configurations do not use.
    const BadCase cases[] = {
        {"a = 1\nb = \n", 2, ""},
        {"a = 1\na = 2\n", 2, ""},
        {"[x]\n[x]\n", 2, ""},
        {"a = hello\n", 1, ""},
        {"a = \"open\n", 1, ""},
        {"a = 1 2\n", 1, ""},
        {"= 3\n", 1, ""},
        {"k 3\n", 1, ""},
        {"\n[[t]]\nx = 1\n", 2, "tables in arrays are not used"},
        {"\n\nwhen = 1979-05-27\n", 3, "dates and times are not used"},
    };
    for (const auto& c : cases) {
        Document d;
        const auto e = parse(c.text, d);
        ASSERT_TRUE(e.has_value()) << c.text;
        EXPECT_EQ(e->line, c.line) << c.text << " -> " << e->message;
        EXPECT_FALSE(e->message.empty()) << c.text;
        EXPECT_NE(e->message.find(c.needle), std::string::npos) << c.text << " -> " << e->message;
    }
}

// What the hand-written subset refused and TOML 1.0 allows.
TEST(ConfigReader, AcceptsLiteralStringsInlineTablesAndInfinity) {
    Document d;
    ASSERT_FALSE(
        parse("name = 'C:\\no\\escapes'\nrig = { mass_kg = 6.0, mti30 = { rate_hz = 400 } }\n"
              "limit = inf\nneg = -inf\n",
              d));
    EXPECT_EQ(d.values.at("name").str, "C:\\no\\escapes");
    EXPECT_DOUBLE_EQ(d.values.at("rig.mass_kg").f, 6.0);
    EXPECT_EQ(d.values.at("rig.mti30.rate_hz").i, 400);
    EXPECT_TRUE(d.tables.count("rig.mti30"));
    EXPECT_TRUE(std::isinf(d.values.at("limit").f));
    EXPECT_LT(d.values.at("neg").f, 0.0);
    EXPECT_EQ(d.values.at("rig.mti30.rate_hz").line, 2);
}

TEST(ConfigReader, ReaderChecksTypesRangesAndUnknownKeys) {
    Document d;
    ASSERT_FALSE(
        parse("[mti30]\nbaud = 115200\nrate_hz = 5000\nlever = [1, 2]\ntypo_key = 1\n"
              "[rs16]\nmode = \"dual\"\n",
              d));
    Reader r(d, "rig.toml");
    int64_t baud = 0;
    double rate = 100.0;
    double lever[3] = {0, 0, 0};
    std::string mode;
    EXPECT_TRUE(r.get("mti30.baud", baud, 9600, 4000000));
    EXPECT_FALSE(r.get("mti30.rate_hz", rate, 1.0, 400.0));
    EXPECT_EQ(rate, 100.0);  // the default stays on a bad value
    EXPECT_FALSE(r.get_vec("mti30.lever", lever, 3));
    EXPECT_FALSE(r.get_one_of("rs16.mode", mode, {"single", "strongest", "last"}));
    double absent = 7.0;
    EXPECT_FALSE(r.get("mti30.absent", absent, 0, 10));
    EXPECT_EQ(absent, 7.0);
    r.check_unknown();
    const auto& e = r.errors();
    ASSERT_EQ(e.size(), 4u);
    EXPECT_EQ(
        e[0],
        "rig.toml:3: key 'mti30.rate_hz': value 5000.000000 out of range [1.000000, 400.000000]");
    EXPECT_NE(e[1].find("rig.toml:4: key 'mti30.lever'"), std::string::npos);
    EXPECT_NE(e[2].find("rig.toml:7: key 'rs16.mode'"), std::string::npos);
    EXPECT_EQ(e[3], "rig.toml:5: unknown key 'mti30.typo_key'");
}

}  // namespace
