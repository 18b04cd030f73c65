// Bytes as lower-case hex, two digits a byte, no separators ("faff3000"): the form rigdecode
// prints raw frames in and the golden files of the real captures use. Tools and tests only:
// it returns a std::string, so it is not for the real-time path.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace tumble {

inline std::string to_hex(std::span<const uint8_t> bytes) {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string s;
    s.reserve(2 * bytes.size());
    for (uint8_t b : bytes) {
        s.push_back(kDigits[b >> 4]);
        s.push_back(kDigits[b & 15]);
    }
    return s;
}

}  // namespace tumble
