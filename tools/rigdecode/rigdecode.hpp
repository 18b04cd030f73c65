// rigdecode: a capture to JSON lines. One translation unit per protocol prints that protocol's
// frames; main.cpp owns arguments, files and exit codes.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>

#include "util/framer_counters.hpp"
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

// Every frame of the serial stream, with the receive stamp of the chunk that completed it;
// a frame cut off at the end of the stream, with the last chunk's stamp.
template <typename Framer, typename OnFrame>
void frame_chunks(Framer& framer, std::span<const SerialChunk> chunks, OnFrame&& on_frame) {
    using Frame = typename Framer::frame_type;
    std::optional<int64_t> last_ns;
    for (const SerialChunk& c : chunks) {
        last_ns = c.recv_ns;
        feed_all(framer, c.bytes, [&](const Frame& f) { on_frame(f, c.recv_ns); });
    }
    finish_all(framer, [&](const Frame& f) { on_frame(f, last_ns); });
}

// The framer's rejected candidates, the keys both serial summaries share.
inline void put_candidate_errors(const FramerCounters& k, Json& summary) {
    summary["checksum_errors"] = k.checksum_errors;
    summary["length_errors"] = k.length_errors;
    summary["resync_bytes"] = k.resync_bytes;
}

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
