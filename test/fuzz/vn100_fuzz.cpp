// libFuzzer target: the VN-100 framer and every decoder behind it (docs/protocols/vn100.md §2).
// Invariants checked beyond "no crash": every byte is framed or counted, a decoded packet
// re-encodes to its own bytes, a parsed binary-output reply re-encodes to an equal config.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "vn100/vn_ascii.hpp"
#include "vn100/vn_binary.hpp"
#include "vn100/vn_framer.hpp"

namespace {

using namespace tumble::vn100;

void check(bool ok) {
    if (!ok) __builtin_trap();
}

void on_binary(std::span<const uint8_t> bytes) {
    Packet p;
    const DecodeStatus s = decode_packet(bytes, p);
    check(s == DecodeStatus::kOk || s == DecodeStatus::kUnsupported);
    if (s != DecodeStatus::kOk) return;
    uint8_t out[Framer::kBufferBytes];
    const size_t n = encode_packet(p, out);
    check(n == bytes.size() && std::memcmp(out, bytes.data(), n) == 0);
    (void)to_sample(p);
}

void on_ascii(const Sentence& s) {
    Reply r;
    if (!parse_reply(s.body, r)) return;
    int output = 0;
    BinaryOutputConfig cfg;
    if (parse_binary_output(r, output, cfg)) {
        const Command c = write_binary_output(output, cfg, ChecksumMode::kCrc16);
        check(c.len > 0);
        Sentence back;
        check(lex_sentence({reinterpret_cast<const uint8_t*>(c.buf.data()), c.len},
                           c.buf.size(),
                           back) == SentenceStatus::kOk &&
              back.checksum_ok);
        Reply r2;
        BinaryOutputConfig cfg2;
        int output2 = 0;
        check(parse_reply(back.body, r2) && parse_binary_output(r2, output2, cfg2));
        check(output2 == output && cfg2 == cfg);
    }
    if (r.is_error()) (void)error_name(r.error_code);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::span<const uint8_t> in(data, size);
    // The decoders on their own, on the raw input.
    Packet p;
    (void)decode_packet(in, p);
    Sentence s;
    (void)lex_sentence(in, kDefaultMaxSentenceBytes, s);

    // The framer, with read sizes taken from the input so splits land everywhere.
    Framer f;
    uint64_t framed = 0;
    const auto on = [&](const Frame& fr) {
        framed += fr.bytes.size();
        if (fr.kind == FrameKind::kBinary)
            on_binary(fr.bytes);
        else
            on_ascii(fr.sentence);
    };
    size_t at = 0;
    const size_t step = size ? 1 + data[0] % 61 : 1;
    while (at < size) {
        const size_t n = std::min(step, size - at);
        tumble::feed_all(f, in.subspan(at, n), on);
        at += n;
    }
    tumble::finish_all(f, on);
    const auto& k = f.counters();
    check(k.bytes_in == size);
    check(framed + k.resync_bytes == size);
    check(k.overflow_bytes == 0 && f.pending_bytes() == 0);
    return 0;
}
