// The TIGS scenario against the paper's runs (§5.1, Table 1; docs/rigsim.md): pushed off the
// plateau, the rig tumbles fast enough to saturate the MTi-30, its VN-100 reads impacts of
// tens of g (the axes clip at 16 g), and it comes to rest 5-12 m from where it started.
// Seeds 0-6 and 11 (6 and 11 once rolled off before the push), physics and IMUs only (no ray
// casting): `rigsim survey tigs` prints all 32.
#include <gtest/gtest.h>

#include <algorithm>
#include <variant>

#include "run.hpp"
#include "scenes.hpp"

using namespace tumble::rigsim;

TEST(TigsScenario, RunsTumbleSaturateAndComeToRestWithinTheHillsReach) {
    RunOptions opt;
    opt.lidar = false;
    for (const uint64_t seed : {0ULL, 1ULL, 2ULL, 3ULL, 4ULL, 5ULL, 6ULL, 11ULL}) {
        const Scenario sc = make_tigs(seed, 0.0);
        const RunStats st = simulate_run(sc, opt).stats;
        SCOPED_TRACE("seed " + std::to_string(seed));
        // make_tigs keeps a draw only within the envelope (redrawing up to 8 times): these
        // seeds found one, and the statistics the envelope does not select on stay in range.
        const auto kept =
            std::find_if(sc.description.begin(), sc.description.end(), [](const SceneFact& f) {
                return f.key == "within_envelope";
            });
        ASSERT_NE(kept, sc.description.end());
        EXPECT_TRUE(std::get<bool>(kept->value));
        EXPECT_GE(st.max_omega_radps, 12.0);
        EXPECT_LE(st.max_omega_radps, 19.0);
        EXPECT_GE(st.mti30_sat_episodes, 1);
        EXPECT_GT(st.max_accel_axis_mps2, 50.0);
        EXPECT_LE(st.max_accel_axis_mps2, 157.0);  // the VN-100's 16 g range
        // Contacts of 5-20 ms at these landing speeds: far below the 10^4 m/s^2 of an impulse.
        EXPECT_LT(st.max_accel_true_mps2, 1000.0);
        EXPECT_GE(st.displacement_m, 5.0);
        EXPECT_LE(st.displacement_m, 10.0);
        ASSERT_GT(sc.t_rest_s, sc.t_push_s) << "never came to rest";
        // Exactly still until the push: rigmap takes gravity and the gyro bias from the start
        // (four seeds of 32 once rolled off the plateau on their own).
        for (const Kinematics& k : sc.traj) {
            if (k.t_s >= sc.t_push_s) break;
            ASSERT_EQ(k.s.w_radps.norm(), 0.0) << "moving at t = " << k.t_s;
            ASSERT_EQ(k.s.v_mps.norm(), 0.0) << "moving at t = " << k.t_s;
        }
        EXPECT_GE(st.duration_s, 10.0);
        EXPECT_LE(st.duration_s, 16.0);
    }
}
