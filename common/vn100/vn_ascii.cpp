#include "vn100/vn_ascii.hpp"

#include <charconv>

#include "vn100/crc16.hpp"

namespace tumble::vn100 {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

bool printable(uint8_t c) { return c >= 0x20 && c <= 0x7E; }

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

std::span<const uint8_t> as_bytes(std::string_view s) {
    return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// Reads the checksum text after '*' against the body (docs/protocols/vn100.md §2.2).
bool check_checksum(std::string_view body, std::string_view cs, Sentence& out) {
    if (cs == "XX" || cs == "XXXX") {
        out.kind = ChecksumKind::kBypass;
        out.checksum_ok = true;
        return true;
    }
    if (cs.size() != 2 && cs.size() != 4) return false;
    uint32_t v = 0;
    for (char c : cs) {
        const int h = hex_value(c);
        if (h < 0) return false;
        v = (v << 4) | static_cast<uint32_t>(h);
    }
    if (cs.size() == 2) {
        out.kind = ChecksumKind::kXor8;
        out.checksum_ok = xor8(as_bytes(body)) == v;
    } else {
        out.kind = ChecksumKind::kCrc16;
        out.checksum_ok = crc16(as_bytes(body)) == v;
    }
    return true;
}

// A tiny appender over a Command's fixed buffer; overflow leaves len = 0.
class Writer {
  public:
    explicit Writer(Command& c) : c_(c) { c_.len = 0; }
    Writer& str(std::string_view s) {
        if (!ok_ || c_.len + s.size() > c_.buf.size()) return fail();
        for (char ch : s) c_.buf[c_.len++] = ch;
        return *this;
    }
    Writer& dec(uint64_t v) {
        char tmp[24];
        const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
        return str({tmp, static_cast<size_t>(r.ptr - tmp)});
    }
    Writer& hex(uint32_t v, int digits) {
        char tmp[8];
        for (int i = digits - 1; i >= 0; --i) {
            tmp[i] = kHex[v & 15u];
            v >>= 4;
        }
        return str({tmp, static_cast<size_t>(digits)});
    }
    bool ok() const { return ok_; }

  private:
    Writer& fail() {
        ok_ = false;
        return *this;
    }
    Command& c_;
    bool ok_ = true;
};

}  // namespace

SentenceStatus lex_sentence(std::span<const uint8_t> bytes, size_t max_bytes, Sentence& out) {
    if (bytes.empty()) return SentenceStatus::kNeedMore;
    if (bytes[0] != '$') return SentenceStatus::kBadStart;
    size_t i = 1;
    for (;; ++i) {
        if (i + 2 > max_bytes) return SentenceStatus::kTooLong;  // no room left for "\r\n"
        if (i >= bytes.size()) return SentenceStatus::kNeedMore;
        const uint8_t c = bytes[i];
        if (c == '\r') break;
        // A second '$' starts another sentence: this one was a fragment.
        if (!printable(c) || c == '$') return SentenceStatus::kBadChar;
    }
    if (i + 1 >= bytes.size()) return SentenceStatus::kNeedMore;
    if (bytes[i + 1] != '\n') return SentenceStatus::kBadChar;

    const std::string_view line(reinterpret_cast<const char*>(bytes.data()) + 1, i - 1);
    const size_t star = line.rfind('*');
    if (star == std::string_view::npos) return SentenceStatus::kNoChecksum;
    Sentence s;
    s.body = line.substr(0, star);
    if (!check_checksum(s.body, line.substr(star + 1), s)) return SentenceStatus::kNoChecksum;
    s.bytes = i + 2;
    out = s;
    return SentenceStatus::kOk;
}

Command make_command(std::string_view body, ChecksumMode mode) {
    Command c;
    Writer w(c);
    w.str("$").str(body).str("*");
    if (w.ok()) {
        const auto b = as_bytes(body);
        if (mode == ChecksumMode::kXor8)
            w.hex(xor8(b), 2);
        else
            w.hex(crc16(b), 4);
        w.str("\r\n");
    }
    if (!w.ok()) c.len = 0;
    return c;
}

namespace {

// Body assembled in a scratch Command, then framed with its checksum.
template <typename F>
Command build(ChecksumMode mode, F&& fill) {
    Command body;
    Writer w(body);
    fill(w);
    if (!w.ok()) return Command{};
    return make_command(body.str(), mode);
}

void port_suffix(Writer& w, int port) {
    if (port > 0) w.str(",").dec(static_cast<uint64_t>(port));
}

}  // namespace

Command read_register(int reg, ChecksumMode mode) {
    if (reg < 0) return Command{};
    return build(mode, [&](Writer& w) { w.str("VNRRG,").dec(static_cast<uint64_t>(reg)); });
}

Command write_register(int reg, std::string_view params, ChecksumMode mode) {
    if (reg < 0) return Command{};
    return build(mode, [&](Writer& w) {
        w.str("VNWRG,").dec(static_cast<uint64_t>(reg)).str(",").str(params);
    });
}

Command write_settings(ChecksumMode mode) { return make_command("VNWNV", mode); }
Command restore_factory(ChecksumMode mode) { return make_command("VNRFS", mode); }
Command reset(ChecksumMode mode) { return make_command("VNRST", mode); }
Command async_output(bool on, ChecksumMode mode) {
    return make_command(on ? "VNASY,1" : "VNASY,0", mode);
}

Command write_baud_rate(uint32_t baud, int port, ChecksumMode mode) {
    return build(mode, [&](Writer& w) {
        w.str("VNWRG,").dec(uint64_t{kRegBaudRate}).str(",").dec(baud);
        port_suffix(w, port);
    });
}

Command write_ador(int type, int port, ChecksumMode mode) {
    if (type < 0) return Command{};
    return build(mode, [&](Writer& w) {
        w.str("VNWRG,").dec(uint64_t{kRegAdor}).str(",").dec(static_cast<uint64_t>(type));
        port_suffix(w, port);
    });
}

Command write_adof(int hz, int port, ChecksumMode mode) {
    if (hz < 0) return Command{};
    return build(mode, [&](Writer& w) {
        w.str("VNWRG,").dec(uint64_t{kRegAdof}).str(",").dec(static_cast<uint64_t>(hz));
        port_suffix(w, port);
    });
}

Command write_binary_output(int output, const BinaryOutputConfig& cfg, ChecksumMode mode) {
    if (output < 1 || output > 3) return Command{};
    return build(mode, [&](Writer& w) {
        w.str("VNWRG,")
            .dec(static_cast<uint64_t>(kRegBinaryOutput1 + output - 1))
            .str(",")
            .dec(cfg.async_mode)
            .str(",")
            .dec(cfg.rate_divisor)
            .str(",")
            .hex(cfg.sel.groups, 2);
        // One field word per set group bit, in ascending group order (docs/protocols/vn100.md
        // §2.2).
        for (int g = 0; g < kNumGroups; ++g) {
            if (cfg.sel.groups & group_bit(g))
                w.str(",").hex(cfg.sel.fields[static_cast<size_t>(g)], 4);
        }
    });
}

bool parse_u32(std::string_view s, int base, uint32_t& out) {
    if (s.empty()) return false;
    uint32_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v, base);
    if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) return false;
    out = v;
    return true;
}

