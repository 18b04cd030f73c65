// One rule for taking an LCM message out of bytes (a log event, a datagram): the payload must
// be exactly the message's encoding. Shorter fails to decode; longer is not that message (LCM's
// decode returns the bytes it used and would accept a valid prefix of garbage).
//
// LCM's generated decode sizes a variable-length array from its count before it checks that the
// bytes are there, so a damaged count would allocate up to 2^31 elements. For the messages with
// one byte array (the lidar packet, the IMU sample) the count is checked against the bytes
// first; for any other message an allocation that fails is a message that does not decode.
#pragma once

#include <climits>
#include <cstdint>
#include <new>
#include <span>
#include <stdexcept>

#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/lidar_packet_v1_t.hpp"

namespace tumble::lcmmsg {

// Where the count of a message's one byte array sits in its encoding (after the 8-byte
// fingerprint; test/unit/lcm_types_test.cpp holds these to the generated code), or -1.
template <class Msg>
inline constexpr int kByteCountAt = -1;
template <>
inline constexpr int kByteCountAt<rig::lidar_packet_t> = 8 + 5 * 8 + 2 + 2 + 4;
template <>
inline constexpr int kByteCountAt<rig::lidar_packet_v1_t> = 8 + 5 * 8 + 2 + 2 + 4;
template <>
inline constexpr int kByteCountAt<rig::imu_sample_t> = 8 + 1 + 4 * 8 + 4 + 2 * 3 * 8 + 2 * 3 + 4;

// The count at `at` is at most the bytes after it: the array can be there.
inline bool byte_count_fits(std::span<const uint8_t> data, int at) {
    const auto pos = static_cast<std::size_t>(at);
    if (data.size() < pos + 4) return false;
    const auto count =
        static_cast<int32_t>((uint32_t{data[pos]} << 24) | (uint32_t{data[pos + 1]} << 16) |
                             (uint32_t{data[pos + 2]} << 8) | uint32_t{data[pos + 3]});
    return count >= 0 && static_cast<std::size_t>(count) <= data.size() - pos - 4;
}

template <class Msg>
bool decode_exact(std::span<const uint8_t> data, Msg& m) {
    if (data.size() > static_cast<std::size_t>(INT_MAX)) return false;
    if constexpr (kByteCountAt<Msg> >= 0) {
        if (!byte_count_fits(data, kByteCountAt<Msg>)) return false;
    }
    try {
        return m.decode(data.data(), 0, static_cast<int>(data.size())) ==
               static_cast<int>(data.size());
    } catch (const std::bad_alloc&) {
        return false;
    } catch (const std::length_error&) {
        return false;
    }
}

}  // namespace tumble::lcmmsg
