#include "lcm/imu_integrity.hpp"

#include <cmath>
#include <cstddef>
#include <span>

#include "vn100/vn_binary.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::lcmmsg {

namespace {

template <class A, class B>
bool same3(const A& a, const B& b) {
    // A NaN the device sent is the frame's too: equal here (the mapper drops it as non-finite).
    for (std::size_t i = 0; i < 3; ++i) {
        const auto x = static_cast<double>(a[i]), y = static_cast<double>(b[i]);
        if (x != y && !(std::isnan(x) && std::isnan(y))) return false;
    }
    return true;
}

// xbus.md §1.2: FA BID MID LEN [LENH LENL] DATA CS, the checksum summing BID..CS to 0.
RawVerdict check_mti30(const rig::imu_sample_t& m, std::span<const uint8_t> raw) {
    std::size_t n = 0;
    if (raw[0] != xbus::kPreamble ||
        xbus::classify_candidate(raw, xbus::FramerParams{}, n) != xbus::Candidate::kFrame ||
        n != raw.size())
        return RawVerdict::kBadFrame;
    if (raw[2] != xbus::mid::kMtData2) return RawVerdict::kBadFrame;
    const std::size_t head = raw[3] == 0xFF ? xbus::kExtHeaderBytes : xbus::kHeaderBytes;
    xbus::MtData2 d;
    if (xbus::decode_mtdata2(raw.subspan(head, raw.size() - head - 1), d) !=
        xbus::Mtdata2Status::kOk)
        return RawVerdict::kBadFrame;
    const xbus::ImuSample x = xbus::to_imu_sample(d);
    const bool same = same3(m.gyro_radps, x.rate_of_turn_radps) &&
                      same3(m.accel_mps2, x.acceleration_mps2) && same3(m.gyro_clip, x.gyro_clip) &&
                      same3(m.accel_clip, x.accel_clip) &&
                      m.packet_counter == (x.has_packet_counter ? x.packet_counter : -1);
    return same ? RawVerdict::kWhole : RawVerdict::kMismatch;
}

// vn100.md §2.3: a binary packet, sync 0xFA through CRC-16 (decode_packet verifies it).
RawVerdict check_vn100(const rig::imu_sample_t& m, std::span<const uint8_t> raw) {
    if (raw[0] == '$') return RawVerdict::kUnchecked;
    vn100::Packet p;
    if (vn100::decode_packet(raw, p) != vn100::DecodeStatus::kOk) return RawVerdict::kBadFrame;
    const vn100::ImuSample x = vn100::to_sample(p);
    const bool same = same3(m.gyro_radps, x.angular_rate_radps) &&
                      same3(m.accel_mps2, x.accel_mps2) && same3(m.gyro_clip, x.gyro_sat) &&
                      same3(m.accel_clip, x.accel_sat);
    return same ? RawVerdict::kWhole : RawVerdict::kMismatch;
}

}  // namespace

std::string_view to_string(RawVerdict v) {
    switch (v) {
        case RawVerdict::kWhole: return "whole";
        case RawVerdict::kUnchecked: return "unchecked";
        case RawVerdict::kBadFrame: return "the frame does not verify";
        case RawVerdict::kMismatch: return "a field differs from the frame";
    }
    return "?";
}

RawVerdict check_imu_raw(const rig::imu_sample_t& m) {
    if (m.raw_len <= 0 || m.raw.empty()) return RawVerdict::kUnchecked;
    const std::span<const uint8_t> raw(m.raw.data(), m.raw.size());
    switch (m.device) {
        case rig::imu_sample_t::DEVICE_MTI30: return check_mti30(m, raw);
        case rig::imu_sample_t::DEVICE_VN100: return check_vn100(m, raw);
        default: return RawVerdict::kUnchecked;
    }
}

}  // namespace tumble::lcmmsg
