// Byte lexer for a VN-100 serial stream (docs/protocols/vn100.md §2.3, §4): binary output packets
// and ASCII sentences mixed with whatever else is on the line (logger text, other NMEA talkers).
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
    std::span<const uint8_t> bytes;  // the whole frame; valid until the next feed()
    Sentence sentence;               // kAscii: body and checksum result
};

// Detail beyond FramerCounters. How the shared counters are used here:
//   frames          binary packets with a good CRC + ASCII sentences with a good checksum
//   ascii_lines     every well-formed ASCII sentence delivered, good checksum or not
//   checksum_errors binary CRC failures + ASCII sentences with a wrong checksum
//   length_errors   binary headers with no derivable length or over the cap; '$' candidates
//                   with no terminator within the cap
//   resync_bytes    bytes not part of any delivered frame
//   overflow_bytes  stays 0: the buffer is larger than both caps, so feed() never drops
struct FramerStats {
    uint64_t binary_frames = 0;
    uint64_t ascii_checksum_errors = 0;
    uint64_t bad_sentences = 0;  // '$' candidates rejected for a bad byte or no checksum
};

class Framer {
  public:
    using frame_type = Frame;
    static constexpr size_t kBufferBytes = 4096;

    explicit Framer(const FramerParams& params = {});

    // The framer contract (util/framer_counters.hpp). feed() copies as many bytes as fit
    // into the fixed buffer and returns how many it took.
    size_t feed(std::span<const uint8_t> bytes);
    bool next(Frame& out);
    void finish() { eof_ = true; }
    void reset();

    const FramerCounters& counters() const { return counters_; }
    const FramerStats& stats() const { return stats_; }
    // Bytes held back waiting for the rest of a candidate.
    size_t pending_bytes() const { return end_ - begin_; }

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
