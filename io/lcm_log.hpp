// The one LCM log reader of tumble (rigmap, rigsaave, rigeval): reads an LCM log file directly (the
// LCM event log format: per event a 0xEDA1DA01 sync word, event number, timestamp [µs], channel
// length, data length, channel, data; big-endian). Unlike lcm::LogFile it says what went wrong and
// where: a corrupt header is skipped by hunting for the next sync word (counted, with the byte
// offset), a truncated last event ends the log with a warning.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace tumble::io {

struct LogEvent {
    int64_t event_num = 0;
    int64_t timestamp_us = 0;
    std::string channel;
    std::vector<uint8_t> data;
    uint64_t offset = 0;  ///< byte offset of the event in the file
};

class LogReader {
  public:
    LogReader() = default;
    ~LogReader();
    LogReader(const LogReader&) = delete;
    LogReader& operator=(const LogReader&) = delete;

    /// False (with error()) when the file cannot be opened.
    bool open(const std::string& path);
    /// The next event; false at the end. Problems found on the way go to warnings().
    bool next(LogEvent& ev);

    const std::string& error() const { return error_; }
    /// Warnings produced by the last next() call (cleared on each call).
    const std::vector<std::string>& warnings() const { return warnings_; }
    uint64_t bytes() const { return size_; }
    uint64_t position() const { return pos_; }
    uint64_t resyncs() const { return resyncs_; }
    uint64_t skipped_bytes() const { return skipped_; }
    bool truncated() const { return truncated_; }

  private:
    bool read(void* dst, std::size_t n);
    bool seek(uint64_t pos);
    bool sane(const uint8_t* header, uint64_t at) const;
    bool header_at(uint64_t pos, int64_t* num);
    uint64_t header_after(uint64_t pos);
    uint64_t header_inside(uint64_t at, uint64_t end, const LogEvent& ev, int64_t num);

    std::FILE* f_ = nullptr;
    std::string path_, error_;
    std::vector<std::string> warnings_;
    uint64_t size_ = 0, pos_ = 0, resyncs_ = 0, skipped_ = 0;
    int64_t last_event_ = -1;
    bool truncated_ = false;
};

}  // namespace tumble::io
