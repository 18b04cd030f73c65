// rigsim's RS-16: firing schedule, packet contents against a direct ray cast.
#include <gtest/gtest.h>

#include <cmath>

#include "lidar_model.hpp"
#include "rs16/msop.hpp"
#include "rs16/ymd_time.hpp"

using namespace tumble::rigsim;

TEST(Lidar, PointTimesFollowTheFiringSchedule) {
    const Scenario sc = make_hrmc(1, 1.0);
    LidarModel m(LidarParams{}, sc, 1);
    // docs/protocols/rs16.md §2.1: 2.8 µs between lasers, 55.5 µs per sequence, 1.332 ms per packet
    EXPECT_NEAR(m.firing_time(3, 0, 1) - m.firing_time(3, 0, 0), 2.8e-6, 1e-12);
    EXPECT_NEAR(m.firing_time(3, 0, 15) - m.firing_time(3, 0, 0), 42.0e-6, 1e-12);
    EXPECT_NEAR(m.firing_time(3, 1, 0) - m.firing_time(3, 0, 0), 55.5e-6, 1e-12);
    EXPECT_NEAR(m.firing_time(4, 0, 0) - m.firing_time(3, 0, 0), 1.332e-3, 1e-12);
    // 600 rpm: 0.1998 deg per sequence, a block step of 39.96 (0.01 deg)
    EXPECT_NEAR(m.block_step_cdeg(), 39.96, 1e-9);
    const double a0 = m.azimuth_deg(m.firing_time(0, 0, 0));
    const double a1 = m.azimuth_deg(m.firing_time(0, 1, 0));
    EXPECT_NEAR(std::fmod(a1 - a0 + 360.0, 360.0), 0.1998, 1e-9);
}

TEST(Lidar, PacketRangesMatchADirectCastAndEncodeHeaderTime) {
    // HRMC's first seconds are static: every range is the cast from the resting pose.
    const Scenario sc = make_hrmc(2, 1.0);
    LidarParams p;
    p.noise_halfwidth_m = 0.0;
    p.dropout = 0.0;
    LidarModel m(p, sc, 2);
    LidarPacket pk;
    ASSERT_TRUE(m.packet(10, &pk));
    const Pose T_w_l = rig_pose_at(sc, pk.t_first_s) * sc.rig.T_rig_lidar;
    const std::vector<Bar> bars = cage_bars(sc.rig);
    int returns = 0;
    for (int s = 0; s < 24; ++s)
        for (int l = 0; l < 16; ++l) {
            Vec3 o, d;
            m.ray_lidar(l, m.azimuth_deg(m.firing_time(10, s, l)), &o, &d);
            double r = 150, t = 0;
            bool hit = false;
            const Pose& T_rig_l = sc.rig.T_rig_lidar;
            if (ray_bars(bars, T_rig_l * o, T_rig_l.q * d, r, &t)) {
                r = t;
                hit = true;
            }
            if (sc.world.raycast(T_w_l * o, T_w_l.q * d, r, &t)) {
                r = t;
                hit = true;
            }
            const double got = pk.range_m[static_cast<size_t>(s)][static_cast<size_t>(l)];
            if (!hit) {
                EXPECT_EQ(got, 0.0);
                continue;
            }
            ++returns;
            EXPECT_NEAR(got, r, 1e-9) << s << " " << l;
        }
    EXPECT_GT(returns, 300);  // a closed room: nearly every ray returns
    // the encoded header carries the first firing's sensor time to the µs
    tumble::rs16::MsopBuildInput in;
    in.header_utc_ns = pk.header_utc_ns;
    in.start_azimuth_cdeg = pk.azimuth0_deg * 100;
    in.range_m = pk.range_m;
    const auto raw = tumble::rs16::build_msop(in);
    const auto t = tumble::rs16::ymd_to_utc_ns(raw.header_time);
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(*t, pk.header_utc_ns / 1000 * 1000);
    EXPECT_NEAR(raw.azimuth_cdeg[0], std::fmod(std::round(pk.azimuth0_deg * 100), 36000.0), 0.5);
}
