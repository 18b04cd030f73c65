// Byte lexer for a VN-100 serial stream (imu.md §2.3, §4): binary output packets and ASCII
// sentences mixed with whatever else is on the line (logger text, other NMEA talkers).
//
// Rules (docs/protocols/vn100.md): every 0xFA starts a binary candidate whose length comes
// from its group and field bits, capped; the CRC is verified before the candidate's length is
// trusted; every '$' starts an ASCII candidate that must be printable up to "*CS\r\n". A bad
// candidate drops ONE byte and the scan restarts after it, so a real frame that began inside
// the bad one is still found. Fixed buffer, no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "util/framer_counters.hpp"
#include "vn100/vn_ascii.hpp"
#include "vn100/vn_binary.hpp"

namespace tumble::vn100 {

struct FramerParams {
    size_t max_packet_bytes = kDefaultMaxPacketBytes;      // binary cap (VNPL: 600)
    size_t max_sentence_bytes = kDefaultMaxSentenceBytes;  // ASCII cap, '$' through "\r\n"
};

enum class FrameKind : uint8_t { kBinary, kAscii };

struct Frame {
    FrameKind kind = FrameKind::kBinary;
    std::span<const uint8_t> bytes;  // the whole frame; valid until the next push()
    Sentence sentence;               // kAscii: body and checksum result
};

// Detail beyond FramerCounters. How the shared counters are used here:
//   frames          binary packets with a good CRC + ASCII sentences with a good checksum
//   ascii_lines     every well-formed ASCII sentence delivered, good checksum or not
//   checksum_errors binary CRC failures + ASCII sentences with a wrong checksum
//   length_errors   binary headers with no derivable length or over the cap; '$' candidates
//                   with no terminator within the cap
//   resync_bytes    bytes not part of any delivered frame
//   overflow_bytes  stays 0: the buffer is larger than both caps, so push() never drops
struct FramerStats {
    uint64_t binary_frames = 0;
    uint64_t ascii_checksum_errors = 0;
    uint64_t bad_sentences = 0;     // '$' candidates rejected for a bad byte or no checksum
    uint64_t truncated_at_end = 0;  // candidates cut off by finish()
};

class Framer {
  public:
    static constexpr size_t kBufferBytes = 4096;

    explicit Framer(const FramerParams& params = {});

    // Copies as many bytes as fit into the buffer and returns how many were taken.
    size_t push(std::span<const uint8_t> bytes);
    // The next frame from the buffered bytes; false when more input is needed.
    bool next(Frame& out);
    // End of stream: candidates still waiting for bytes are dropped (one byte each, with
    // rescan) by the following next() calls. A later feed() starts waiting normally again.
    void finish() { eof_ = true; }
    // Forget buffered bytes and the end-of-stream mark; counters stay.
    void reset();

    // push + next until `bytes` is consumed; on_frame(const Frame&) for every frame.
    template <typename F>
    void feed(std::span<const uint8_t> bytes, F&& on_frame) {
        Frame f;
        for (;;) {
            bytes = bytes.subspan(push(bytes));
            while (next(f)) on_frame(static_cast<const Frame&>(f));
            if (bytes.empty()) return;
        }
    }
    // finish + drain.
    template <typename F>
    void finish(F&& on_frame) {
        finish();
        Frame f;
        while (next(f)) on_frame(static_cast<const Frame&>(f));
    }

    const FramerCounters& counters() const { return counters_; }
    const FramerStats& stats() const { return stats_; }
    size_t buffered() const { return end_ - begin_; }

  private:
    enum class Step { kFrame, kWait, kDropped };
    Step try_binary(std::span<const uint8_t> avail, Frame& out);
    Step try_ascii(std::span<const uint8_t> avail, Frame& out);
    Step wait_or_truncate();
    Step drop_one();

    FramerParams params_;
    std::array<uint8_t, kBufferBytes> buf_{};
    size_t begin_ = 0;
    size_t end_ = 0;
    bool eof_ = false;
    FramerCounters counters_;
    FramerStats stats_;
};

}  // namespace tumble::vn100
