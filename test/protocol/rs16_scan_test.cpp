// Scan splitting at the split azimuth and gap counting (docs/protocols/rs16.md §2.2 "Frame split",
// §2.1).
#include <gtest/gtest.h>

#include "rs16/msop.hpp"
#include "rs16/scan.hpp"

namespace tumble::rs16 {
namespace {

constexpr int64_t kT0 = 1709294400LL * 1000000000LL;

// Packet k of a 600 rpm single-return stream: 12 blocks of 40 cdeg, 1332 µs apart.
MsopRaw packet(double start_cdeg) {
    MsopBuildInput in;
    in.start_azimuth_cdeg = start_cdeg;
    in.block_step_cdeg = 40;
    return build_msop(in);
}

TEST(Rs16Scan, SplitsAtZeroWithWrap) {
    ScanSplitter s;
    // 35000 + 480 k: packet 2 holds 35960, 0, 40, ... -> the new scan starts at its block 1.
    std::vector<SplitResult> r;
    for (int k = 0; k < 4; ++k)
        r.push_back(s.feed(packet(35000 + 480.0 * k), kT0 + 1332000LL * k, ReturnMode::kStrongest));
    EXPECT_EQ(r[0].new_scan_block, -1);
    EXPECT_EQ(r[1].new_scan_block, -1);  // 35480 .. 35920
    EXPECT_EQ(r[2].new_scan_block, 1);   // 35960, then 36000 wraps to 0 at block 1
    EXPECT_EQ(r[2].scan_index, 1u);
    EXPECT_EQ(r[3].new_scan_block, -1);
    EXPECT_EQ(s.gaps(), 0u);
}

TEST(Rs16Scan, SplitAtPacketBoundaryAndOtherAngle) {
    ScanSplitter s(ScanSplitParams{90.0});
    // Last block of packet 0 at 8960 (89.6°), first of packet 1 at 9000: split at block 0.
    auto r0 = s.feed(packet(8960 - 440), kT0, ReturnMode::kStrongest);
    auto r1 = s.feed(packet(9000), kT0 + 1332000, ReturnMode::kStrongest);
    EXPECT_EQ(r0.new_scan_block, -1);
    EXPECT_EQ(r1.new_scan_block, 0);
    EXPECT_EQ(r1.scan_index, 1u);
    // Crossing 0° is not a split when the split angle is 90°.
    ScanSplitter t(ScanSplitParams{90.0});
    t.feed(packet(35800), kT0, ReturnMode::kStrongest);
    EXPECT_EQ(t.feed(packet(35800 + 480), kT0 + 1332000, ReturnMode::kStrongest).new_scan_block,
              -1);
}

TEST(Rs16Scan, CountsMissingPacketsByTime) {
    ScanSplitter s;
    s.feed(packet(0), kT0, ReturnMode::kStrongest);
    auto r = s.feed(packet(480), kT0 + 1332000 + 3, ReturnMode::kStrongest);  // µs jitter: no gap
    EXPECT_EQ(r.missing_packets, 0u);
    r = s.feed(packet(480 * 4), kT0 + 4 * 1332000, ReturnMode::kStrongest);  // 2 lost
    EXPECT_EQ(r.missing_packets, 2u);
    r = s.feed(packet(480 * 5), kT0 + 5 * 1332000, ReturnMode::kStrongest);
    EXPECT_EQ(r.missing_packets, 0u);
    // Dual: 666 µs per packet, so 1332 µs is one lost packet.
    r = s.feed(packet(480 * 6), kT0 + 5 * 1332000 + 1332000, ReturnMode::kDual);
    EXPECT_EQ(r.missing_packets, 1u);
    EXPECT_EQ(s.gaps(), 2u);
    EXPECT_EQ(s.missing_packets(), 3u);
    s.feed(packet(480 * 7), kT0, ReturnMode::kStrongest);  // time went backwards
    EXPECT_EQ(s.time_backsteps(), 1u);
    // The clock set 100 years ahead (GPS, UCWP): a jump, not 2e12 lost packets.
    r = s.feed(packet(480 * 8), kT0 + 100LL * 365 * 86400 * 1000000000, ReturnMode::kStrongest);
    EXPECT_EQ(r.missing_packets, 0u);
    EXPECT_EQ(s.time_jumps(), 1u);
    EXPECT_EQ(s.packets(), 7u);
}

TEST(Rs16Scan, CountsMissingPacketsByAzimuthWithoutTime) {
    ScanSplitter s;
    s.feed(packet(1000), std::nullopt, ReturnMode::kStrongest);
    EXPECT_EQ(s.feed(packet(1480), std::nullopt, ReturnMode::kStrongest).missing_packets, 0u);
    EXPECT_EQ(s.feed(packet(1480 + 3 * 480), std::nullopt, ReturnMode::kStrongest).missing_packets,
              2u);
}

// The one continuity rule of rigd and rigmap (§2.1), case by case.
TEST(Rs16Continuity, EachCaseOfTheHeaderTime) {
    PacketContinuity c;
    const int64_t p = packet_duration_ns(ReturnMode::kStrongest);
    const auto feed = [&](int64_t t) { return c.feed(kT0 + t, ReturnMode::kStrongest); };
    EXPECT_EQ(feed(0).kind, Continuity::kFirst);
    EXPECT_EQ(feed(p).kind, Continuity::kNext);
    EXPECT_EQ(feed(p).kind, Continuity::kDuplicate);
    const ContinuityResult gap = feed(4 * p);  // packets 2 and 3 lost
    EXPECT_EQ(gap.kind, Continuity::kGap);
    EXPECT_EQ(gap.missing, 2U);
    EXPECT_EQ(feed(3 * p).kind, Continuity::kReorder);
    // The newest time stays the reference: the packet after a late one is no gap.
    EXPECT_EQ(feed(5 * p).kind, Continuity::kNext);
    EXPECT_EQ(feed(5 * p + 2 * kMaxGapNs).kind, Continuity::kClockStep);
    EXPECT_EQ(feed(6 * p + 2 * kMaxGapNs).kind, Continuity::kNext);
    EXPECT_EQ(feed(0).kind, Continuity::kClockStep);  // set back: a new reference too
    EXPECT_EQ(c.feed(kT0 + packet_duration_ns(ReturnMode::kDual), ReturnMode::kDual).kind,
              Continuity::kNext);
}

}  // namespace
}  // namespace tumble::rs16
