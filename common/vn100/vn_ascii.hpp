// VN-100 ASCII sentences (docs/protocols/vn100.md §2.2): lexing `$...*CS\r\n` with its checksum
// (XOR 2 hex digits, CRC16 4 hex digits, or the XX / XXXX bypass), encoding commands and register
// writes, parsing replies and $VNERR. Commands go into a fixed buffer: no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "vn100/vn_binary.hpp"

namespace tumble::vn100 {

inline constexpr size_t kDefaultMaxSentenceBytes = 320;  // VNSDK's ASCII cap (vn100.md §4)

// How a sentence's checksum was written.
enum class ChecksumKind : uint8_t { kXor8, kCrc16, kBypass };
// What the host sends (register 30 SerialChecksum: 1 = 8-bit, 3 = CRC16).
enum class ChecksumMode : uint8_t { kXor8, kCrc16 };

struct Sentence {
    std::string_view body;  // between '$' and '*', e.g. "VNRRG,5"
    ChecksumKind kind = ChecksumKind::kXor8;
    bool checksum_ok = false;
    size_t bytes = 0;  // '$' through "\r\n"
};

enum class SentenceStatus {
    kOk,          // a well-formed sentence (its checksum may still be wrong: checksum_ok)
    kNeedMore,    // no terminator yet, within the cap
    kBadStart,    // does not start with '$'
    kBadChar,     // a byte that cannot be in a sentence (control, non-ASCII, a second '$',
                  // '\r' without '\n')
    kTooLong,     // no terminator within the cap
    kNoChecksum,  // "\r\n" without a "*" + 2 or 4 hex digits (or XX / XXXX) before it
};

// Lexes one sentence at the start of `bytes`; never reads past bytes.size().
SentenceStatus lex_sentence(std::span<const uint8_t> bytes, size_t max_bytes, Sentence& out);

// --- Commands ----------------------------------------------------------------------------

struct Command {
    std::array<char, 256> buf{};
    size_t len = 0;  // 0: did not fit
    std::string_view str() const { return {buf.data(), len}; }
};

// "$" + body + "*" + checksum + "\r\n"; body without '$', e.g. "VNRRG,5".
Command make_command(std::string_view body, ChecksumMode mode);

Command read_register(int reg, ChecksumMode mode);
// params: everything after the register number, comma separated, e.g. "9600".
Command write_register(int reg, std::string_view params, ChecksumMode mode);
Command write_settings(ChecksumMode mode);         // WNV: to flash, ~500 ms
Command restore_factory(ChecksumMode mode);        // RFS
Command reset(ChecksumMode mode);                  // RST
Command async_output(bool on, ChecksumMode mode);  // ASY,1 resume / ASY,0 pause

// Register numbers used by the logger (docs/protocols/vn100.md §2.2).
inline constexpr int kRegBaudRate = 5;
inline constexpr int kRegAdor = 6;
inline constexpr int kRegAdof = 7;
inline constexpr int kRegCommProtocol = 30;
inline constexpr int kRegBinaryOutput1 = 75;  // 75, 76, 77 = binary outputs 1, 2, 3

// port 0: the port the command arrives on (the optional last parameter is left out).
Command write_baud_rate(uint32_t baud, int port, ChecksumMode mode);
Command write_ador(int type, int port, ChecksumMode mode);  // 0 = off
Command write_adof(int hz, int port, ChecksumMode mode);

// Binary output register 75-77: AsyncMode, RateDivisor (800 Hz / divisor), groups, fields.
struct BinaryOutputConfig {
    uint8_t async_mode = 0;  // 0 none, 1 port 1, 2 port 2, 3 both
    uint16_t rate_divisor = 0;
    Selection sel;
    bool operator==(const BinaryOutputConfig&) const = default;
};
// output 1..3. Groups printed as 2 hex digits, field words as 4 (the manual's form).
Command write_binary_output(int output, const BinaryOutputConfig& cfg, ChecksumMode mode);

// --- Replies -----------------------------------------------------------------------------

inline constexpr size_t kMaxParams = 32;

struct Reply {
    std::string_view talker;                            // "VN", "GP", ...
    std::string_view command;                           // "RRG", "WRG", "ERR", "YMR", "RMC", ...
    int reg = -1;                                       // RRG / WRG: the register number
    std::array<std::string_view, kMaxParams> params{};  // after the register (RRG/WRG) or
    size_t n_params = 0;                                // after the command (others)
    int error_code = -1;                                // ERR
    bool is_error() const { return error_code >= 0; }
};

// Splits a sentence body. False when the body is not "<2 letters><3 letters>[,...]", a
// RRG/WRG register or an ERR code is not a number, or there are more than kMaxParams fields.
bool parse_reply(std::string_view body, Reply& out);

// Typed readers of a reply (also of the device's echo of a write).
bool parse_binary_output(const Reply& r, int& output, BinaryOutputConfig& out);
bool parse_u32(std::string_view s, int base, uint32_t& out);

// $VNERR codes (docs/protocols/vn100.md §2.2, VNUM Table 15); nullptr for an unknown code.
const char* error_name(int code);

}  // namespace tumble::vn100
