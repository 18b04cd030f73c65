// rigdecode vn100: one flat JSON line per VN-100 frame (docs/protocols/vn100.md lists the keys).
//   binary: "type":"binary", "length", "groups", "group_fields", one key per field, "hex"
//   ascii:  "type":"ascii", "sentence", "checksum", "checksum_ok", and the reply's parts
// Field keys: the Common group's names bare, IMU-group fields prefixed "imu_", Attitude-group
// fields prefixed "attitude_" (accel vs imu_accel, attitude_yaw_pitch_roll).
#include <string>

#include "rigdecode.hpp"
#include "util/hex.hpp"
#include "vn100/vn_ascii.hpp"
#include "vn100/vn_binary.hpp"
#include "vn100/vn_framer.hpp"

namespace tumble::rigdecode {

namespace {

using namespace tumble::vn100;

const char* group_prefix(int g) {
    switch (g) {
        case kCommon:
            return "";
        case kImu:
            return "imu_";
        case kAttitude:
            return "attitude_";
        default:
            return "group_";
    }
}

struct Stats {
    uint64_t binary_frames = 0;
    uint64_t unsupported = 0;  // CRC-valid packets with groups or fields a VN-100 lacks
    uint64_t errors = 0;       // $VNERR replies
};

void put_part(JsonLine& j, const FieldPart& part, Packet& p) {
    const std::string key = std::string(group_prefix(part.group)) + part.key;
    const void* v = part.at(p);
    switch (part.kind) {
        case PartKind::kU8:
            j.str(key, to_hex({static_cast<const uint8_t*>(v), part.count}));
            break;
        case PartKind::kU16:
            j.num(key, uint32_t{*static_cast<const uint16_t*>(v)});
            break;
        case PartKind::kU32:
            j.num(key, *static_cast<const uint32_t*>(v));
            break;
        case PartKind::kU64:
            j.num(key, *static_cast<const uint64_t*>(v));
            break;
        case PartKind::kF32: {
            const auto* f = static_cast<const float*>(v);
            if (part.count == 1)
                j.num(key, *f);
            else
                j.array(key, std::span<const float>(f, part.count));
            break;
        }
    }
}

void put_binary(JsonLine& j, const Frame& fr, Stats& st) {
    ++st.binary_frames;
    Header h;
    // The framer verified this header; no cap is needed to read it again.
    parse_header(fr.bytes, SIZE_MAX, h);
    j.num("length", uint64_t{fr.bytes.size()});
    j.num("groups", uint32_t{h.sel.groups});
    uint32_t words[kNumGroups];
    size_t n = 0;
    for (int g = 0; g < kNumGroups; ++g)
        if (h.sel.groups & group_bit(g)) words[n++] = h.sel.fields[static_cast<size_t>(g)];
    j.array("group_fields", std::span<const uint32_t>(words, n));

    Packet p;
    const DecodeStatus s = decode_packet(fr.bytes, p);
    if (s == DecodeStatus::kOk) {
        for (const FieldPart& part : field_parts())
            if (p.sel.has(part.group, part.field)) put_part(j, part, p);
    } else {
        ++st.unsupported;
        j.str("error", s == DecodeStatus::kUnsupported ? "unsupported" : "undecodable");
    }
}

const char* checksum_name(ChecksumKind k) {
    switch (k) {
        case ChecksumKind::kXor8:
            return "xor8";
        case ChecksumKind::kCrc16:
            return "crc16";
        case ChecksumKind::kBypass:
            return "bypass";
    }
    return "?";
}

void put_ascii(JsonLine& j, const Frame& fr, Stats& st) {
    // The sentence without its "\r\n".
    const std::string_view text(reinterpret_cast<const char*>(fr.bytes.data()),
                                fr.bytes.size() - 2);
    j.str("sentence", text);
    j.str("checksum", checksum_name(fr.sentence.kind));
    j.boolean("checksum_ok", fr.sentence.checksum_ok);
    Reply r;
    if (!parse_reply(fr.sentence.body, r)) return;
    j.str("talker", r.talker);
    j.str("command", r.command);
    if (r.reg >= 0) j.num("register", int32_t{r.reg});
    if (r.is_error()) {
        ++st.errors;
        j.num("error_code", int32_t{r.error_code});
        const char* name = error_name(r.error_code);
        j.str("error_name", name ? name : "unknown");
    }
}

void print_frame(const Frame& fr,
                 const std::optional<int64_t>& recv_ns,
                 std::FILE* out,
                 Stats& st) {
    JsonLine j;
    j.str("type", fr.kind == FrameKind::kBinary ? "binary" : "ascii");
    // A frame is stamped with the chunk that completed it: when it became available.
    if (recv_ns) j.num("recv_ns", *recv_ns);
    if (fr.kind == FrameKind::kBinary) {
        put_binary(j, fr, st);
        j.str("hex", to_hex(fr.bytes));
    } else {
        put_ascii(j, fr, st);
    }
    std::fputs(j.finish().c_str(), out);
    std::fputc('\n', out);
}

}  // namespace

int decode_vn100(std::span<const SerialChunk> chunks, std::FILE* out, JsonLine& summary) {
    Framer framer;
    Stats st;
    std::optional<int64_t> last_ns;
    for (const SerialChunk& c : chunks) {
        last_ns = c.recv_ns;
        framer.feed(c.bytes, [&](const Frame& fr) { print_frame(fr, c.recv_ns, out, st); });
    }
    framer.finish([&](const Frame& fr) { print_frame(fr, last_ns, out, st); });

    const FramerCounters& k = framer.counters();
    const FramerStats& fs = framer.stats();
    summary.num("frames", k.frames)
        .num("binary_frames", st.binary_frames)
        .num("ascii_lines", k.ascii_lines)
        .num("checksum_errors", k.checksum_errors)
        .num("length_errors", k.length_errors)
        .num("resync_bytes", k.resync_bytes)
        .num("bytes_in", k.bytes_in)
        .num("overflow_bytes", k.overflow_bytes)
        .num("ascii_checksum_errors", fs.ascii_checksum_errors)
        .num("bad_sentences", fs.bad_sentences)
        .num("truncated_at_end", fs.truncated_at_end)
        .num("unsupported_packets", st.unsupported)
        .num("vnerr_replies", st.errors);
    return 0;
}

}  // namespace tumble::rigdecode
