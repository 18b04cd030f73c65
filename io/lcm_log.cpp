#include "io/lcm_log.hpp"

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
            truncated_ = true;
            warnings_.push_back("log truncated: event " + std::to_string(num) + " at offset " +
                                std::to_string(at) + " (t=" + std::to_string(ts) + " us) needs " +
                                std::to_string(clen + dlen) + " bytes, the file has " +
                                std::to_string(size_ - at - kHeaderBytes) + ": ignored");
            return false;
        }
        if (hunting) {
            skipped_ += at - hunt_from;
            warnings_.push_back(
                "log corrupt: " + std::to_string(at - hunt_from) + " bytes skipped at offset " +
                std::to_string(hunt_from) + " after event " + std::to_string(last_event_) +
                " (no valid event header); resynchronised at event " + std::to_string(num));
        }
        ev.channel.resize(static_cast<std::size_t>(clen));
        ev.data.resize(static_cast<std::size_t>(dlen));
        if (!read(ev.channel.data(), ev.channel.size()) || !read(ev.data.data(), ev.data.size())) {
            truncated_ = true;
            warnings_.push_back("log read error at offset " + std::to_string(at));
            return false;
        }
        ev.event_num = num;
        ev.timestamp_us = ts;
        ev.offset = at;
        last_event_ = num;
        return true;
    }
}

}  // namespace tumble::io
