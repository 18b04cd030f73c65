#include "pcap/net.hpp"

#include <algorithm>

#include "util/bytes.hpp"

namespace tumble::pcap {
namespace {

constexpr uint16_t kEtherIpv4 = 0x0800;
constexpr uint16_t kEtherVlan = 0x8100;
constexpr uint16_t kEtherQinQ = 0x88A8;
constexpr uint8_t kProtoUdp = 17;

uint32_t ones_sum(std::span<const uint8_t> b, uint32_t acc) {
    size_t i = 0;
    for (; i + 1 < b.size(); i += 2) acc += load_be16(b.data() + i);
    if (i < b.size()) acc += uint32_t{b[i]} << 8;
    return acc;
}

uint16_t fold(uint32_t acc) {
    while (acc >> 16) acc = (acc & 0xFFFFu) + (acc >> 16);
    return static_cast<uint16_t>(~acc & 0xFFFFu);
}

NetStatus parse_ipv4(std::span<const uint8_t> ip, UdpDatagram& out) {
    if (ip.size() < kIpv4HeaderBytes) return NetStatus::kTruncated;
    if ((ip[0] >> 4) != 4) return NetStatus::kNotIpv4;
    const size_t ihl = size_t{ip[0] & 0x0Fu} * 4;
    if (ihl < kIpv4HeaderBytes) return NetStatus::kBadHeader;
    if (ip.size() < ihl) return NetStatus::kTruncated;
    const size_t total = load_be16(ip.data() + 2);
    if (total < ihl) return NetStatus::kBadHeader;
    if (total > ip.size()) return NetStatus::kTruncated;  // snaplen cut the datagram
    const uint16_t frag = load_be16(ip.data() + 6);
    if ((frag & 0x2000u) || (frag & 0x1FFFu)) return NetStatus::kFragment;  // MF or offset
    if (ip[9] != kProtoUdp) return NetStatus::kNotUdp;
    out.ip_checksum_ok = fold(ones_sum(ip.first(ihl), 0)) == 0;
    out.src_ip = load_be32(ip.data() + 12);
    out.dst_ip = load_be32(ip.data() + 16);
    // Ethernet pads short frames: the IP total length, not the frame, bounds the datagram.
    const auto udp = ip.subspan(ihl, total - ihl);
    if (udp.size() < kUdpHeaderBytes) return NetStatus::kTruncated;
    const size_t udp_len = load_be16(udp.data() + 4);
    if (udp_len < kUdpHeaderBytes) return NetStatus::kBadHeader;
    if (udp_len > udp.size()) return NetStatus::kTruncated;
    out.src_port = load_be16(udp.data());
    out.dst_port = load_be16(udp.data() + 2);
    out.payload = udp.subspan(kUdpHeaderBytes, udp_len - kUdpHeaderBytes);
    return NetStatus::kOk;
}

}  // namespace

const char* net_status_name(NetStatus s) {
    switch (s) {
        case NetStatus::kOk: return "ok";
        case NetStatus::kUnsupportedLink: return "unsupported link type";
        case NetStatus::kNotIpv4: return "not IPv4";
        case NetStatus::kNotUdp: return "not UDP";
        case NetStatus::kFragment: return "IPv4 fragment";
        case NetStatus::kTruncated: return "truncated";
        case NetStatus::kBadHeader: return "bad header";
    }
    return "unknown";
}

NetStatus parse_udp(uint32_t link_type, std::span<const uint8_t> f, UdpDatagram& out) {
    out.vlan_id = -1;
    switch (link_type) {
        case kLinkRaw:
        case kLinkIpv4: return parse_ipv4(f, out);
        case kLinkLinuxSll: {
            if (f.size() < 16) return NetStatus::kTruncated;
            if (load_be16(f.data() + 14) != kEtherIpv4) return NetStatus::kNotIpv4;
            return parse_ipv4(f.subspan(16), out);
        }
        case kLinkEthernet: {
            if (f.size() < kEthHeaderBytes) return NetStatus::kTruncated;
            size_t pos = 12;
            uint16_t type = load_be16(f.data() + pos);
            // Up to two tags (802.1Q, or QinQ outer + 802.1Q inner).
            for (int tags = 0; (type == kEtherVlan || type == kEtherQinQ) && tags < 2; ++tags) {
                if (f.size() < pos + 6) return NetStatus::kTruncated;
                if (out.vlan_id < 0) out.vlan_id = load_be16(f.data() + pos + 2) & 0x0FFF;
                pos += 4;
                type = load_be16(f.data() + pos);
            }
            if (type != kEtherIpv4) return NetStatus::kNotIpv4;
            return parse_ipv4(f.subspan(pos + 2), out);
        }
        default: return NetStatus::kUnsupportedLink;
    }
}

uint16_t ipv4_header_checksum(std::span<const uint8_t> header) { return fold(ones_sum(header, 0)); }

uint16_t udp_checksum(uint32_t src_ip, uint32_t dst_ip, std::span<const uint8_t> udp) {
    uint32_t acc = (src_ip >> 16) + (src_ip & 0xFFFFu) + (dst_ip >> 16) + (dst_ip & 0xFFFFu);
    acc += kProtoUdp + static_cast<uint32_t>(udp.size());
    const uint16_t c = fold(ones_sum(udp, acc));
    return c == 0 ? 0xFFFF : c;  // RFC 768: a computed 0 is sent as all ones
}

size_t build_udp_frame(const UdpFrameSpec& s,
                       std::span<const uint8_t> payload,
                       std::span<uint8_t> out) {
    const bool vlan = s.vlan_id >= 0;
    const size_t n = udp_frame_bytes(payload.size(), vlan);
    const size_t ip_total = kIpv4HeaderBytes + kUdpHeaderBytes + payload.size();
    if (out.size() < n || ip_total > 0xFFFF) return 0;
    uint8_t* p = out.data();
    std::copy(s.dst_mac.begin(), s.dst_mac.end(), p);
    std::copy(s.src_mac.begin(), s.src_mac.end(), p + 6);
    size_t pos = 12;
    if (vlan) {
        store_be16(p + pos, kEtherVlan);
        store_be16(p + pos + 2, static_cast<uint16_t>(s.vlan_id & 0x0FFF));
        pos += 4;
    }
    store_be16(p + pos, kEtherIpv4);
    uint8_t* ip = p + pos + 2;
    ip[0] = 0x45;  // version 4, IHL 5
    ip[1] = 0;
    store_be16(ip + 2, static_cast<uint16_t>(ip_total));
    store_be16(ip + 4, s.ip_id);
    store_be16(ip + 6, 0x4000);  // don't fragment
    ip[8] = s.ttl;
    ip[9] = kProtoUdp;
    store_be16(ip + 10, 0);
    store_be32(ip + 12, s.src_ip);
    store_be32(ip + 16, s.dst_ip);
    store_be16(ip + 10, ipv4_header_checksum({ip, kIpv4HeaderBytes}));
    uint8_t* udp = ip + kIpv4HeaderBytes;
    const size_t udp_len = kUdpHeaderBytes + payload.size();
    store_be16(udp, s.src_port);
    store_be16(udp + 2, s.dst_port);
    store_be16(udp + 4, static_cast<uint16_t>(udp_len));
    store_be16(udp + 6, 0);
    std::copy(payload.begin(), payload.end(), udp + kUdpHeaderBytes);
    if (s.udp_checksum) store_be16(udp + 6, udp_checksum(s.src_ip, s.dst_ip, {udp, udp_len}));
    return n;
}

}  // namespace tumble::pcap
