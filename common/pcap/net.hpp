// Ethernet II (optional 802.1Q tags) / IPv4 / UDP: parse a captured frame, build one. No I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace tumble::pcap {

// Link types (tcpdump.org LINKTYPE_* values) the parser understands.
inline constexpr uint32_t kLinkEthernet = 1;    // DLT_EN10MB
inline constexpr uint32_t kLinkRaw = 101;       // LINKTYPE_RAW: starts at the IP header
inline constexpr uint32_t kLinkLinuxSll = 113;  // Linux "cooked" capture (tcpdump -i any)
inline constexpr uint32_t kLinkIpv4 = 228;      // LINKTYPE_IPV4

inline constexpr size_t kEthHeaderBytes = 14;
inline constexpr size_t kIpv4HeaderBytes = 20;  // without options
inline constexpr size_t kUdpHeaderBytes = 8;

enum class NetStatus : uint8_t {
    kOk,
    kUnsupportedLink,  // link type not in the list above
    kNotIpv4,          // another EtherType, or IP version != 4
    kNotUdp,           // IPv4, another protocol
    kFragment,         // IPv4 fragment: not reassembled, counted
    kTruncated,        // a header or the stated lengths run past the captured bytes
    kBadHeader,        // IHL < 5, UDP length < 8, total length < IHL
};
const char* net_status_name(NetStatus s);

struct UdpDatagram {
    uint32_t src_ip = 0;  // host byte order (192.168.1.200 = 0xC0A801C8)
    uint32_t dst_ip = 0;
    uint16_t src_port = 0;
    uint16_t dst_port = 0;
    std::span<const uint8_t> payload;
    bool ip_checksum_ok = false;
    int vlan_id = -1;  // outermost 802.1Q VLAN id, -1 when untagged
};

NetStatus parse_udp(uint32_t link_type, std::span<const uint8_t> frame, UdpDatagram& out);

// RFC 791 / RFC 768 one's-complement checksums.
uint16_t ipv4_header_checksum(std::span<const uint8_t> header);  // checksum field counted as is
uint16_t udp_checksum(uint32_t src_ip, uint32_t dst_ip, std::span<const uint8_t> udp);

struct UdpFrameSpec {
    std::array<uint8_t, 6> src_mac{0x00, 0x1C, 0x23, 0x17, 0x4A, 0xCC};
    std::array<uint8_t, 6> dst_mac{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
    uint32_t src_ip = 0xC0A801C8;  // 192.168.1.200, the RS-16 default (docs/protocols/rs16.md §4.3)
    uint32_t dst_ip = 0xC0A80166;  // 192.168.1.102
    uint16_t src_port = 6699;
    uint16_t dst_port = 6699;
    uint16_t ip_id = 0;
    uint8_t ttl = 64;
    bool udp_checksum = true;  // false: 0 (allowed for UDP over IPv4)
    int vlan_id = -1;          // >= 0: one 802.1Q tag
};

// Ethernet + IPv4 + UDP bytes in `out`; returns the frame length, or 0 when `out` is too small
// or the payload does not fit one unfragmented datagram.
size_t build_udp_frame(const UdpFrameSpec& spec,
                       std::span<const uint8_t> payload,
                       std::span<uint8_t> out);
inline constexpr size_t udp_frame_bytes(size_t payload, bool vlan) {
    return kEthHeaderBytes + (vlan ? 4 : 0) + kIpv4HeaderBytes + kUdpHeaderBytes + payload;
}

}  // namespace tumble::pcap
