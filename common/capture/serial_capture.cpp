#include "capture/serial_capture.hpp"

#include <cstring>

#include "util/bytes.hpp"

namespace tumble::capture {

namespace {
constexpr size_t kMagicLen = 8;
constexpr size_t kRecordHeader = 12;
}  // namespace

bool is_capture(std::span<const uint8_t> file) {
    return file.size() >= kMagicLen && std::memcmp(file.data(), kMagic, kMagicLen) == 0;
}

Reader::Reader(std::span<const uint8_t> file)
    : file_(file), pos_(is_capture(file) ? kMagicLen : 0) {}

ReadStatus Reader::next(Chunk& out) {
    if (pos_ == file_.size()) return ReadStatus::kEnd;
    if (file_.size() - pos_ < kRecordHeader) return ReadStatus::kTruncated;
    const uint8_t* p = file_.data() + pos_;
    const uint32_t len = load_le32(p + 8);
    if (len > kMaxChunk) return ReadStatus::kBadLength;
    if (file_.size() - pos_ - kRecordHeader < len) return ReadStatus::kTruncated;
    out.recv_ns = static_cast<int64_t>(load_le64(p));
    out.bytes = file_.subspan(pos_ + kRecordHeader, len);
    out.offset = pos_;
    pos_ += kRecordHeader + len;
    return ReadStatus::kOk;
}

Writer::Writer() { buf_.assign(kMagic, kMagic + kMagicLen); }

void Writer::append(int64_t recv_ns, std::span<const uint8_t> bytes) {
    const size_t at = buf_.size();
    buf_.resize(at + kRecordHeader + bytes.size());
    store_le64(buf_.data() + at, static_cast<uint64_t>(recv_ns));
    store_le32(buf_.data() + at + 8, static_cast<uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(buf_.data() + at + kRecordHeader, bytes.data(), bytes.size());
}

}  // namespace tumble::capture
