// The outputs of a fixed simulated run are byte-identical to the golden hashes
// (test/data/golden/README.md): rigsim's log, rigmap's trajectories, twist and map with both
// registrations, rigsaave's CSV and LCM. Runs the built programs as a user does.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

const std::string kBin = TUMBLE_BINARY_DIR;
const std::string kGolden = std::string(TUMBLE_TEST_DATA) + "/golden/tigs_seed4_6s.sha256";

int sh(const std::string& cmd) {
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(GoldenOutputs, FixedRunMapsToTheSameBytes) {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("tumble_golden_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string d = dir.string();
    const std::string quiet = " >>" + d + "/log.txt 2>&1";
    ASSERT_EQ(sh(kBin + "/tools/rigsim/rigsim tigs --seed 4 --duration 6 --lcm --out " + d +
                 "/run" + quiet),
              0);
    for (const char* m : {"stretch", "icp"})
        ASSERT_EQ(sh(kBin + "/host/app/rigmap " + d + "/run/run.lcm --out " + d + "/map_" + m +
                     " --registration " + m + " --saave on" + quiet),
                  0)
            << m;
    ASSERT_EQ(
        sh(kBin + "/tools/rigsaave/rigsaave " + d + "/run/run.lcm --out " + d + "/saave" + quiet),
        0);
    // sha256sum names every file that differs.
    const int rc =
        sh("cd " + d + " && sha256sum --quiet -c " + kGolden + " >>" + d + "/log.txt 2>&1");
    if (rc != 0) sh("cat " + d + "/log.txt >&2");
    EXPECT_EQ(rc, 0) << "outputs differ from " << kGolden << " (see the lines above)";
    if (rc == 0) std::filesystem::remove_all(dir);
}

}  // namespace
