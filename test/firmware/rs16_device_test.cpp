// The RS-16 device state machine on encoder-built datagrams: rpm set through a UCWP that keeps
// the DIFOP's network bytes, verified through DIFOP; MSOP continuity counted from header times.
#include "devices/rs16/rs16_device.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "rs16/ucwp.hpp"

namespace {

using namespace tumble;
using devices::Rs16Device;
using devices::Rs16State;

struct Io : devices::Rs16Io {
    std::vector<std::vector<uint8_t>> sent;
    bool send_ucwp(std::span<const uint8_t> p) override {
        sent.emplace_back(p.begin(), p.end());
        return true;
    }
};

std::array<uint8_t, rs16::kPacketBytes> difop_bytes(uint16_t rpm) {
    rs16::Difop d;
    d.mot_spd_rpm = rpm;
    for (size_t i = 0; i < d.eth_raw.size(); ++i) d.eth_raw[i] = static_cast<uint8_t>(0xC0 + i);
    std::array<uint8_t, rs16::kPacketBytes> out{};
    rs16::encode_difop(d, out);
    return out;
}

std::array<uint8_t, rs16::kPacketBytes> msop_at(int64_t utc_ns) {
    rs16::MsopBuildInput in;
    in.header_utc_ns = utc_ns;
    std::array<uint8_t, rs16::kPacketBytes> out{};
    rs16::encode_msop(rs16::build_msop(in), out);
    return out;
}

constexpr int64_t kT0 = 1'700'000'000'000'000'000;
constexpr int64_t kPkt = 1'332'000;  // single return (docs/protocols/rs16.md §2.1)
constexpr int64_t kS = 1'000'000'000;

TEST(Rs16Device, SetsTheRpmThroughUcwpBuiltFromTheLastDifop) {
    Io io;
    Rs16Device dev({.rpm = 600}, io);
    EXPECT_EQ(dev.state(), Rs16State::kWaitDifop);
    dev.on_difop(difop_bytes(300), 1 * kS);
    EXPECT_EQ(dev.state(), Rs16State::kSetRpm);
    ASSERT_EQ(io.sent.size(), 1u);
    rs16::Ucwp u;
    ASSERT_EQ(rs16::decode_ucwp(io.sent[0], u), rs16::DecodeStatus::kOk);
    EXPECT_EQ(u.rpm, 600);
    const auto d = difop_bytes(300);
    // The network block is the DIFOP's, byte for byte (docs/protocols/rs16.md §4.2).
    EXPECT_TRUE(std::equal(u.eth_raw.begin(), u.eth_raw.end(), d.begin() + 10));
    // No answer yet: resent after the retry period.
    dev.tick(1 * kS + 2'600'000'000);
    EXPECT_EQ(io.sent.size(), 2u);
    dev.on_difop(difop_bytes(600), 4 * kS);
    EXPECT_EQ(dev.state(), Rs16State::kStreaming);
}

TEST(Rs16Device, GivesUpOnTheRpmAfterBoundedTriesAndKeepsStreaming) {
    Io io;
    Rs16Device dev({.rpm = 1200}, io);
    dev.on_difop(difop_bytes(600), 0);
    for (int i = 1; i <= 10; ++i) dev.tick(i * 3 * kS);
    EXPECT_EQ(dev.state(), Rs16State::kRpmFailed);
    EXPECT_EQ(io.sent.size(), 5u);  // tries_per_step
    EXPECT_EQ(dev.counters().rpm_failures, 1u);
}

TEST(Rs16Device, CountsGapsDuplicatesReordersAndStaleness) {
    Io io;
    Rs16Device dev({.rpm = 0}, io);
    dev.on_difop(difop_bytes(600), 0);
    ASSERT_EQ(dev.state(), Rs16State::kStreaming);
    const int64_t seq[] = {0, 1, 2, 2, 5, 4, 6, 7};  // dup of 2, 3-4 missing, 4 late
    int64_t now = kS;
    for (int64_t k : seq) {
        const auto pkt = msop_at(kT0 + k * kPkt);
        EXPECT_TRUE(dev.on_msop(pkt, now).ok);
        now += kPkt;
    }
    const auto& c = dev.counters();
    EXPECT_EQ(c.msop, 8u);
    EXPECT_EQ(c.duplicates, 1u);
    EXPECT_EQ(c.gap_events, 1u);
    EXPECT_EQ(c.missing, 2u);  // 3 and 4 missing at the jump 2 -> 5
    EXPECT_EQ(c.reorders, 1u);
    dev.tick(now + 600'000'000);
    EXPECT_EQ(dev.state(), Rs16State::kStale);
    dev.on_msop(msop_at(kT0 + 8 * kPkt), now + 700'000'000);
    EXPECT_EQ(dev.state(), Rs16State::kStreaming);
    EXPECT_EQ(c.stale, 1u);
}

TEST(Rs16Device, BadDatagramsAreCountedNotTrusted) {
    Io io;
    Rs16Device dev({}, io);
    std::array<uint8_t, rs16::kPacketBytes> junk{};
    EXPECT_FALSE(dev.on_msop(junk, 0).ok);
    dev.on_difop(junk, 0);
    EXPECT_EQ(dev.counters().bad_msop, 1u);
    EXPECT_EQ(dev.counters().bad_difop, 1u);
    EXPECT_EQ(dev.state(), Rs16State::kWaitDifop);
}

}  // namespace

namespace {

// A lidar clock set back (or forward) by more than a second is a new reference, not a
// reorder or a second of lost packets.
TEST(Rs16Device, ClockSetIsAJumpNotReordersOrGaps) {
    Io io;
    Rs16Device dev({.rpm = 0}, io);
    dev.on_difop(difop_bytes(600), 0);
    int64_t now = kS;
    const int64_t times[] = {kT0,
                             kT0 + kPkt,
                             kT0 - 10 * kS,
                             kT0 - 10 * kS + kPkt,
                             kT0 - 10 * kS + 2 * kPkt,
                             kT0 + 5 * kS,
                             kT0 + 5 * kS + kPkt};
    for (int64_t t : times) dev.on_msop(msop_at(t), now += kPkt);
    const auto& c = dev.counters();
    EXPECT_EQ(c.time_jumps, 2u);
    EXPECT_EQ(c.reorders, 0u);
    EXPECT_EQ(c.gap_events, 0u);
    EXPECT_EQ(c.missing, 0u);
}

}  // namespace
