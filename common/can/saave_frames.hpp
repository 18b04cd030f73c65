// The SAAVE CAN frames (docs/can.dbc, docs/can.md): saturation state and the corrected angular
// rate of the MTi-30, sent by rigd on SocketCAN at the IMU rate. Pure encode/decode on 8-byte
// payloads, no I/O. The layout tables below are the single source of the bit positions;
// test/unit/can_frames_test.cpp parses docs/can.dbc and checks it against them, so the DBC and
// the code cannot drift apart. All signals are Intel byte order (DBC "@1").
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace tumble::can {

struct SignalLayout {
    const char* name;
    uint16_t start_bit;  // DBC start bit: the LSB, Intel bit numbering (byte*8 + bit)
    uint8_t length_bits;
    bool is_signed;  // two's complement
    double scale;    // physical = raw * scale + offset
    double offset;
    double min;  // physical range [min, max]; encode saturates to it
    double max;
    const char* unit;
};

struct FrameLayout {
    const char* name;
    uint32_t id;  // 11-bit standard id
    uint8_t dlc;
    uint32_t cycle_ms;
    std::span<const SignalLayout> signals;
};

inline constexpr uint32_t kSaaveStatusId = 0x120;
inline constexpr uint32_t kSaaveRateId = 0x121;
inline constexpr uint32_t kSaaveSigmaId = 0x122;

// All frames of docs/can.dbc.
std::span<const FrameLayout> frame_layouts();
const FrameLayout* find_frame(uint32_t id);

// Bit-level access (Intel order). `raw` holds the signal's bits right-aligned.
void put_bits(std::span<uint8_t, 8> data, uint16_t start_bit, uint8_t length_bits, uint64_t raw);
uint64_t get_bits(std::span<const uint8_t, 8> data, uint16_t start_bit, uint8_t length_bits);
// Physical value -> raw bits (rounded to the nearest step, saturated to [min, max]; a NaN
// encodes as physical 0, or the nearest bound, and counts as saturated) and back.
uint64_t to_raw(const SignalLayout& s, double physical, bool* saturated);
double to_physical(const SignalLayout& s, uint64_t raw);

struct Frame {
    uint32_t id = 0;
    uint8_t dlc = 0;
    std::array<uint8_t, 8> data{};
};

// Per-axis source, as rig/saave_state_t SOURCE_*.
enum class AxisSource : uint8_t { kGyro = 0, kEstimate = 1, kPrior = 2 };

struct SaaveStatus {
    std::array<bool, 3> saturated{};
    bool healthy = false;  // rigd's IMU device healthy (data fresh, counters sane)
    uint8_t counter = 0;   // 4-bit rolling counter, same in the three frames of a sample
    std::array<AxisSource, 3> source{};
    bool accel_clipped = false;   // estimates rejected while the accelerometer clips
    uint8_t reject_reason = 0;    // rig/saave_state_t reject_reason
    uint16_t packet_counter = 0;  // Xsens PacketCounter of the sample (correlates with the log)
    uint16_t age_us = 0;          // measurement instant to send time, saturated at 65535
};

struct SaaveRate {
    std::array<double, 3> omega_radps{};  // corrected angular rate, IMU frame
    std::array<bool, 3> valid{};
    uint8_t counter = 0;
};

struct SaaveSigma {
    std::array<double, 3> sigma_radps{};  // 1-sigma of omega per axis (sqrt of cov diagonal)
    uint8_t counter = 0;
};

struct EncodeResult {
    Frame frame;
    int saturated_signals = 0;  // values outside the DBC range, sent as the range bound
};

EncodeResult encode(const SaaveStatus& msg);
EncodeResult encode(const SaaveRate& msg);
EncodeResult encode(const SaaveSigma& msg);

enum class DecodeStatus : uint8_t { kOk, kWrongId, kWrongDlc, kBadValue };

DecodeStatus decode(const Frame& frame, SaaveStatus* out);
DecodeStatus decode(const Frame& frame, SaaveRate* out);
DecodeStatus decode(const Frame& frame, SaaveSigma* out);

}  // namespace tumble::can
