#include "vn100/vn_framer.hpp"

#include <algorithm>
#include <cstring>

#include "vn100/crc16.hpp"

namespace tumble::vn100 {

Framer::Framer(const FramerParams& params) : params_(params) {
    // A cap beyond the buffer could never be met; clamp so feed() always makes progress.
    params_.max_packet_bytes = std::min(params_.max_packet_bytes, kBufferBytes);
    params_.max_sentence_bytes = std::min(params_.max_sentence_bytes, kBufferBytes);
}

void Framer::reset() {
    begin_ = end_ = 0;
    eof_ = false;
}

size_t Framer::feed(std::span<const uint8_t> bytes) {
    if (bytes.empty()) return 0;
    eof_ = false;  // after finish(), new bytes: candidates wait for their rest again
    if (kBufferBytes - end_ < bytes.size() && begin_ > 0) {
        // Frames handed out point into buf_; they are valid only until this feed().
        std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
        end_ -= begin_;
        begin_ = 0;
    }
    const size_t n = std::min(bytes.size(), kBufferBytes - end_);
    std::memcpy(buf_.data() + end_, bytes.data(), n);
    end_ += n;
    counters_.bytes_in += n;
    return n;
}

Framer::Step Framer::drop_one() {
    ++begin_;
    ++counters_.resync_bytes;
    return Step::kDropped;
}

// A candidate that needs more bytes waits, unless the stream has ended.
Framer::Step Framer::wait_or_truncate() {
    if (!eof_) return Step::kWait;
    ++counters_.truncated_at_end;
    return drop_one();
}

Framer::Step Framer::try_binary(std::span<const uint8_t> avail, Frame& out) {
    Header h;
    switch (parse_header(avail, params_.max_packet_bytes, h)) {
        case HeaderStatus::kOk: break;
        case HeaderStatus::kNeedMore: return wait_or_truncate();
        default:
            // No length to trust (unknown or extension bits, empty selection) or over the cap.
            ++counters_.length_errors;
            return drop_one();
    }
    if (avail.size() < h.packet_bytes) return wait_or_truncate();
    const auto packet = avail.first(h.packet_bytes);
    // CRC over group byte .. CRC is 0 for a valid packet (docs/protocols/vn100.md §2.4).
    if (crc16(packet.subspan(1)) != 0) {
        ++counters_.checksum_errors;
        return drop_one();
    }
    out.kind = FrameKind::kBinary;
    out.bytes = packet;
    out.sentence = Sentence{};
    begin_ += packet.size();
    ++counters_.frames;
    ++stats_.binary_frames;
    return Step::kFrame;
}

Framer::Step Framer::try_ascii(std::span<const uint8_t> avail, Frame& out) {
    Sentence s;
    switch (lex_sentence(avail, params_.max_sentence_bytes, s)) {
        case SentenceStatus::kOk: break;
        case SentenceStatus::kNeedMore: return wait_or_truncate();
        case SentenceStatus::kTooLong: ++counters_.length_errors; return drop_one();
        default: ++stats_.bad_sentences; return drop_one();
    }
    // A well-formed sentence is all printable, so no binary packet can start inside it: it
    // is consumed whole even when its checksum is wrong.
    out.kind = FrameKind::kAscii;
    out.bytes = avail.first(s.bytes);
    out.sentence = s;
    begin_ += s.bytes;
    ++counters_.ascii_lines;
    if (s.checksum_ok) {
        ++counters_.frames;
    } else {
        ++counters_.checksum_errors;
        ++stats_.ascii_checksum_errors;
    }
    return Step::kFrame;
}

bool Framer::next(Frame& out) {
    while (begin_ < end_) {
        const std::span<const uint8_t> avail(buf_.data() + begin_, end_ - begin_);
        const uint8_t c = avail[0];
        Step step;
        if (c == kSync) {
            step = try_binary(avail, out);
        } else if (c == '$') {
            step = try_ascii(avail, out);
        } else {
            // Skip the run of bytes that cannot start a frame.
            size_t n = 1;
            while (n < avail.size() && avail[n] != kSync && avail[n] != '$') ++n;
            begin_ += n;
            counters_.resync_bytes += n;
            continue;
        }
        if (step == Step::kFrame) return true;
        if (step == Step::kWait) return false;
    }
    return false;
}

}  // namespace tumble::vn100
