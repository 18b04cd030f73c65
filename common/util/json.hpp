// JSON output of rigd and the tools, through nlohmann-json. Json keeps keys in the order they
// are set (ordered_json), so a line reads in the order the documentation lists its keys.
// Doubles are printed in the shortest form that reads back as the same double; NaN and
// infinity (which JSON lacks) as null. No I/O here: the caller writes the text where it wants.
#pragma once

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <type_traits>

namespace tumble {

using Json = nlohmann::ordered_json;

// A float32 value as the double nearest its shortest decimal: printed "-34.9", not the
// widened -34.900001525878906. Both texts read back (strtof) as the same float.
inline double float_shortest(float v) {
    if (!std::isfinite(v)) return static_cast<double>(v);
    char buf[32];
    const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
    double d = 0.0;
    std::from_chars(buf, end, d);
    return d;
}

// A JSON array of the values; float32 ones as float_shortest.
template <typename T>
Json json_array(std::span<const T> v) {
    Json a = Json::array();
    for (const T& x : v) {
        if constexpr (std::is_same_v<T, float>)
            a.push_back(float_shortest(x));
        else
            a.push_back(x);
    }
    return a;
}

// One line, compact, no newline. Text that is not UTF-8 (a capture's bytes, a file name) is
// printed with U+FFFD in place of the bad bytes, instead of throwing: the line stays JSON.
inline std::string json_line(const Json& j) {
    return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

// Indented by two, for files people read (rigmap's summary.json, rigd --stats); ends with a
// newline.
inline std::string json_pretty(const Json& j) {
    return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace tumble
