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

}  // namespace tumble::emulate
