#include "xbus/xbus_framer.hpp"

#include <algorithm>
#include <cstring>

#include "util/bytes.hpp"

namespace tumble::xbus {

namespace {

bool bid_accepted(uint8_t bid, const FramerParams& p) {
    return p.any_bid || bid == kBidMaster || bid == kBidFirst;
}

// docs/protocols/xbus.md §1.2: every byte after the preamble, checksum included, sums to 0 mod 256.
bool checksum_ok(std::span<const uint8_t> frame) {
    unsigned sum = 0;
    for (size_t i = 1; i < frame.size(); ++i) sum += frame[i];
    return (sum & 0xFFu) == 0;
}

}  // namespace

Candidate classify_candidate(std::span<const uint8_t> s,
                             const FramerParams& p,
                             size_t& frame_bytes) {
    if (s.size() < 2) return Candidate::kNeedMore;
    if (!bid_accepted(s[1], p)) return Candidate::kBadBid;
    if (s.size() < kHeaderBytes) return Candidate::kNeedMore;
    size_t header = kHeaderBytes;
    size_t data = s[3];
    if (s[3] == kLenExtended) {
        if (s.size() < kExtHeaderBytes) return Candidate::kNeedMore;
        header = kExtHeaderBytes;
        data = load_be16(s.data() + 4);
        // A short length in the extended form is not something a device sends [LL].
        if (data < kMinExtDataBytes) return Candidate::kBadLength;
    }
    if (data > p.max_data_bytes) return Candidate::kBadLength;
    const size_t total = header + data + 1;
    if (s.size() < total) return Candidate::kNeedMore;
    if (!checksum_ok(s.first(total))) return Candidate::kBadChecksum;
    frame_bytes = total;
    return Candidate::kFrame;
}

Framer::Framer(FramerParams p)
    : params_(p), max_frame_bytes_(kExtHeaderBytes + p.max_data_bytes + 1) {
    // A carry holds at most one unfinished candidate (< max frame) plus as many chunk bytes
    // again, so any candidate that starts in the carry is contiguous there.
    for (auto& c : carry_) c.resize(2 * max_frame_bytes_);
}

void Framer::reset() {
    cur_ = 0;
    carry_orig_ = carry_len_ = 0;
    chunk_ = {};
    pos_ = 0;
    finished_ = false;
    drained_ = true;
}

size_t Framer::pending_bytes() const { return carry_orig_ + chunk_.size() - pos_; }

Framer::Region Framer::at(size_t pos) const {
    if (pos < carry_orig_) return {carry_[cur_].data() + pos, carry_len_ - pos};
    const size_t off = pos - carry_orig_;
    return {chunk_.data() + off, chunk_.size() - off};
}

void Framer::save_tail(size_t keep_max) {
    if (chunk_.empty() && pos_ == 0) {
        // Nothing consumed since the last save: keep the buffer (and the views into it).
        drained_ = true;
        return;
    }
    std::span<const uint8_t> a, b;
    if (pos_ < carry_orig_) {
        a = std::span<const uint8_t>(carry_[cur_]).subspan(pos_, carry_len_ - pos_);
        b = chunk_.subspan(carry_len_ - carry_orig_);
    } else {
        b = chunk_.subspan(pos_ - carry_orig_);
    }
    size_t total = a.size() + b.size();
    if (total > keep_max) {
        // Only reached when feed() comes before the previous chunk was drained.
        size_t drop = total - keep_max;
        counters_.overflow_bytes += drop;
        const size_t from_a = std::min(drop, a.size());
        a = a.subspan(from_a);
        b = b.subspan(drop - from_a);
        total = keep_max;
    }
    auto& dst = carry_[cur_ ^ 1];
    if (!a.empty()) std::memcpy(dst.data(), a.data(), a.size());
    if (!b.empty()) std::memcpy(dst.data() + a.size(), b.data(), b.size());
    cur_ ^= 1;
    carry_orig_ = carry_len_ = total;
    chunk_ = {};
    pos_ = 0;
    drained_ = true;
}

size_t Framer::feed(std::span<const uint8_t> bytes) {
    if (!drained_) save_tail(max_frame_bytes_);
    counters_.bytes_in += bytes.size();
    finished_ = false;
    chunk_ = bytes;
    pos_ = 0;
    carry_len_ = carry_orig_;
    if (carry_orig_ > 0) {
        const size_t k = std::min(bytes.size(), max_frame_bytes_);
        if (k > 0) std::memcpy(carry_[cur_].data() + carry_orig_, bytes.data(), k);
        carry_len_ += k;
    }
    drained_ = false;
    return bytes.size();
}

void Framer::finish() {
    finished_ = true;
    drained_ = false;
}

bool Framer::next(FrameView& out) {
    for (;;) {
        const Region r = at(pos_);
        if (r.size == 0) {
            save_tail(max_frame_bytes_);
            return false;
        }
        if (r.data[0] != kPreamble) {
            // Hunt for the next preamble; stay inside the carry's own bytes so positions
            // past it are read from the chunk.
            size_t limit = r.size;
            if (pos_ < carry_orig_) limit = std::min(limit, carry_orig_ - pos_);
            const void* q = std::memchr(r.data, kPreamble, limit);
            const size_t skip =
                q ? static_cast<size_t>(static_cast<const uint8_t*>(q) - r.data) : limit;
            counters_.resync_bytes += skip;
            pos_ += skip;
            continue;
        }
        size_t n = 0;
        const Candidate c = classify_candidate({r.data, r.size}, params_, n);
        switch (c) {
            case Candidate::kFrame: {
                const std::span<const uint8_t> f(r.data, n);
                const size_t header = f[3] == kLenExtended ? kExtHeaderBytes : kHeaderBytes;
                out.bid = f[1];
                out.mid = f[2];
                out.frame = f;
                out.payload = f.subspan(header, n - header - 1);
                pos_ += n;
                ++counters_.frames;
                return true;
            }
            case Candidate::kNeedMore:
                if (!finished_) {
                    save_tail(max_frame_bytes_);
                    return false;
                }
                ++counters_.truncated_at_end;
                break;
            case Candidate::kBadBid: break;
            case Candidate::kBadLength: ++counters_.length_errors; break;
            case Candidate::kBadChecksum: ++counters_.checksum_errors; break;
        }
        // docs/protocols/xbus.md §4: drop only the preamble and rescan, never skip by an unverified
        // length.
        ++counters_.resync_bytes;
        ++pos_;
    }
}

size_t encode_frame(uint8_t mid,
                    std::span<const uint8_t> payload,
                    std::span<uint8_t> out,
                    uint8_t bid) {
    if (payload.size() > 0xFFFF) return 0;
    const size_t total = frame_bytes_for(payload.size());
    if (out.size() < total) return 0;
    size_t i = 0;
    out[i++] = kPreamble;
    out[i++] = bid;
    out[i++] = mid;
    if (payload.size() >= kMinExtDataBytes) {
        out[i++] = kLenExtended;
        store_be16(&out[i], static_cast<uint16_t>(payload.size()));
        i += 2;
    } else {
        out[i++] = static_cast<uint8_t>(payload.size());
    }
    if (!payload.empty()) std::memcpy(&out[i], payload.data(), payload.size());
    i += payload.size();
    unsigned sum = 0;
    for (size_t k = 1; k < i; ++k) sum += out[k];
    out[i++] = static_cast<uint8_t>((0x100u - (sum & 0xFFu)) & 0xFFu);
    return i;
}

}  // namespace tumble::xbus
