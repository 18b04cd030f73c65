// rigdecode: a capture to JSON lines. One translation unit per protocol prints that protocol's
// frames; main.cpp owns arguments, files and exit codes.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>

#include "util/json.hpp"

namespace tumble::rigdecode {

// A piece of a serial stream as one read delivered it; recv_ns when the capture has stamps.
struct SerialChunk {
    std::optional<int64_t> recv_ns;
    std::span<const uint8_t> bytes;
};

struct Options {
    bool points = false;  // rs16: one line per point instead of per packet
};

// Each prints one JSON object per frame on `out` and fills `summary` (at least frames,
// checksum_errors, resync_bytes). A frame's line carries "recv_ns" when its chunk had one.
// They return 0 when the input was read, whatever it held.
int decode_xbus(std::span<const SerialChunk> chunks, std::FILE* out, Json& summary);
int decode_vn100(std::span<const SerialChunk> chunks, std::FILE* out, Json& summary);
// `file` is a whole pcap or pcapng file; on a malformed file `error` says what and where and
// the return is 1.
int decode_rs16(std::span<const uint8_t> file,
                const Options& opt,
                std::FILE* out,
                Json& summary,
                std::string& error);

}  // namespace tumble::rigdecode
