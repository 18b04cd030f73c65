// VN-100 checksums (docs/protocols/vn100.md §2.2, §2.4): the 8-bit XOR of ASCII sentences and the
// CRC-16 of binary packets and of ASCII sentences in CRC mode.
#pragma once

#include <cstdint>
#include <span>

namespace tumble::vn100 {

// CRC-16/XMODEM: poly 0x1021, init 0, no reflection, no final XOR (docs/protocols/vn100.md §2.4;
// the manual's "poly 0x07" is an erratum). Check value for "123456789" is 0x31C3. `crc` continues a
// running CRC so a packet can be checked in pieces.
uint16_t crc16(std::span<const uint8_t> bytes, uint16_t crc = 0);

// XOR of every byte (docs/protocols/vn100.md §2.2: the bytes strictly between '$' and '*').
uint8_t xor8(std::span<const uint8_t> bytes);

}  // namespace tumble::vn100
