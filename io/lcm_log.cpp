#include "io/lcm_log.hpp"

#include <algorithm>
#include <array>

#include "util/bytes.hpp"

namespace tumble::io {

namespace {
constexpr uint32_t kSync = 0xEDA1DA01U;
constexpr std::size_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
constexpr int32_t kMaxChannel = 256;            // LCM channel names are < 64 bytes
constexpr int32_t kMaxData = 64 * 1024 * 1024;  // far above any rig message
}  // namespace

LogReader::~LogReader() {
    if (f_) std::fclose(f_);
}

bool LogReader::open(const std::string& path) {
    path_ = path;
    f_ = std::fopen(path.c_str(), "rb");
    if (!f_) {
        error_ = "cannot open " + path;
        return false;
    }
    std::fseek(f_, 0, SEEK_END);
    const long sz = std::ftell(f_);
    size_ = sz > 0 ? static_cast<uint64_t>(sz) : 0;
    std::fseek(f_, 0, SEEK_SET);
    return true;
}

bool LogReader::read(void* dst, std::size_t n) {
    if (n == 0) return true;
    if (std::fread(dst, 1, n, f_) != n) return false;
    pos_ += n;
    return true;
}

bool LogReader::seek(uint64_t pos) {
    if (std::fseek(f_, static_cast<long>(pos), SEEK_SET) != 0) return false;
    pos_ = pos;
    return true;
}

bool LogReader::header_at(uint64_t pos, int64_t* num) {
    std::array<uint8_t, kHeaderBytes> h{};
    if (!seek(pos) || !read(h.data(), h.size()) || !sane(h.data(), pos)) return false;
    if (num) *num = static_cast<int64_t>(load_be64(h.data() + 4));
    return true;
}

bool LogReader::sane(const uint8_t* h, uint64_t at) const {
    const auto clen = static_cast<int32_t>(load_be32(h + 20));
    const auto dlen = static_cast<int32_t>(load_be32(h + 24));
    return load_be32(h) == kSync && clen > 0 && clen <= kMaxChannel && dlen >= 0 &&
           dlen <= kMaxData &&
           at + kHeaderBytes + static_cast<uint64_t>(clen) + static_cast<uint64_t>(dlen) <= size_;
}

// Event numbers count up by one in a log (LCM's logger and rigd's both), so the event after
// this one is number num + 1. A length is trusted when the header at its end is whole and so
// numbered, or else when no header so numbered lies inside the span it claims (the end is still
// a whole header: a log numbered otherwise). Failing both, the log goes on at the first header
// inside so numbered, else at the first whole one (the damaged length claimed too much). An
// intact log costs one header read per event.
uint64_t LogReader::header_inside(uint64_t at, uint64_t end, const LogEvent& ev, int64_t num) {
    if (end + kHeaderBytes > size_) return 0;  // the last event, or a tail shorter than a header
    int64_t next = 0;
    const bool end_whole = header_at(end, &next);
    if (end_whole && next == num + 1) return 0;
    // Channel and data as one span (a header can straddle them); rare, so a copy is fine.
    std::vector<uint8_t> span(ev.channel.begin(), ev.channel.end());
    span.insert(span.end(), ev.data.begin(), ev.data.end());
    const uint64_t body = at + kHeaderBytes;
    uint64_t first = 0;
    for (std::size_t i = 0; i + 4 <= span.size(); ++i) {
        int64_t n = 0;
        if (load_be32(span.data() + i) != kSync || !header_at(body + i, &n)) continue;
        if (n == num + 1) return body + i;
        if (first == 0) first = body + i;
    }
    return end_whole ? 0 : first;
}

// The first whole event header at or after pos, or 0 (the reader's position is then anywhere).
uint64_t LogReader::header_after(uint64_t pos) {
    std::vector<uint8_t> buf(64 * 1024);
    while (pos + kHeaderBytes <= size_) {
        const std::size_t n = static_cast<std::size_t>(std::min<uint64_t>(buf.size(), size_ - pos));
        if (!seek(pos) || !read(buf.data(), n)) return 0;
        for (std::size_t i = 0; i + 4 <= n; ++i)
            if (load_be32(buf.data() + i) == kSync && header_at(pos + i, nullptr)) return pos + i;
        pos += n - 3;  // a sync word across the chunk boundary is seen in the next chunk
    }
    return 0;
}

bool LogReader::next(LogEvent& ev) {
    warnings_.clear();
    if (!f_) return false;
    uint64_t hunt_from = 0;
    bool hunting = false;
    while (true) {
        const uint64_t at = pos_;
        std::array<uint8_t, kHeaderBytes> h{};
        if (!read(h.data(), h.size())) {
            if (at < size_) {
                truncated_ = true;
                warnings_.push_back("log truncated: " + std::to_string(size_ - at) +
                                    " bytes at offset " + std::to_string(at) + " after event " +
                                    std::to_string(last_event_) +
                                    " are not a whole event header: ignored");
            }
            return false;
        }
        const uint32_t sync = load_be32(h.data());
        const auto num = static_cast<int64_t>(load_be64(h.data() + 4));
        const auto ts = static_cast<int64_t>(load_be64(h.data() + 12));
        const auto clen = static_cast<int32_t>(load_be32(h.data() + 20));
        const auto dlen = static_cast<int32_t>(load_be32(h.data() + 24));
        const bool sane =
            sync == kSync && clen > 0 && clen <= kMaxChannel && dlen >= 0 && dlen <= kMaxData;
        if (!sane) {
            // Corrupt: drop one byte and look for the next sync word (a byte lexer).
            if (!hunting) {
                hunting = true;
                hunt_from = at;
                ++resyncs_;
            }
            if (!seek(at + 1)) return false;
            continue;
        }
        if (at + kHeaderBytes + static_cast<uint64_t>(clen) + static_cast<uint64_t>(dlen) > size_) {
            if (hunting) {  // a sync word inside garbage: keep hunting
                if (!seek(at + 1)) return false;
                continue;
            }
            // Past the end: a damaged length unless no event header follows (a cut last event).
            if (const uint64_t later = header_after(at + 1); later != 0) {
                hunting = true;
                hunt_from = at;
                ++resyncs_;
                if (!seek(later)) return false;
                continue;
            }
            truncated_ = true;
            warnings_.push_back("log truncated: event " + std::to_string(num) + " at offset " +
                                std::to_string(at) + " (t=" + std::to_string(ts) + " us) needs " +
                                std::to_string(clen + dlen) + " bytes, the file has " +
                                std::to_string(size_ - at - kHeaderBytes) + ": ignored");
            return false;
        }
        const uint64_t end =
            at + kHeaderBytes + static_cast<uint64_t>(clen) + static_cast<uint64_t>(dlen);
        ev.channel.resize(static_cast<std::size_t>(clen));
        ev.data.resize(static_cast<std::size_t>(dlen));
        if (!read(ev.channel.data(), ev.channel.size()) || !read(ev.data.data(), ev.data.size())) {
            truncated_ = true;
            warnings_.push_back("log read error at offset " + std::to_string(at));
            return false;
        }
        // A length is trusted only when it lands on the next event (or the end of the file): a
        // damaged length would otherwise swallow the events after it. A whole event header
        // inside the claimed span says the length is wrong: this event is corrupt, and the
        // reader goes on from that header.
        if (const uint64_t inner = header_inside(at, end, ev, num); inner != 0) {
            if (!hunting) {
                hunting = true;
                hunt_from = at;
                ++resyncs_;
            }
            if (!seek(inner)) return false;
            continue;
        }
        if (!seek(end)) return false;
        if (hunting) {
            skipped_ += at - hunt_from;
            warnings_.push_back(
                "log corrupt: " + std::to_string(at - hunt_from) + " bytes skipped at offset " +
                std::to_string(hunt_from) + " after event " + std::to_string(last_event_) +
                " (no valid event header); resynchronised at event " + std::to_string(num));
        }
        ev.event_num = num;
        ev.timestamp_us = ts;
        ev.offset = at;
        last_event_ = num;
        return true;
    }
}

}  // namespace tumble::io
