// A flat JSON object on one line, numbers printed so they round-trip exactly (shortest
// representation from std::to_chars). Used by rigdecode and the evaluation tools; no I/O here:
// the caller writes str() where it wants.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace tumble {

class JsonLine {
  public:
    JsonLine() {
        s_.reserve(512);
        s_.push_back('{');
    }

    JsonLine& num(std::string_view key, double v) {
        put_key(key);
        put_num(v);
        return *this;
    }
    JsonLine& num(std::string_view key, float v) {
        put_key(key);
        put_num(v);
        return *this;
    }
    JsonLine& num(std::string_view key, int64_t v) {
        put_key(key);
        put_int(v);
        return *this;
    }
    JsonLine& num(std::string_view key, uint64_t v) {
        put_key(key);
        put_int(v);
        return *this;
    }
    JsonLine& num(std::string_view key, int32_t v) { return num(key, int64_t{v}); }
    JsonLine& num(std::string_view key, uint32_t v) { return num(key, uint64_t{v}); }
    JsonLine& boolean(std::string_view key, bool v) {
        put_key(key);
        s_ += v ? "true" : "false";
        return *this;
    }
    JsonLine& str(std::string_view key, std::string_view v) {
        put_key(key);
        put_string(v);
        return *this;
    }
    template <typename T>
    JsonLine& array(std::string_view key, std::span<const T> v) {
        put_key(key);
        s_.push_back('[');
        for (size_t i = 0; i < v.size(); ++i) {
            if (i) s_ += ", ";
            if constexpr (std::is_floating_point_v<T>)
                put_num(v[i]);
            else if constexpr (std::is_same_v<T, bool>)
                s_ += v[i] ? "true" : "false";
            else
                put_int(v[i]);
        }
        s_.push_back(']');
        return *this;
    }
    template <typename T, size_t N>
    JsonLine& array(std::string_view key, const T (&v)[N]) {
        return array(key, std::span<const T>(v, N));
    }
    // Raw JSON value (already formatted), e.g. a nested array built elsewhere.
    JsonLine& raw(std::string_view key, std::string_view json) {
        put_key(key);
        s_ += json;
        return *this;
    }
    // The finished object; the JsonLine can be reused after clear().
    const std::string& finish() {
        if (!closed_) {
            s_.push_back('}');
            closed_ = true;
        }
        return s_;
    }
    void clear() {
        s_.assign(1, '{');
        first_ = true;
        closed_ = false;
    }

  private:
    void put_key(std::string_view key) {
        if (!first_) s_ += ", ";
        first_ = false;
        put_string(key);
        s_ += ": ";
    }
    void put_string(std::string_view v) {
        s_.push_back('"');
        for (char c : v) {
            const auto u = static_cast<unsigned char>(c);
            if (c == '"' || c == '\\') {
                s_.push_back('\\');
                s_.push_back(c);
            } else if (u < 0x20) {
                static constexpr char hex[] = "0123456789abcdef";
                s_ += "\\u00";
                s_.push_back(hex[u >> 4]);
                s_.push_back(hex[u & 15]);
            } else
                s_.push_back(c);
        }
        s_.push_back('"');
    }
    template <typename F>
    void put_num(F v) {
        // JSON has no NaN or infinity: print null so the line stays valid.
        if (!std::isfinite(v)) {
            s_ += "null";
            return;
        }
        char buf[64];
        auto r = std::to_chars(buf, buf + sizeof buf, v);
        s_.append(buf, r.ptr);
    }
    template <typename I>
    void put_int(I v) {
        char buf[32];
        auto r = std::to_chars(buf, buf + sizeof buf, v);
        s_.append(buf, r.ptr);
    }
    std::string s_;
    bool first_ = true;
    bool closed_ = false;
};

}  // namespace tumble
