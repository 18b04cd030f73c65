// Ethernet / 802.1Q / IPv4 / UDP parsing and building (pcap/net.hpp).
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "pcap/net.hpp"
#include "util/bytes.hpp"

namespace tumble::pcap {
namespace {

std::vector<uint8_t> frame(const UdpFrameSpec& s, std::span<const uint8_t> payload) {
    std::vector<uint8_t> f(udp_frame_bytes(payload.size(), s.vlan_id >= 0));
    EXPECT_EQ(build_udp_frame(s, payload, f), f.size());
    return f;
}

const std::array<uint8_t, 5> kPayload = {1, 2, 3, 4, 5};

TEST(PcapNet, Ipv4ChecksumKnownHeader) {
    // A textbook header with checksum B8 61 in place: folding it gives 0, zeroing it gives B861.
    std::array<uint8_t, 20> h = {0x45, 0x00, 0x00, 0x73, 0x00, 0x00, 0x40, 0x00, 0x40, 0x11,
                                 0xB8, 0x61, 0xC0, 0xA8, 0x00, 0x01, 0xC0, 0xA8, 0x00, 0xC7};
    EXPECT_EQ(ipv4_header_checksum(h), 0);
    h[10] = h[11] = 0;
    EXPECT_EQ(ipv4_header_checksum(h), 0xB861);
}

TEST(PcapNet, BuildThenParse) {
    UdpFrameSpec s;
    s.src_port = 6699;
    s.dst_port = 6700;
    s.ip_id = 77;
    const auto f = frame(s, kPayload);
    EXPECT_EQ(f.size(), 42u + 5u);
    UdpDatagram d;
    ASSERT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kOk);
    EXPECT_EQ(d.src_ip, 0xC0A801C8u);
    EXPECT_EQ(d.dst_ip, 0xC0A80166u);
    EXPECT_EQ(d.src_port, 6699);
    EXPECT_EQ(d.dst_port, 6700);
    EXPECT_TRUE(d.ip_checksum_ok);
    EXPECT_EQ(d.vlan_id, -1);
    ASSERT_EQ(d.payload.size(), 5u);
    EXPECT_TRUE(std::equal(d.payload.begin(), d.payload.end(), kPayload.begin()));
    // UDP checksum over pseudo-header + datagram verifies to zero (one's complement).
    const std::span<const uint8_t> udp(f.data() + 34, 13);
    EXPECT_NE(load_be16(udp.data() + 6), 0);
    EXPECT_EQ(udp_checksum(d.src_ip, d.dst_ip, udp), 0xFFFF);  // sum of all ones -> ~0 -> 0xFFFF
    s.udp_checksum = false;
    EXPECT_EQ(load_be16(frame(s, kPayload).data() + 40), 0);
}

TEST(PcapNet, VlanTagAndEthernetPadding) {
    UdpFrameSpec s;
    s.vlan_id = 42;
    auto f = frame(s, kPayload);
    f.resize(f.size() + 11, 0xEE);  // minimum-size padding after the datagram
    UdpDatagram d;
    ASSERT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kOk);
    EXPECT_EQ(d.vlan_id, 42);
    EXPECT_EQ(d.payload.size(), 5u);  // bounded by the IP length, not the frame
}

TEST(PcapNet, Ipv4OptionsAreSkipped) {
    auto f = frame(UdpFrameSpec{}, kPayload);
    // Insert 4 option bytes (NOP x4) after the 20-byte header: IHL 6, total +4.
    f.insert(f.begin() + 34, {0x01, 0x01, 0x01, 0x01});
    f[14] = 0x46;
    store_be16(&f[16], static_cast<uint16_t>(load_be16(&f[16]) + 4));
    store_be16(&f[24], 0);
    store_be16(&f[24], ipv4_header_checksum({f.data() + 14, 24}));
    UdpDatagram d;
    ASSERT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kOk);
    EXPECT_TRUE(d.ip_checksum_ok);
    EXPECT_EQ(d.src_port, 6699);
    EXPECT_EQ(d.payload[0], 1);
}

TEST(PcapNet, RefusesWhatItCannotUse) {
    const auto good = frame(UdpFrameSpec{}, kPayload);
    UdpDatagram d;
    auto f = good;
    store_be16(&f[20], 0x2000);  // more fragments
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kFragment);
    f = good;
    store_be16(&f[20], 0x0010);  // fragment offset
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kFragment);
    f = good;
    f[23] = 6;  // TCP
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kNotUdp);
    f = good;
    store_be16(&f[12], 0x0806);  // ARP
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kNotIpv4);
    f = good;
    f[14] = 0x44;  // IHL 4
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kBadHeader);
    f = good;
    f.resize(40);  // snaplen cut inside the datagram
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kTruncated);
    f = good;
    store_be16(&f[38], 4);  // UDP length < 8
    EXPECT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kBadHeader);
    f = good;
    f[25] ^= 0xFF;  // header checksum wrong: still parsed, flagged
    ASSERT_EQ(parse_udp(kLinkEthernet, f, d), NetStatus::kOk);
    EXPECT_FALSE(d.ip_checksum_ok);
    EXPECT_EQ(parse_udp(147, good, d), NetStatus::kUnsupportedLink);
    EXPECT_EQ(parse_udp(kLinkEthernet, std::span<const uint8_t>(good).first(10), d),
              NetStatus::kTruncated);
}

TEST(PcapNet, RawAndLinuxCookedLinks) {
    const auto eth = frame(UdpFrameSpec{}, kPayload);
    const std::span<const uint8_t> ip(eth.data() + 14, eth.size() - 14);
    UdpDatagram d;
    ASSERT_EQ(parse_udp(kLinkRaw, ip, d), NetStatus::kOk);
    EXPECT_EQ(d.dst_port, 6699);
    ASSERT_EQ(parse_udp(kLinkIpv4, ip, d), NetStatus::kOk);
    std::vector<uint8_t> sll(16, 0);
    store_be16(&sll[14], 0x0800);
    sll.insert(sll.end(), ip.begin(), ip.end());
    ASSERT_EQ(parse_udp(kLinkLinuxSll, sll, d), NetStatus::kOk);
    EXPECT_EQ(d.payload.size(), 5u);
}

}  // namespace
}  // namespace tumble::pcap
