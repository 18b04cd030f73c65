// The one exit-code rule of every program (common/util/exit_codes.hpp, tools/cli/cli.hpp), run
// as a user runs them: --help exits 0 and ends with the rule; an unknown option and a missing
// required input exit 2 with one line on stderr naming the program.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kRule =
    "Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input.";
const std::string kTools = TUMBLE_TEST_DATA "/../../tools";

struct Program {
    std::string name;      // as it names itself in its messages
    std::string command;   // the binary or script, with a subcommand when it needs one
    std::string complete;  // arguments that parse (their files need not exist)
    // Arguments that lack a required input; nullopt: the command needs none.
    std::optional<std::string> missing;
    bool cli11 = true;       // C++ (CLI11): errors are one line "name: ... (see name --help)"
    bool numpy = false;      // a Python tool that imports numpy
    std::string built = "";  // the file that must exist (binaries of optional parts)
};

void PrintTo(const Program& p, std::ostream* os) { *os << p.command; }

std::vector<Program> programs() {
    const std::string b = TUMBLE_BINARY_DIR;
    const std::string py = "/usr/bin/python3 ";
    const std::string rigmap = b + "/host/app/rigmap", bench = b + "/host/app/rigmap_bench";
    const std::string scans = b + "/tools/rigeval/rigeval_scans";
    const std::string rigdecode = b + "/tools/rigdecode/rigdecode",
                      rigsim = b + "/tools/rigsim/rigsim";
    return {
        {"rigd", b + "/firmware/rigd", "--config x.toml", "--log-dir /tmp"},
        {"rigmap", rigmap, "x.lcm --out /tmp/x", "--quiet", true, false, rigmap},
        {"rigmap", rigmap, "x.lcm --out /tmp/x", "x.lcm", true, false, rigmap},
        {"rigmap_bench", bench, "x.lcm", "--repeat 2", true, false, bench},
        {"rigdecode", rigdecode, "xbus x.bin", ""},
        {"rigdecode", rigdecode + " xbus", "x.bin", ""},
        {"rigdecode", rigdecode + " vn100", "x.bin", ""},
        {"rigdecode", rigdecode + " rs16", "x.pcap --points", "--points"},
        {"rigsim", rigsim, "stats /tmp", ""},
        {"rigsim", rigsim + " tigs", "--out /tmp/x", "--seed 1"},
        {"rigsim", rigsim + " hrmc", "--out /tmp/x", "--seed 1"},
        {"rigsim", rigsim + " suite", "tigs --out /tmp/x", "--out /tmp/x"},
        {"rigsim", rigsim + " survey", "tigs", "--runs 2"},
        {"rigsim", rigsim + " stats", "/tmp", ""},
        {"rigsim", rigsim + " bench", "", std::nullopt},
        {"rigreplay", b + "/tools/rigreplay/rigreplay", "/nonexistent-run", "--fast"},
        {"rigsaave", b + "/tools/rigsaave/rigsaave", "x.lcm --out /tmp/x", "--out /tmp/x"},
        {"rigsaave", b + "/tools/rigsaave/rigsaave", "x.lcm --out /tmp/x", "x.lcm"},
        {"rigeval_saave", b + "/tools/rigeval/rigeval_saave", "x", "--quick"},
        {"rigeval_scans", scans, "x.lcm x.bin", "x.lcm", true, false, scans},
        {"rigeval", py + kTools + "/rigeval/rigeval", "", "", false},
        {"rigeval saave",
         "RIGEVAL_SAAVE=" + b + "/tools/rigeval/rigeval_saave " + py + kTools +
             "/rigeval/rigeval saave",
         "x",
         "--quick",
         false},
        {"rigeval slam", py + kTools + "/rigeval/rigeval slam", "--out /tmp/x x", "x", false, true},
        {"demo_report.py",
         py + kTools + "/demo_report.py",
         "--run x --bench y --map a=b --out /tmp/x",
         "--run x",
         false,
         true},
        {"summarize_frames.py", py + kTools + "/summarize_frames.py", "x y", "x", false},
    };
}

struct Result {
    int rc = -1;
    std::string out, err;
};

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

Result run(const std::string& command) {
    const fs::path dir = fs::temp_directory_path() / ("cli_exit_" + std::to_string(getpid()));
    fs::create_directories(dir);
    const std::string out = (dir / "out").string(), err = (dir / "err").string();
    const int st = std::system((command + " > " + out + " 2> " + err + " < /dev/null").c_str());
    Result r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

std::size_t lines(const std::string& s) {
    std::size_t n = 0;
    for (char c : s) n += c == '\n' ? 1 : 0;
    return n;
}

class ExitCodes : public ::testing::TestWithParam<Program> {
  protected:
    void SetUp() override {
        const Program& p = GetParam();
        if (!p.built.empty() && !fs::exists(p.built)) GTEST_SKIP() << p.built << " not built";
        if (!p.cli11 && std::system("test -x /usr/bin/python3") != 0)
            GTEST_SKIP() << "no /usr/bin/python3";
        if (p.numpy && std::system("/usr/bin/python3 -c 'import numpy' 2> /dev/null") != 0)
            GTEST_SKIP() << "numpy not installed";
    }
    // A usage error: exit 2, the reason on stderr, nothing on stdout.
    void expect_usage_error(const std::string& args) {
        const Program& p = GetParam();
        const Result r = run(p.command + " " + args);
        EXPECT_EQ(r.rc, 2) << p.command << " " << args << "\n" << r.err;
        EXPECT_EQ(r.out, "") << p.command << " " << args;
        EXPECT_NE(r.err.find(p.name + ": "), std::string::npos) << r.err;
        if (p.cli11) {
            EXPECT_EQ(lines(r.err), 1u) << r.err;
            EXPECT_NE(r.err.find("(see " + p.name + " --help)"), std::string::npos) << r.err;
        }
    }
};

TEST_P(ExitCodes, HelpExitsZeroAndEndsWithTheRule) {
    const Program& p = GetParam();
    const Result r = run(p.command + " --help");
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_NE(r.out.find(kRule), std::string::npos) << r.out;
    // The rule is the help's last line.
    EXPECT_EQ(r.out.substr(r.out.size() - kRule.size() - 1), kRule + "\n") << r.out;
}

TEST_P(ExitCodes, UnknownOptionExitsTwo) {
    const Program& p = GetParam();
    expect_usage_error(p.complete + " --frobnicate");
    EXPECT_NE(run(p.command + " " + p.complete + " --frobnicate").err.find("--frobnicate"),
              std::string::npos);
}

TEST_P(ExitCodes, MissingRequiredInputExitsTwo) {
    if (!GetParam().missing) GTEST_SKIP() << GetParam().command << " has no required input";
    expect_usage_error(*GetParam().missing);
}

std::string test_name(const ::testing::TestParamInfo<Program>& info) {
    std::string n;
    for (char c : info.param.command.substr(info.param.command.rfind('/') + 1))
        n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return n + "_" + std::to_string(info.index);
}

INSTANTIATE_TEST_SUITE_P(EveryProgram, ExitCodes, ::testing::ValuesIn(programs()), test_name);

}  // namespace
