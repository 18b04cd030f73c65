// RS-16 wire constants (docs/protocols/rs16.md). Every multi-byte field on the wire is big-endian.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace tumble::rs16 {

// §1, §4: MSOP, DIFOP and UCWP are all 1248-byte UDP payloads.
inline constexpr size_t kPacketBytes = 1248;
inline constexpr uint16_t kMsopPort = 6699;
inline constexpr uint16_t kDifopPort = 7788;

inline constexpr std::array<uint8_t, 8> kMsopMagic = {
    0x55, 0xAA, 0x05, 0x0A, 0x5A, 0xA5, 0x50, 0xA0};
inline constexpr std::array<uint8_t, 8> kDifopMagic = {
    0xA5, 0xFF, 0x00, 0x5A, 0x11, 0x11, 0x55, 0x55};
inline constexpr std::array<uint8_t, 8> kUcwpMagic = {
    0xAA, 0x00, 0xFF, 0x11, 0x22, 0x22, 0xAA, 0xAA};

// §1.2: 12 blocks of 100 bytes from offset 42, each with 32 records of 3 bytes.
inline constexpr size_t kBlocks = 12;
inline constexpr size_t kRecordsPerBlock = 32;
inline constexpr size_t kLasers = 16;
inline constexpr size_t kPointsPerPacket = kBlocks * kRecordsPerBlock;  // 384
inline constexpr size_t kHeaderBytes = 42;
inline constexpr size_t kBlockBytes = 100;
inline constexpr size_t kTailOffset = 1242;

// §2.1: lasers 2.8 µs apart, one firing sequence every 55.5 µs (integers in ns, exact).
inline constexpr int64_t kLaserStepNs = 2800;
inline constexpr int64_t kSequenceNs = 55500;

// §1.5: optical-centre offsets; Ry is defined by the sources but not used in the formula.
inline constexpr double kRx_m = 0.03825;
inline constexpr double kRz_m = 0.0;

// §1.2 / §4.1 return mode (DIFOP byte 300).
enum class ReturnMode : uint8_t { kDual = 0, kStrongest = 1, kLast = 2 };

inline constexpr bool is_dual(ReturnMode m) { return m == ReturnMode::kDual; }
const char* return_mode_name(ReturnMode m);

// Why a datagram was refused. Everything but kOk counts as a checksum error in the tools.
enum class DecodeStatus : uint8_t {
    kOk,
    kBadSize,
    kBadMagic,
    kBadBlockFlag,
    kBadAzimuth,
    kBadTail,
};
const char* decode_status_name(DecodeStatus s);

}  // namespace tumble::rs16
