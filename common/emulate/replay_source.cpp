#include "emulate/replay_source.hpp"

#include <algorithm>
#include <cmath>

#include "capture/serial_capture.hpp"
#include "pcap/net.hpp"
#include "pcap/pcap.hpp"
#include "rs16/constants.hpp"
#include "vn100/vn_framer.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::emulate {

bool load_serial_capture(std::span<const uint8_t> file,
                         std::vector<TimedBytes>* out,
                         std::string* error) {
    if (!capture::is_capture(file)) {
        *error = "not a TBLCAP1 serial capture";
        return false;
    }
    capture::Reader r(file);
    capture::Chunk c;
    for (;;) {
        const capture::ReadStatus st = r.next(c);
        if (st == capture::ReadStatus::kEnd) return true;
        if (st == capture::ReadStatus::kTruncated) {
            *error = "cut mid-record at byte " + std::to_string(r.offset());
            return true;
        }
        if (st == capture::ReadStatus::kBadLength) {
            *error = "bad record length at byte " + std::to_string(r.offset());
            return false;
        }
        out->push_back({c.recv_ns, c.bytes});
    }
}

namespace {

// End offsets of the sample frames in `file`. Each frame's bytes are an exact run of the
// file, so a forward search from the previous end finds where the framer took it from.
std::vector<size_t> sample_frame_ends(std::span<const uint8_t> file, RawStream kind) {
    std::vector<size_t> ends;
    size_t cursor = 0;
    const auto locate = [&](std::span<const uint8_t> frame) {
        const auto it = std::search(
            file.begin() + static_cast<long>(cursor), file.end(), frame.begin(), frame.end());
        if (it == file.end()) return;
        cursor = static_cast<size_t>(it - file.begin()) + frame.size();
        ends.push_back(cursor);
    };
    if (kind == RawStream::kXbus) {
        xbus::Framer f;
        f.feed(file);
        f.finish();
        xbus::FrameView v;
        while (f.next(v)) {
            if (v.mid == xbus::mid::kMtData2) locate(v.frame);
        }
    } else {
        vn100::Framer f;
        tumble::feed_all(f, file, [&](const vn100::Frame& fr) {
            if (fr.kind == vn100::FrameKind::kBinary) locate(fr.bytes);
        });
    }
    return ends;
}

}  // namespace

std::vector<TimedBytes> split_raw_stream(std::span<const uint8_t> file,
                                         RawStream kind,
                                         double rate_hz,
                                         int64_t t0_ns) {
    std::vector<TimedBytes> out;
    const std::vector<size_t> ends = sample_frame_ends(file, kind);
    const double period_ns = 1e9 / (rate_hz > 0 ? rate_hz : 100.0);
    size_t start = 0;
    for (size_t i = 0; i < ends.size(); ++i) {
        const size_t end = i + 1 == ends.size() ? file.size() : ends[i];
        out.push_back({t0_ns + std::llround(static_cast<double>(i) * period_ns),
                       file.subspan(start, end - start)});
        start = end;
    }
    if (ends.empty() && !file.empty()) out.push_back({t0_ns, file});
    return out;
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
        out->push_back({pk.ts_ns, difop, d.payload});
    }
}

}  // namespace tumble::emulate
