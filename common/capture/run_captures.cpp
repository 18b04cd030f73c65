#include "capture/run_captures.hpp"

#include <algorithm>

#include "capture/serial_capture.hpp"
#include "pcap/net.hpp"
#include "pcap/pcap.hpp"
#include "rs16/constants.hpp"

namespace tumble::capture {

bool load_serial_capture(std::span<const uint8_t> file,
                         std::vector<TimedBytes>* out,
                         std::string* error) {
    if (!is_capture(file)) {
        *error = "not a TBLCAP1 serial capture";
        return false;
    }
    Reader r(file);
    Chunk c;
    for (;;) {
        const ReadStatus st = r.next(c);
        if (st == ReadStatus::kEnd) return true;
        if (st == ReadStatus::kTruncated) {
            *error = "cut mid-record at byte " + std::to_string(r.offset());
            return true;
        }
        if (st == ReadStatus::kBadLength) {
            *error = "bad record length at byte " + std::to_string(r.offset());
            return false;
        }
        out->push_back({c.recv_ns, c.bytes});
    }
}

bool load_rs16_pcap(std::span<const uint8_t> file,
                    std::vector<Rs16Datagram>* out,
                    Rs16LoadCounters* counters,
                    std::string* error) {
    pcap::Reader r;
    if (!r.open(file)) {
        *error = r.error();
        return false;
    }
    pcap::Packet pk;
    for (;;) {
        const pcap::ReadStatus st = r.next(pk);
        if (st == pcap::ReadStatus::kEnd) return true;
        if (st == pcap::ReadStatus::kTruncated) {
            *error = "last record cut at byte " + std::to_string(r.offset());
            return true;
        }
        if (st == pcap::ReadStatus::kError) {
            *error = r.error();
            return false;
        }
        pcap::UdpDatagram d;
        if (pcap::parse_udp(pk.link_type, pk.data, d) != pcap::NetStatus::kOk ||
            d.payload.size() != rs16::kPacketBytes) {
            ++counters->skipped;
            continue;
        }
        const bool msop =
            std::equal(rs16::kMsopMagic.begin(), rs16::kMsopMagic.end(), d.payload.begin());
        const bool difop =
            std::equal(rs16::kDifopMagic.begin(), rs16::kDifopMagic.end(), d.payload.begin());
        if (!msop && !difop) {
            ++counters->skipped;
            continue;
        }
        ++(difop ? counters->difop : counters->msop);
        out->push_back({pk.ts_ns, difop, d.src_ip, d.src_port, d.payload});
    }
}

}  // namespace tumble::capture
