// Classic pcap: write -> read round trip (µs and ns), big-endian files, malformed files.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "pcap/pcap.hpp"
#include "util/bytes.hpp"

namespace tumble::pcap {
namespace {

constexpr int64_t kT0 = 1709294400LL * 1000000000LL + 123456789;

std::vector<uint8_t> payload(size_t n, uint8_t seed) {
    std::vector<uint8_t> p(n);
    for (size_t i = 0; i < n; ++i) p[i] = static_cast<uint8_t>(seed + i * 7);
    return p;
}

std::vector<uint8_t> three_packets(TimeResolution res) {
    Writer w(res);
    for (int k = 0; k < 3; ++k) {
        UdpFrameSpec s;
        s.dst_port = static_cast<uint16_t>(6699 + k);
        w.append_udp(kT0 + k * 1332000LL + k, s, payload(1248, static_cast<uint8_t>(k)));
    }
    return w.bytes();
}

void expect_three(std::span<const uint8_t> file, bool nanos) {
    Reader r;
    ASSERT_TRUE(r.open(file)) << r.error();
    EXPECT_EQ(r.format(), Format::kClassic);
    Packet p;
    for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(r.next(p), ReadStatus::kOk) << r.error();
        const int64_t t = kT0 + k * 1332000LL + k;
        EXPECT_EQ(p.ts_ns, nanos ? t : t / 1000 * 1000);  // µs files truncate
        EXPECT_EQ(p.link_type, kLinkEthernet);
        EXPECT_EQ(p.orig_len, 1290u);  // 42 + 1248 (docs/protocols/rs16.md §1)
        UdpDatagram d;
        ASSERT_EQ(parse_udp(p.link_type, p.data, d), NetStatus::kOk);
        EXPECT_TRUE(d.ip_checksum_ok);
        EXPECT_EQ(d.dst_port, 6699 + k);
        const auto expect = payload(1248, static_cast<uint8_t>(k));
        EXPECT_TRUE(std::equal(d.payload.begin(), d.payload.end(), expect.begin(), expect.end()));
    }
    EXPECT_EQ(r.next(p), ReadStatus::kEnd);
}

// The same file with every header field byte-swapped, as a big-endian host writes it.
std::vector<uint8_t> to_big_endian(std::vector<uint8_t> f) {
    auto swap32 = [&](size_t o) { store_be32(&f[o], load_le32(&f[o])); };
    auto swap16 = [&](size_t o) { store_be16(&f[o], load_le16(&f[o])); };
    swap32(0);
    swap16(4);
    swap16(6);
    for (size_t o = 8; o <= 20; o += 4) swap32(o);
    for (size_t pos = 24; pos < f.size();) {
        const uint32_t caplen = load_le32(&f[pos + 8]);
        for (size_t o = 0; o < 16; o += 4) swap32(pos + o);
        pos += 16 + caplen;
    }
    return f;
}

TEST(PcapClassic, RoundTripMicro) { expect_three(three_packets(TimeResolution::kMicro), false); }
TEST(PcapClassic, RoundTripNano) { expect_three(three_packets(TimeResolution::kNano), true); }

TEST(PcapClassic, ReadsBigEndianFiles) {
    const auto le = three_packets(TimeResolution::kNano);
    const auto be = to_big_endian(le);
    EXPECT_EQ(be[0], 0xA1);  // a1 b2 3c 4d
    EXPECT_EQ(be[2], 0x3C);
    expect_three(be, true);
    expect_three(to_big_endian(three_packets(TimeResolution::kMicro)), false);
}

TEST(PcapClassic, HeaderFields) {
    const auto f = three_packets(TimeResolution::kMicro);
    EXPECT_EQ(load_le32(&f[0]), 0xA1B2C3D4u);
    EXPECT_EQ(load_le16(&f[4]), 2);
    EXPECT_EQ(load_le16(&f[6]), 4);
    EXPECT_EQ(load_le32(&f[16]), 65535u);
    EXPECT_EQ(load_le32(&f[20]), 1u);
}

TEST(PcapClassic, BadMagicNamesOffset) {
    auto f = three_packets(TimeResolution::kMicro);
    f[0] = 0x00;
    Reader r;
    EXPECT_FALSE(r.open(f));
    EXPECT_NE(r.error().find("at byte 0"), std::string::npos) << r.error();
    EXPECT_FALSE(r.open(std::vector<uint8_t>{0xD4, 0xC3}));
    f = three_packets(TimeResolution::kMicro);
    EXPECT_FALSE(r.open(std::span<const uint8_t>(f).first(20)));  // header cut
    store_le16(&f[4], 3);
    EXPECT_FALSE(r.open(f));
    EXPECT_NE(r.error().find("version"), std::string::npos);
}

TEST(PcapClassic, TruncatedLastRecordKeepsTheRest) {
    const auto f = three_packets(TimeResolution::kMicro);
    const size_t rec = 24 + 2 * (16 + 1290);  // third record
    for (size_t cut : {rec + 5, rec + 16 + 100}) {
        Reader r;
        ASSERT_TRUE(r.open(std::span<const uint8_t>(f).first(cut)));
        Packet p;
        EXPECT_EQ(r.next(p), ReadStatus::kOk);
        EXPECT_EQ(r.next(p), ReadStatus::kOk);
        EXPECT_EQ(r.next(p), ReadStatus::kTruncated);
        EXPECT_NE(r.error().find("at byte " + std::to_string(rec)), std::string::npos) << r.error();
    }
}

TEST(PcapClassic, HugeCaplenIsAnError) {
    auto f = three_packets(TimeResolution::kMicro);
    const size_t rec = 24 + 16 + 1290;  // second record
    store_le32(&f[rec + 8], 0x7FFFFFFF);
    Reader r;
    ASSERT_TRUE(r.open(f));
    Packet p;
    EXPECT_EQ(r.next(p), ReadStatus::kOk);
    EXPECT_EQ(r.next(p), ReadStatus::kError);
    EXPECT_NE(r.error().find("at byte " + std::to_string(rec)), std::string::npos) << r.error();
}

TEST(PcapClassic, SnaplenCutsAndKeepsOrigLen) {
    Writer w(TimeResolution::kMicro, kLinkEthernet, 100);
    w.append_udp(kT0, UdpFrameSpec{}, payload(1248, 0));
    Reader r;
    ASSERT_TRUE(r.open(w.bytes()));
    Packet p;
    ASSERT_EQ(r.next(p), ReadStatus::kOk);
    EXPECT_EQ(p.data.size(), 100u);
    EXPECT_EQ(p.orig_len, 1290u);
    UdpDatagram d;
    EXPECT_EQ(parse_udp(p.link_type, p.data, d), NetStatus::kTruncated);
}

TEST(PcapClassic, NanosecondTimesBelowOneMicrosecond) {
    Writer w(TimeResolution::kNano);
    const std::array<uint8_t, 1> b{0};
    w.append(999, b);
    Reader r;
    ASSERT_TRUE(r.open(w.bytes()));
    Packet p;
    ASSERT_EQ(r.next(p), ReadStatus::kOk);
    EXPECT_EQ(p.ts_ns, 999);
}

}  // namespace
}  // namespace tumble::pcap
