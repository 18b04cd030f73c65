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
        case kCommon: return "";
        case kImu: return "imu_";
        case kAttitude: return "attitude_";
        default: return "group_";
    }
}

struct Stats {
    uint64_t binary_frames = 0;
    uint64_t unsupported = 0;  // CRC-valid packets with groups or fields a VN-100 lacks
    uint64_t errors = 0;       // $VNERR replies
};

void put_part(Json& j, const FieldPart& part, Packet& p) {
    const std::string key = std::string(group_prefix(part.group)) + part.key;
    const void* v = part.at(p);
    switch (part.kind) {
        case PartKind::kU8: j[key] = to_hex({static_cast<const uint8_t*>(v), part.count}); break;
        case PartKind::kU16: j[key] = uint32_t{*static_cast<const uint16_t*>(v)}; break;
        case PartKind::kU32: j[key] = *static_cast<const uint32_t*>(v); break;
        case PartKind::kU64: j[key] = *static_cast<const uint64_t*>(v); break;
        case PartKind::kF32: {
            const auto* f = static_cast<const float*>(v);
            if (part.count == 1)
                j[key] = float_shortest(*f);
            else
                j[key] = json_array(std::span<const float>(f, part.count));
            break;
        }
    }
}

void put_binary(Json& j, const Frame& fr, Stats& st) {
    ++st.binary_frames;
    Header h;
    // The framer verified this header; no cap is needed to read it again.
    parse_header(fr.bytes, SIZE_MAX, h);
    j["length"] = uint64_t{fr.bytes.size()};
    j["groups"] = uint32_t{h.sel.groups};
    uint32_t words[kNumGroups];
    size_t n = 0;
    for (int g = 0; g < kNumGroups; ++g)
        if (h.sel.groups & group_bit(g)) words[n++] = h.sel.fields[static_cast<size_t>(g)];
    j["group_fields"] = json_array(std::span<const uint32_t>(words, n));

    Packet p;
    const DecodeStatus s = decode_packet(fr.bytes, p);
    if (s == DecodeStatus::kOk) {
        for (const FieldPart& part : field_parts())
            if (p.sel.has(part.group, part.field)) put_part(j, part, p);
    } else {
        ++st.unsupported;
        j["error"] = s == DecodeStatus::kUnsupported ? "unsupported" : "undecodable";
    }
}

const char* checksum_name(ChecksumKind k) {
    switch (k) {
        case ChecksumKind::kXor8: return "xor8";
        case ChecksumKind::kCrc16: return "crc16";
        case ChecksumKind::kBypass: return "bypass";
    }
    return "?";
}

void put_ascii(Json& j, const Frame& fr, Stats& st) {
    // The sentence without its "\r\n".
    const std::string_view text(reinterpret_cast<const char*>(fr.bytes.data()),
                                fr.bytes.size() - 2);
    j["sentence"] = text;
    j["checksum"] = checksum_name(fr.sentence.kind);
    j["checksum_ok"] = fr.sentence.checksum_ok;
    Reply r;
    if (!parse_reply(fr.sentence.body, r)) return;
    j["talker"] = r.talker;
    j["command"] = r.command;
    if (r.reg >= 0) j["register"] = int32_t{r.reg};
    if (r.is_error()) {
        ++st.errors;
        j["error_code"] = int32_t{r.error_code};
        const char* name = error_name(r.error_code);
        j["error_name"] = name ? name : "unknown";
    }
}

void print_frame(const Frame& fr,
                 const std::optional<int64_t>& recv_ns,
                 std::FILE* out,
                 Stats& st) {
    Json j;
    j["type"] = fr.kind == FrameKind::kBinary ? "binary" : "ascii";
    // A frame is stamped with the chunk that completed it: when it became available.
    if (recv_ns) j["recv_ns"] = *recv_ns;
    if (fr.kind == FrameKind::kBinary) {
        put_binary(j, fr, st);
        j["hex"] = to_hex(fr.bytes);
    } else {
        put_ascii(j, fr, st);
    }
    std::fputs(json_line(j).c_str(), out);
    std::fputc('\n', out);
}

}  // namespace

int decode_vn100(std::span<const SerialChunk> chunks, std::FILE* out, Json& summary) {
    Framer framer;
    Stats st;
    frame_chunks(framer, chunks, [&](const Frame& fr, std::optional<int64_t> recv_ns) {
        print_frame(fr, recv_ns, out, st);
    });

    const FramerCounters& k = framer.counters();
    const FramerStats& fs = framer.stats();
    summary["frames"] = k.frames;
    summary["binary_frames"] = st.binary_frames;
    summary["ascii_lines"] = k.ascii_lines;
    put_candidate_errors(k, summary);
    summary["bytes_in"] = k.bytes_in;
    summary["overflow_bytes"] = k.overflow_bytes;
    summary["ascii_checksum_errors"] = fs.ascii_checksum_errors;
    summary["bad_sentences"] = fs.bad_sentences;
    summary["truncated_at_end"] = k.truncated_at_end;
    summary["unsupported_packets"] = st.unsupported;
    summary["vnerr_replies"] = st.errors;
    return 0;
}

}  // namespace tumble::rigdecode
