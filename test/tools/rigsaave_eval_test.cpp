// `rigeval saave --quick --json` on two short rigsim runs (the CI-sized evaluation of
// docs/saave-evaluation.md): the JSON has the keys and SAAVE reduces the error.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kRigsim = TUMBLE_BINARY_DIR "/tools/rigsim/rigsim";
const std::string kEvalBinary = TUMBLE_BINARY_DIR "/tools/rigeval/rigeval_saave";
const std::string kRigeval = TUMBLE_TEST_DATA "/../../tools/rigeval/rigeval";

int sh(const std::string& cmd) {
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string read_text(const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

// The number after "key": at the top level of the object (the first occurrence: top-level keys
// come before the nested blocks in rigeval_saave's output).
double number(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+|null)");
    std::smatch m;
    if (!std::regex_search(json, m, re)) {
        ADD_FAILURE() << "no key " << key << " in " << json.substr(0, 300);
        return std::nan("");
    }
    return m[1] == "null" ? std::nan("") : std::stod(m[1]);
}

// Short runs saturate reliably when the MTi-30 clips at its datasheet 7.85 rad/s (paper §5:
// the real one clipped at 10.5): seeds 2 and 3 then spend 0.3-0.4 s saturated in their first
// 7 s (measured: 374 and 291 samples), and the calibration message carries the 7.85, so SAAVE
// uses it. 7 s keeps the pair at ~8 s of simulation on one core.
TEST(RigsaaveEval, QuickJsonOnTwoShortRunsShowsAReduction) {
    if (std::system("test -x /usr/bin/python3") != 0) GTEST_SKIP() << "no /usr/bin/python3";
    const std::string dir = (fs::path(::testing::TempDir()) / "rigsaave_eval").string();
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* seed : {"2", "3"}) {
        ASSERT_EQ(sh(kRigsim + " tigs --seed " + seed +
                     " --duration 7 --mti-gyro-clip 7.85 --lcm --out " + dir + "/run_" + seed +
                     " > /dev/null 2>&1"),
                  0);
    }
    const std::string out = dir + "/eval.json";
    ASSERT_EQ(sh(kRigeval + " saave " + dir + " --quick --json --binary " + kEvalBinary + " > " +
                 out + " 2> " + dir + "/eval.err"),
              0)
        << read_text(dir + "/eval.err");
    const std::string json = read_text(out);
    EXPECT_EQ(number(json, "runs"), 2.0);
    const double sat = number(json, "saturated_samples");
    EXPECT_GT(sat, 100.0);  // ~665 measured; at least 1 s at 100 Hz over both runs
    const double without = number(json, "median_error_without_radps");
    const double with = number(json, "median_error_with_radps");
    const double red = number(json, "reduction_pct");
    EXPECT_GT(without, 0.0);
    EXPECT_LT(with, without);
    EXPECT_GT(red, 0.0);
    EXPECT_NEAR(red, 100.0 * (1.0 - with / without), 1e-9);
    for (const char* key :
         {"\"vn100\"", "\"truth\"", "\"per_run\"", "\"variants\"", "\"com_sensitivity\""})
        EXPECT_NE(json.find(key), std::string::npos) << key;
}

TEST(RigsaaveEval, UsageAndMissingRunsGiveExitCodes) {
    EXPECT_EQ(sh(kEvalBinary + " > /dev/null 2>&1"), 2);
    EXPECT_EQ(sh(kEvalBinary + " --frobnicate x > /dev/null 2>&1"), 2);
    EXPECT_EQ(sh(kEvalBinary + " /nonexistent/run > /dev/null 2>&1"), 2);  // bad input
}

}  // namespace
