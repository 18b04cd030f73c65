// libFuzzer: pcap and pcapng reader plus the Ethernet/IPv4/UDP parser. Every status must come
// back without a crash, and every packet span must lie inside the input.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "pcap/net.hpp"
#include "pcap/pcap.hpp"

using namespace tumble::pcap;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::span<const uint8_t> file(data, size);
    Reader r;
    if (!r.open(file)) return 0;
    Packet p;
    for (int i = 0; i < 100000 && r.next(p) == ReadStatus::kOk; ++i) {
        if (p.data.data() < data || p.data.data() + p.data.size() > data + size) std::abort();
        UdpDatagram d;
        if (parse_udp(p.link_type, p.data, d) == NetStatus::kOk) {
            if (d.payload.data() < p.data.data() ||
                d.payload.data() + d.payload.size() > p.data.data() + p.data.size())
                std::abort();
        }
    }
    return 0;
}
