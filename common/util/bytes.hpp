// Endian-explicit loads and stores on byte buffers. All wire formats here name their byte
// order (RS-16 and Xbus big-endian, VN-100 little-endian), so no code reads a multi-byte
// field through a pointer cast.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace tumble {

inline uint16_t load_be16(const uint8_t* p) {
    return static_cast<uint16_t>((unsigned{p[0]} << 8) | unsigned{p[1]});
}
inline uint32_t load_be24(const uint8_t* p) {
    return (uint32_t{p[0]} << 16) | (uint32_t{p[1]} << 8) | uint32_t{p[2]};
}
inline uint32_t load_be32(const uint8_t* p) {
    return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
inline uint64_t load_be64(const uint8_t* p) {
    return (uint64_t{load_be32(p)} << 32) | uint64_t{load_be32(p + 4)};
}
inline uint16_t load_le16(const uint8_t* p) {
    return static_cast<uint16_t>(unsigned{p[0]} | (unsigned{p[1]} << 8));
}
inline uint32_t load_le32(const uint8_t* p) {
    return uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
}
inline uint64_t load_le64(const uint8_t* p) {
    return uint64_t{load_le32(p)} | (uint64_t{load_le32(p + 4)} << 32);
}
inline float load_be_f32(const uint8_t* p) { return std::bit_cast<float>(load_be32(p)); }
inline double load_be_f64(const uint8_t* p) { return std::bit_cast<double>(load_be64(p)); }
inline float load_le_f32(const uint8_t* p) { return std::bit_cast<float>(load_le32(p)); }
inline double load_le_f64(const uint8_t* p) { return std::bit_cast<double>(load_le64(p)); }

inline void store_be16(uint8_t* p, uint16_t v) {
    p[0] = static_cast<uint8_t>(v >> 8);
    p[1] = static_cast<uint8_t>(v);
}
inline void store_be24(uint8_t* p, uint32_t v) {
    p[0] = static_cast<uint8_t>(v >> 16);
    p[1] = static_cast<uint8_t>(v >> 8);
    p[2] = static_cast<uint8_t>(v);
}
inline void store_be32(uint8_t* p, uint32_t v) {
    store_be16(p, static_cast<uint16_t>(v >> 16));
    store_be16(p + 2, static_cast<uint16_t>(v));
}
inline void store_be64(uint8_t* p, uint64_t v) {
    store_be32(p, static_cast<uint32_t>(v >> 32));
    store_be32(p + 4, static_cast<uint32_t>(v));
}
inline void store_le16(uint8_t* p, uint16_t v) {
    p[0] = static_cast<uint8_t>(v);
    p[1] = static_cast<uint8_t>(v >> 8);
}
inline void store_le32(uint8_t* p, uint32_t v) {
    store_le16(p, static_cast<uint16_t>(v));
    store_le16(p + 2, static_cast<uint16_t>(v >> 16));
}
inline void store_le64(uint8_t* p, uint64_t v) {
    store_le32(p, static_cast<uint32_t>(v));
    store_le32(p + 4, static_cast<uint32_t>(v >> 32));
}
inline void store_be_f32(uint8_t* p, float v) { store_be32(p, std::bit_cast<uint32_t>(v)); }
inline void store_be_f64(uint8_t* p, double v) { store_be64(p, std::bit_cast<uint64_t>(v)); }
inline void store_le_f32(uint8_t* p, float v) { store_le32(p, std::bit_cast<uint32_t>(v)); }
inline void store_le_f64(uint8_t* p, double v) { store_le64(p, std::bit_cast<uint64_t>(v)); }

}  // namespace tumble
