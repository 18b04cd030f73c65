// The one contract of tumble's byte-stream framers (xbus::Framer, vn100::Framer), and the
// counters every one keeps (count every failure class):
//   size_t feed(span)  takes up to all of the bytes and returns how many it took; the caller
//                      keeps what it fed alive and unchanged until next() has returned false
//   bool next(Frame&)  the next whole, checksum-verified frame; false when more input is needed.
//                      A frame's views are valid until the next feed()
//   void finish()      end of stream: a candidate still waiting for bytes is given up (counted
//                      in truncated_at_end, its bytes rescanned one at a time); call next()
//                      until false. A later feed() starts waiting normally again
//   void reset()       forget buffered bytes and the end-of-stream mark; the counters stay
//                      (a device's counters cover every connection)
//   pending_bytes()    bytes held back waiting for the rest of a candidate
//   counters()         FramerCounters below
//   frame_type         what next() fills
// A bad candidate drops one byte and the scan restarts after it.
#pragma once

#include <cstdint>
#include <span>

namespace tumble {

struct FramerCounters {
    uint64_t bytes_in = 0;          // bytes fed
    uint64_t frames = 0;            // frames whose checksum/CRC verified
    uint64_t checksum_errors = 0;   // candidates whose checksum/CRC failed
    uint64_t length_errors = 0;     // candidates with an impossible or capped length
    uint64_t resync_bytes = 0;      // bytes dropped while hunting for a frame
    uint64_t ascii_lines = 0;       // ASCII sentences found between binary frames (VN-100)
    uint64_t overflow_bytes = 0;    // bytes dropped because the framer's buffer was full
    uint64_t truncated_at_end = 0;  // candidates cut off by finish() (end of stream mid-frame)
};

// feed + next until `bytes` is consumed; on_frame(const Frame&) for every frame.
template <typename Framer, typename F>
void feed_all(Framer& framer, std::span<const uint8_t> bytes, F&& on_frame) {
    typename Framer::frame_type f;
    for (;;) {
        bytes = bytes.subspan(framer.feed(bytes));
        while (framer.next(f)) on_frame(static_cast<const typename Framer::frame_type&>(f));
        if (bytes.empty()) return;
    }
}

// finish + next until false.
template <typename Framer, typename F>
void finish_all(Framer& framer, F&& on_frame) {
    typename Framer::frame_type f;
    framer.finish();
    while (framer.next(f)) on_frame(static_cast<const typename Framer::frame_type&>(f));
}

}  // namespace tumble
