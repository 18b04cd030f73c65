#include "vn100/crc16.hpp"

#include <array>

namespace tumble::vn100 {
namespace {

// One table entry per leading byte: the MSB-first shift register after eight steps.
constexpr std::array<uint16_t, 256> make_table() {
    std::array<uint16_t, 256> t{};
    for (unsigned b = 0; b < 256; ++b) {
        unsigned r = b << 8;
        for (int k = 0; k < 8; ++k) r = (r & 0x8000u) ? ((r << 1) ^ 0x1021u) : (r << 1);
        t[b] = static_cast<uint16_t>(r);
    }
    return t;
}
constexpr std::array<uint16_t, 256> kTable = make_table();

}  // namespace

uint16_t crc16(std::span<const uint8_t> bytes, uint16_t crc) {
    unsigned r = crc;
    for (uint8_t b : bytes) r = ((r << 8) ^ kTable[((r >> 8) ^ b) & 0xFFu]) & 0xFFFFu;
    return static_cast<uint16_t>(r);
}

uint8_t xor8(std::span<const uint8_t> bytes) {
    uint8_t x = 0;
    for (uint8_t b : bytes) x ^= b;
    return x;
}

}  // namespace tumble::vn100
