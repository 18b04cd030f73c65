// Counters every byte-stream framer keeps (developers' guide rule 5: count every failure class).
#pragma once

#include <cstdint>

namespace tumble {

struct FramerCounters {
    uint64_t bytes_in = 0;         // bytes fed
    uint64_t frames = 0;           // frames whose checksum/CRC verified
    uint64_t checksum_errors = 0;  // candidates whose checksum/CRC failed
    uint64_t length_errors = 0;    // candidates with an impossible or capped length
    uint64_t resync_bytes = 0;     // bytes dropped while hunting for a frame
    uint64_t ascii_lines = 0;      // ASCII sentences found between binary frames (VN-100)
    uint64_t overflow_bytes = 0;   // bytes dropped because the framer's buffer was full
};

// Sum of two sets of counters: a device keeps its history across framer resets (reconnects).
inline FramerCounters operator+(const FramerCounters& a, const FramerCounters& b) {
    FramerCounters s;
    s.bytes_in = a.bytes_in + b.bytes_in;
    s.frames = a.frames + b.frames;
    s.checksum_errors = a.checksum_errors + b.checksum_errors;
    s.length_errors = a.length_errors + b.length_errors;
    s.resync_bytes = a.resync_bytes + b.resync_bytes;
    s.ascii_lines = a.ascii_lines + b.ascii_lines;
    s.overflow_bytes = a.overflow_bytes + b.overflow_bytes;
    return s;
}

}  // namespace tumble
