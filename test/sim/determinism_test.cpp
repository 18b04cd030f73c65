// rigsim: same seed -> identical bytes of every output file; different seed -> different.
// (run.lcm, rigd's replay of the folder: test/sim/rigd_replay_test.cpp.)
#include <gtest/gtest.h>

#include "run.hpp"

using namespace tumble::rigsim;

namespace {
RunOutput run(const std::string& suite, uint64_t seed) {
    RunOptions opt;
    opt.lcm = true;
    const Scenario sc = suite == "tigs" ? make_tigs(seed, 1.0) : make_hrmc(seed, 1.0);
    return simulate_run(sc, opt);
}
}  // namespace

TEST(Determinism, SameSeedSameBytesDifferentSeedDifferentBytes) {
    for (const char* suite : {"tigs", "hrmc"}) {
        const RunOutput a = run(suite, 7), b = run(suite, 7), c = run(suite, 8);
        ASSERT_EQ(a.files.size(), 8u);  // the seven outputs of docs/rigsim.md and rigd.toml
        for (const auto& [name, bytes] : a.files) {
            ASSERT_TRUE(b.files.count(name));
            EXPECT_FALSE(bytes.empty()) << name;
            EXPECT_TRUE(bytes == b.files.at(name)) << suite << " " << name;
            if (bytes == c.files.at(name))
                ADD_FAILURE() << "seeds 7 and 8 give the same " << suite << "/" << name;
        }
        EXPECT_TRUE(a.msop_true_ns == b.msop_true_ns);
    }
}
