// One rig file (docs/rig.md "The rig file") read by rigd --check-config, rigmap --config and
// rigsaave --config, run as a user runs them: the file is accepted by all three, and an unknown
// key in it is one `file:line: key` line and exit status 2 in each.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kBin = TUMBLE_BINARY_DIR;

struct ToolRun {
    int rc = -1;
    std::string err;
};

ToolRun run(const std::string& cmd, const fs::path& dir) {
    const fs::path err = dir / "stderr.txt";
    const int st = std::system((cmd + " >/dev/null 2>" + err.string()).c_str());
    ToolRun r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::ifstream f(err);
    r.err.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return r;
}

// A rig as its own file: only the rig tables, as in docs/rig.md.
constexpr const char* kRig = R"(# a rig file
[rig]
name = "lab cage"
com_rig_m = [0.0, 0.0, -0.06]
mass_kg = 6.0

[rig.rs16]
p_rig_m = [0.0, 0.0, 0.0]
q_rig_wxyz = [1.0, 0.0, 0.0, 0.0]

[rig.mti30]
p_rig_m = [-0.022, -0.085, -0.005]
q_rig_wxyz = [1.0, 0.0, 0.0, 0.0]
gyro_saturation_radps = 10.5
)";

class RigFileCli : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("tumble_rigfile_" + std::to_string(getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        std::ofstream(dir_ / "rig.toml") << kRig;
        std::ofstream(dir_ / "typo.toml") << kRig << "gyro_saturaton_radps = 10.5\n";
        log_ = (dir_ / "run" / "run.lcm").string();
        ASSERT_EQ(run(kBin + "/tools/rigsim/rigsim tigs --seed 2 --duration 1 --lcm --out " +
                          (dir_ / "run").string(),
                      dir_)
                      .rc,
                  0);
    }
    void TearDown() override { fs::remove_all(dir_); }

    // The three programs with --config FILE.
    std::string rigd(const std::string& f) const {
        return kBin + "/firmware/rigd --check-config " + (dir_ / f).string();
    }
    std::string rigmap(const std::string& f) const {
        return kBin + "/host/app/rigmap " + log_ + " --out " + (dir_ / "map").string() +
               " --config " + (dir_ / f).string();
    }
    std::string rigsaave(const std::string& f) const {
        return kBin + "/tools/rigsaave/rigsaave " + log_ + " --out " + (dir_ / "saave").string() +
               " --config " + (dir_ / f).string();
    }

    fs::path dir_;
    std::string log_;
};

TEST_F(RigFileCli, EveryProgramReadsTheRigFile) {
    for (const std::string& cmd : {rigd("rig.toml"), rigmap("rig.toml"), rigsaave("rig.toml")}) {
        const ToolRun r = run(cmd, dir_);
        EXPECT_EQ(r.rc, 0) << cmd << "\n" << r.err;
    }
}

TEST_F(RigFileCli, AnUnknownKeyIsOneLineAndExitTwoInEach) {
    // The typo stands on line 15 of typo.toml, in [rig.mti30].
    const std::string want =
        (dir_ / "typo.toml").string() + ":15: unknown key 'rig.mti30." + "gyro_saturaton_radps'";
    for (const std::string& cmd : {rigd("typo.toml"), rigmap("typo.toml"), rigsaave("typo.toml")}) {
        const ToolRun r = run(cmd, dir_);
        EXPECT_EQ(r.rc, 2) << cmd << "\n" << r.err;
        EXPECT_NE(r.err.find(want), std::string::npos) << cmd << "\n" << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << "\n" << r.err;
    }
}

}  // namespace
