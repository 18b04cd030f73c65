// pcapng read on hand-built files: two interfaces of different link types and timestamp
// resolutions, SPB, skipped blocks, both byte orders, malformed blocks.
#include <gtest/gtest.h>

#include <vector>

#include "pcap/net.hpp"
#include "pcap/pcap.hpp"
#include "util/bytes.hpp"

namespace tumble::pcap {
namespace {

// Appends pcapng blocks in one byte order.
struct Builder {
    bool be = false;
    std::vector<uint8_t> f;

    void u16(std::vector<uint8_t>& b, uint16_t v) const {
        b.resize(b.size() + 2);
        be ? store_be16(&b[b.size() - 2], v) : store_le16(&b[b.size() - 2], v);
    }
    void u32(std::vector<uint8_t>& b, uint32_t v) const {
        b.resize(b.size() + 4);
        be ? store_be32(&b[b.size() - 4], v) : store_le32(&b[b.size() - 4], v);
    }
    static void pad(std::vector<uint8_t>& b) {
        while (b.size() % 4) b.push_back(0);
    }
    void block(uint32_t type, std::vector<uint8_t> body) {
        pad(body);
        const auto len = static_cast<uint32_t>(body.size() + 12);
        u32(f, type);
        u32(f, len);
        f.insert(f.end(), body.begin(), body.end());
        u32(f, len);
    }
    void shb() {
        std::vector<uint8_t> b;
        u32(b, 0x1A2B3C4D);
        u16(b, 1);
        u16(b, 0);
        u32(b, 0xFFFFFFFF);  // section length unknown
        u32(b, 0xFFFFFFFF);
        block(0x0A0D0D0A, b);
    }
    // tsresol < 0: option absent (µs).
    void idb(uint16_t link, int tsresol, int64_t tsoffset_s = 0) {
        std::vector<uint8_t> b;
        u16(b, link);
        u16(b, 0);
        u32(b, 65535);
        if (tsresol >= 0) {
            u16(b, 9);
            u16(b, 1);
            b.push_back(static_cast<uint8_t>(tsresol));
            pad(b);
        }
        if (tsoffset_s) {
            u16(b, 14);
            u16(b, 8);
            const auto v = static_cast<uint64_t>(tsoffset_s);
            u32(b, be ? static_cast<uint32_t>(v >> 32) : static_cast<uint32_t>(v));
            u32(b, be ? static_cast<uint32_t>(v) : static_cast<uint32_t>(v >> 32));
        }
        u16(b, 0);
        u16(b, 0);
        block(1, b);
    }
    void epb(uint32_t ifc, uint64_t ts, const std::vector<uint8_t>& data) {
        std::vector<uint8_t> b;
        u32(b, ifc);
        u32(b, static_cast<uint32_t>(ts >> 32));
        u32(b, static_cast<uint32_t>(ts));
        u32(b, static_cast<uint32_t>(data.size()));
        u32(b, static_cast<uint32_t>(data.size()));
        b.insert(b.end(), data.begin(), data.end());
        block(6, b);
    }
    void spb(const std::vector<uint8_t>& data) {
        std::vector<uint8_t> b;
        u32(b, static_cast<uint32_t>(data.size()));
        b.insert(b.end(), data.begin(), data.end());
        block(3, b);
    }
};

std::vector<uint8_t> udp_frame(uint16_t dst_port, size_t n) {
    std::vector<uint8_t> payload(n, 0xAB);
    UdpFrameSpec s;
    s.dst_port = dst_port;
    std::vector<uint8_t> f(udp_frame_bytes(n, false));
    build_udp_frame(s, payload, f);
    return f;
}

constexpr uint64_t kSec = 1709294400;

std::vector<uint8_t> two_interfaces(bool big_endian) {
    Builder b;
    b.be = big_endian;
    b.shb();
    b.idb(kLinkEthernet, -1);                // interface 0: Ethernet, µs (default)
    b.block(4, std::vector<uint8_t>(8, 0));  // name resolution block: skipped
    const auto eth = udp_frame(6699, 1248);
    const std::vector<uint8_t> ip(eth.begin() + 14, eth.end());
    b.idb(kLinkRaw, 9);  // interface 1: raw IPv4, ns
    b.epb(0, kSec * 1000000 + 250125, eth);
    b.epb(1, kSec * 1000000000 + 250125999, ip);
    b.block(0x40000BAD, {1, 2, 3});  // custom block: skipped
    b.spb(eth);
    return b.f;
}

void expect_two_interfaces(const std::vector<uint8_t>& f) {
    Reader r;
    ASSERT_TRUE(r.open(f)) << r.error();
    EXPECT_EQ(r.format(), Format::kPcapng);
    Packet p;
    UdpDatagram d;
    ASSERT_EQ(r.next(p), ReadStatus::kOk) << r.error();
    EXPECT_EQ(p.interface_id, 0u);
    EXPECT_EQ(p.link_type, kLinkEthernet);
    EXPECT_EQ(p.ts_ns, static_cast<int64_t>(kSec * 1000000000 + 250125000));
    ASSERT_EQ(parse_udp(p.link_type, p.data, d), NetStatus::kOk);
    EXPECT_EQ(d.payload.size(), 1248u);
    ASSERT_EQ(r.next(p), ReadStatus::kOk) << r.error();
    EXPECT_EQ(p.interface_id, 1u);
    EXPECT_EQ(p.link_type, kLinkRaw);
    EXPECT_EQ(p.ts_ns, static_cast<int64_t>(kSec * 1000000000 + 250125999));
    ASSERT_EQ(parse_udp(p.link_type, p.data, d), NetStatus::kOk);
    EXPECT_EQ(d.dst_port, 6699);
    ASSERT_EQ(r.next(p), ReadStatus::kOk) << r.error();
    EXPECT_FALSE(p.has_ts);  // SPB
    EXPECT_EQ(p.data.size(), 1290u);
    EXPECT_EQ(r.next(p), ReadStatus::kEnd) << r.error();
    EXPECT_EQ(r.skipped_blocks(), 2u);
}

TEST(PcapNg, TwoInterfacesOfDifferentResolution) { expect_two_interfaces(two_interfaces(false)); }
TEST(PcapNg, BigEndianSection) { expect_two_interfaces(two_interfaces(true)); }

TEST(PcapNg, BinaryResolutionAndOffset) {
    Builder b;
    b.shb();
    b.idb(kLinkEthernet, 0x80 | 10, 100);  // 2^-10 s, if_tsoffset 100 s
    b.epb(0, 1024 * 5 + 512, udp_frame(1, 1));
    Reader r;
    ASSERT_TRUE(r.open(b.f));
    Packet p;
    ASSERT_EQ(r.next(p), ReadStatus::kOk) << r.error();
    EXPECT_EQ(p.ts_ns, 105500000000);
}

TEST(PcapNg, TimestampsPast2262Saturate) {
    Builder b;
    b.shb();
    b.idb(kLinkEthernet, -1, INT64_MAX / 2);  // absurd if_tsoffset
    b.epb(0, UINT64_MAX, udp_frame(1, 1));
    Reader r;
    ASSERT_TRUE(r.open(b.f));
    Packet p;
    ASSERT_EQ(r.next(p), ReadStatus::kOk);
    EXPECT_EQ(p.ts_ns, INT64_MAX);
}

TEST(PcapNg, SecondSectionResetsInterfaces) {
    Builder b;
    b.shb();
    b.idb(kLinkEthernet, 9);
    b.shb();
    b.epb(0, 1, udp_frame(1, 1));  // interface 0 of the new section was never described
    Reader r;
    ASSERT_TRUE(r.open(b.f));
    Packet p;
    EXPECT_EQ(r.next(p), ReadStatus::kError);
    EXPECT_NE(r.error().find("unknown interface"), std::string::npos) << r.error();
}

TEST(PcapNg, MalformedBlocksNameOffsets) {
    const auto good = two_interfaces(false);
    const size_t idb0 = 28;  // after the 28-byte SHB
    {
        auto f = good;
        store_le32(&f[idb0 + 4], 13);  // not a multiple of 4
        Reader r;
        ASSERT_TRUE(r.open(f));
        Packet p;
        EXPECT_EQ(r.next(p), ReadStatus::kError);
        EXPECT_NE(r.error().find("at byte " + std::to_string(idb0 + 4)), std::string::npos)
            << r.error();
    }
    {
        auto f = good;
        f[idb0 + 20 + 3] ^= 0x01;  // IDB trailing length (block is 24 bytes) differs
        Reader r;
        ASSERT_TRUE(r.open(f));
        Packet p;
        EXPECT_EQ(r.next(p), ReadStatus::kError);
        EXPECT_NE(r.error().find("trailing length"), std::string::npos) << r.error();
    }
    {
        auto f = good;
        f[8] = 0x00;  // byte-order magic
        Reader r;
        ASSERT_TRUE(r.open(f));
        Packet p;
        EXPECT_EQ(r.next(p), ReadStatus::kError);
        EXPECT_NE(r.error().find("at byte 8"), std::string::npos) << r.error();
    }
    {
        // Truncated last block: the packets before it are kept.
        Reader r;
        ASSERT_TRUE(r.open(std::span<const uint8_t>(good).first(good.size() - 7)));
        Packet p;
        EXPECT_EQ(r.next(p), ReadStatus::kOk);
        EXPECT_EQ(r.next(p), ReadStatus::kOk);
        EXPECT_EQ(r.next(p), ReadStatus::kTruncated);
        EXPECT_NE(r.error().find("at byte"), std::string::npos);
    }
}

TEST(PcapNg, HugeCaplenInsideBlockIsAnError) {
    Builder b;
    b.shb();
    b.idb(kLinkEthernet, -1);
    b.epb(0, 1, udp_frame(1, 1));
    const size_t epb = 28 + 24;  // SHB 28, IDB 24
    store_le32(&b.f[epb + 20], 0x00FFFFFF);
    Reader r;
    ASSERT_TRUE(r.open(b.f));
    Packet p;
    EXPECT_EQ(r.next(p), ReadStatus::kError);
    EXPECT_NE(r.error().find("at byte " + std::to_string(epb + 20)), std::string::npos)
        << r.error();
}

}  // namespace
}  // namespace tumble::pcap
