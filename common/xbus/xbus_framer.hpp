// Xbus byte lexer (docs/protocols/xbus.md §1.2): finds whole, checksum-verified frames in a byte
// stream that arrives in arbitrary chunks. No allocation after construction; every failure is
// counted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "util/framer_counters.hpp"

namespace tumble::xbus {

inline constexpr uint8_t kPreamble = 0xFA;
inline constexpr uint8_t kBidMaster = 0xFF;  // xbus.md §1.2: device-generated messages
inline constexpr uint8_t kBidFirst = 0x01;   // a stand-alone MT also answers BID 1
inline constexpr uint8_t kLenExtended = 0xFF;
inline constexpr size_t kHeaderBytes = 4;        // FA BID MID LEN
inline constexpr size_t kExtHeaderBytes = 6;     // FA BID MID FF LENH LENL
inline constexpr size_t kMinExtDataBytes = 255;  // [LL] extended length is 255..2048

struct FramerParams {
    size_t max_data_bytes = 2048;  // xbus.md §4 "Implications": cap Xbus lengths at 2048
    bool any_bid = false;          // false: only BID 0xFF and 0x01 start a candidate
};

// One frame, as views. Valid until the next feed() (the chunk given to feed() must outlive
// them too when the frame lies inside it).
struct FrameView {
    uint8_t bid = 0;
    uint8_t mid = 0;
    std::span<const uint8_t> payload;  // DATA only
    std::span<const uint8_t> frame;    // FA .. CHECKSUM
};

// What the lexer made of the bytes at a 0xFA (exposed for tests and the fuzzer).
enum class Candidate : uint8_t { kFrame, kNeedMore, kBadBid, kBadLength, kBadChecksum };

// Examines the candidate starting at s[0] (== kPreamble); `frame_bytes` is set for kFrame.
Candidate classify_candidate(std::span<const uint8_t> s,
                             const FramerParams& p,
                             size_t& frame_bytes);

class Framer {
  public:
    using frame_type = FrameView;
    explicit Framer(FramerParams p = {});

    // The framer contract (util/framer_counters.hpp). feed() takes every byte: frames are
    // views into the caller's bytes where they lie inside them (no copy).
    size_t feed(std::span<const uint8_t> bytes);
    bool next(FrameView& out);
    void finish();
    void reset();

    const FramerCounters& counters() const { return counters_; }
    // Bytes held back waiting for the rest of a candidate.
    size_t pending_bytes() const;
    const FramerParams& params() const { return params_; }

  private:
    struct Region {
        const uint8_t* data;
        size_t size;
    };
    Region at(size_t pos) const;
    void save_tail(size_t keep_max);

    FramerParams params_;
    size_t max_frame_bytes_;
    // Two carry buffers, used in turn, so a frame view into the previous one survives the
    // save of a new tail (views are promised to last until the next feed).
    std::vector<uint8_t> carry_[2];
    int cur_ = 0;
    size_t carry_orig_ = 0;  // bytes of carry_ that precede the chunk
    size_t carry_len_ = 0;   // carry_orig_ plus the chunk's first bytes copied behind them
    std::span<const uint8_t> chunk_;
    size_t pos_ = 0;  // scan position in the virtual stream carry[0..orig) ++ chunk
    bool finished_ = false;
    bool drained_ = true;
    FramerCounters counters_;
};

// Builds a frame: FA BID MID LEN [EXT] DATA CS. Returns bytes written, 0 when `out` is too
// small or the payload is longer than an extended length can say (65535).
size_t encode_frame(uint8_t mid,
                    std::span<const uint8_t> payload,
                    std::span<uint8_t> out,
                    uint8_t bid = kBidMaster);
// Bytes encode_frame needs for a payload of `data_bytes`.
constexpr size_t frame_bytes_for(size_t data_bytes) {
    return (data_bytes >= kMinExtDataBytes ? kExtHeaderBytes : kHeaderBytes) + data_bytes + 1;
}

}  // namespace tumble::xbus