bool parse_reply(std::string_view body, Reply& out) {
    Reply r;
    // Header: 2-letter talker + 3-letter command ("VNRRG", "GPRMC").
    const size_t comma = body.find(',');
    const std::string_view head = body.substr(0, comma);
    if (head.size() != 5) return false;
    for (char c : head)
        if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) return false;
    r.talker = head.substr(0, 2);
    r.command = head.substr(2);

    std::string_view rest =
        comma == std::string_view::npos ? std::string_view{} : body.substr(comma + 1);
    const bool has_fields = comma != std::string_view::npos;
    while (has_fields) {
        if (r.n_params == kMaxParams) return false;
        const size_t c = rest.find(',');
        r.params[r.n_params++] = rest.substr(0, c);
        if (c == std::string_view::npos) break;
        rest = rest.substr(c + 1);
    }

    if (r.talker == "VN" && (r.command == "RRG" || r.command == "WRG")) {
        uint32_t reg = 0;
        if (r.n_params == 0 || !parse_u32(r.params[0], 10, reg) || reg > 255) return false;
        r.reg = static_cast<int>(reg);
        for (size_t i = 1; i < r.n_params; ++i) r.params[i - 1] = r.params[i];
        r.params[--r.n_params] = {};
    } else if (r.talker == "VN" && r.command == "ERR") {
        uint32_t code = 0;
        if (r.n_params != 1 || !parse_u32(r.params[0], 10, code) || code > 255) return false;
        r.error_code = static_cast<int>(code);
    }
    out = r;
    return true;
}

bool parse_binary_output(const Reply& r, int& output, BinaryOutputConfig& out) {
    if (r.reg < kRegBinaryOutput1 || r.reg > kRegBinaryOutput1 + 2) return false;
    if (r.n_params < 3) return false;
    uint32_t mode = 0, div = 0, groups = 0;
    if (!parse_u32(r.params[0], 10, mode) || mode > 3) return false;
    if (!parse_u32(r.params[1], 10, div) || div > 0xFFFF) return false;
    if (!parse_u32(r.params[2], 16, groups) || groups > 0xFF) return false;
    BinaryOutputConfig cfg;
    cfg.async_mode = static_cast<uint8_t>(mode);
    cfg.rate_divisor = static_cast<uint16_t>(div);
    cfg.sel.groups = static_cast<uint8_t>(groups);
    size_t next = 3;
    for (int g = 0; g < 8; ++g) {
        if (!(groups & (1u << g))) continue;
        uint32_t f = 0;
        if (g >= kNumGroups || next >= r.n_params || !parse_u32(r.params[next++], 16, f) ||
            f > 0xFFFF)
            return false;
        cfg.sel.fields[static_cast<size_t>(g)] = static_cast<uint16_t>(f);
    }
    if (next != r.n_params) return false;
    output = r.reg - kRegBinaryOutput1 + 1;
    out = cfg;
    return true;
}

const char* error_name(int code) {
    switch (code) {
        case 1: return "hard fault";
        case 2: return "serial buffer overflow";
        case 3: return "invalid checksum";
        case 4: return "invalid command";
        case 5: return "not enough parameters";
        case 6: return "too many parameters";
        case 7: return "invalid parameter";
        case 8: return "invalid register";
        case 9: return "unauthorized access";
        case 10: return "watchdog reset";
        case 11: return "output buffer overflow";
        case 12: return "insufficient baud rate";
        case 255: return "error buffer overflow";
        default: return nullptr;
    }
}

}  // namespace tumble::vn100
