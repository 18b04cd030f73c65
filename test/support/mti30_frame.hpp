// The MTi-30 frame rigd keeps in imu_sample_t.raw, for messages a test makes: MTData2 with
// PacketCounter, SampleTimeFine, Acceleration and RateOfTurn in float64 (so the message's
// doubles are the frame's exactly) and the StatusWord's clip bits (docs/protocols/xbus.md
// §1.4), framed with its checksum. What lcm/imu_integrity.hpp checks a message against.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "rig/imu_sample_t.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::testing {

inline void put_mti30_frame(rig::imu_sample_t& m) {
    using xbus::Field;
    xbus::MtData2 d{};
    d.set(Field::kPacketCounter);
    d.packet_counter = static_cast<uint16_t>(m.packet_counter);
    d.set(Field::kSampleTimeFine);
    d.sample_time_fine = static_cast<uint32_t>(m.device_time_ns / 100'000);
    for (const Field f : {Field::kAcceleration, Field::kRateOfTurn}) {
        d.set(f);
        d.r(f).precision = xbus::Precision::kFloat64;
        for (std::size_t a = 0; a < 3; ++a)
            d.r(f).v[a] = f == Field::kRateOfTurn ? m.gyro_radps[a] : m.accel_mps2[a];
    }
    d.set(Field::kStatusWord);
    for (unsigned a = 0; a < 3; ++a) {
        if (m.accel_clip[a]) d.status_word |= 1u << (8 + a);
        if (m.gyro_clip[a]) d.status_word |= 1u << (11 + a);
    }
    std::array<uint8_t, 128> payload{};
    const std::size_t n = xbus::encode_mtdata2(d, payload);
    std::array<uint8_t, 160> frame{};
    const std::size_t len =
        xbus::encode_frame(xbus::mid::kMtData2, std::span<const uint8_t>(payload.data(), n), frame);
    m.raw.assign(frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(len));
    m.raw_len = static_cast<int32_t>(len);
}

}  // namespace tumble::testing
