// The serial capture format of rigsim and rigreplay (docs/formats.md, "Serial capture"):
// every chunk a USB-serial read delivered, with its receive stamp on CLOCK_MONOTONIC.
//
//   file   := magic record*
//   magic  := "TBLCAP1\n"                       (8 bytes)
//   record := recv_ns:int64 LE, len:uint32 LE, bytes[len]   (len <= kMaxChunk)
//
// No I/O here: the reader walks a buffer, the writer appends to one.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tumble::capture {

inline constexpr char kMagic[9] = "TBLCAP1\n";
inline constexpr uint32_t kMaxChunk = 1u << 20;

struct Chunk {
    int64_t recv_ns = 0;
    std::span<const uint8_t> bytes;
    size_t offset = 0;  // byte offset of the record in the file
};

enum class ReadStatus { kOk, kEnd, kTruncated, kBadLength };

// True when the buffer starts with the capture magic.
bool is_capture(std::span<const uint8_t> file);

class Reader {
  public:
    explicit Reader(std::span<const uint8_t> file);
    // Next chunk; kEnd at a clean end, kTruncated / kBadLength with offset() naming the record.
    ReadStatus next(Chunk& out);
    size_t offset() const { return pos_; }

  private:
    std::span<const uint8_t> file_;
    size_t pos_;
};

class Writer {
  public:
    Writer();
    void append(int64_t recv_ns, std::span<const uint8_t> bytes);
    const std::vector<uint8_t>& bytes() const { return buf_; }

  private:
    std::vector<uint8_t> buf_;
};

}  // namespace tumble::capture
