#include "can/saave_frames.hpp"

#include <algorithm>
#include <cmath>

namespace tumble::can {
namespace {

// Index of each signal in its frame's table (keep in the order of the tables below).
enum StatusSig {
    kSatX,
    kSatY,
    kSatZ,
    kHealthy,
    kStatusCounter,
    kSourceX,
    kSourceY,
    kSourceZ,
    kAccelClipped,
    kRejectReason,
    kPacketCounter,
    kAgeUs
};
enum RateSig { kOmegaX, kOmegaY, kOmegaZ, kRateCounter, kValidX, kValidY, kValidZ };
enum SigmaSig { kSigmaX, kSigmaY, kSigmaZ, kSigmaCounter };

// docs/can.md gives the reasons for each scale and range.
constexpr SignalLayout kStatusSignals[] = {
    {"Sat_X", 0, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"Sat_Y", 1, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"Sat_Z", 2, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"Healthy", 3, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"Counter", 4, 4, false, 1.0, 0.0, 0.0, 15.0, ""},
    {"Source_X", 8, 2, false, 1.0, 0.0, 0.0, 2.0, ""},
    {"Source_Y", 10, 2, false, 1.0, 0.0, 0.0, 2.0, ""},
    {"Source_Z", 12, 2, false, 1.0, 0.0, 0.0, 2.0, ""},
    {"AccelClipped", 14, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"RejectReason", 16, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"PacketCounter", 24, 16, false, 1.0, 0.0, 0.0, 65535.0, ""},
    {"Age", 40, 16, false, 1.0, 0.0, 0.0, 65535.0, "us"},
};

// int16 at 0.002 rad/s: +-65.534 rad/s covers the paper's 19 rad/s tumbling and the VN-100's
// 34.9 rad/s range; the step's quantisation noise (0.58 mrad/s rms) is a tenth of the gyro's
// white noise at 100 Hz (5.2 mrad/s).
constexpr SignalLayout kRateSignals[] = {
    {"Omega_X", 0, 16, true, 0.002, 0.0, -65.534, 65.534, "rad/s"},
    {"Omega_Y", 16, 16, true, 0.002, 0.0, -65.534, 65.534, "rad/s"},
    {"Omega_Z", 32, 16, true, 0.002, 0.0, -65.534, 65.534, "rad/s"},
    {"Counter", 48, 4, false, 1.0, 0.0, 0.0, 15.0, ""},
    {"Valid_X", 52, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"Valid_Y", 53, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"Valid_Z", 54, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
};

// uint16 at 0.0001 rad/s: resolves the gyro's 5.2 mrad/s and reaches 6.5535 rad/s, beyond the
// SAAVE estimate's 1.91 rad/s (sigma^2 = 3.65, paper Table 3); larger sigmas saturate.
constexpr SignalLayout kSigmaSignals[] = {
    {"Sigma_X", 0, 16, false, 0.0001, 0.0, 0.0, 6.5535, "rad/s"},
    {"Sigma_Y", 16, 16, false, 0.0001, 0.0, 0.0, 6.5535, "rad/s"},
    {"Sigma_Z", 32, 16, false, 0.0001, 0.0, 0.0, 6.5535, "rad/s"},
    {"Counter", 48, 4, false, 1.0, 0.0, 0.0, 15.0, ""},
};

constexpr FrameLayout kFrames[] = {
    {"SAAVE_Status", kSaaveStatusId, 8, 10, kStatusSignals},
    {"SAAVE_Rate", kSaaveRateId, 8, 10, kRateSignals},
    {"SAAVE_Sigma", kSaaveSigmaId, 8, 10, kSigmaSignals},
};

uint64_t mask(uint8_t length_bits) {
    return length_bits >= 64 ? ~uint64_t{0} : (uint64_t{1} << length_bits) - 1;
}

// Fills one signal; counts a saturation.
void put(Frame& f, const SignalLayout& s, double physical, int& saturated) {
    bool sat = false;
    put_bits(f.data, s.start_bit, s.length_bits, to_raw(s, physical, &sat));
    saturated += sat ? 1 : 0;
}

double get(const Frame& f, const SignalLayout& s) {
    return to_physical(s, get_bits(f.data, s.start_bit, s.length_bits));
}

Frame empty_frame(uint32_t id) {
    Frame f;
    f.id = id;
    f.dlc = find_frame(id)->dlc;
    return f;
}

DecodeStatus check(const Frame& f, uint32_t id) {
    if (f.id != id) {
        return DecodeStatus::kWrongId;
    }
    return f.dlc == find_frame(id)->dlc ? DecodeStatus::kOk : DecodeStatus::kWrongDlc;
}

double flag(bool b) { return b ? 1.0 : 0.0; }

}  // namespace

std::span<const FrameLayout> frame_layouts() { return kFrames; }

const FrameLayout* find_frame(uint32_t id) {
    for (const FrameLayout& f : kFrames) {
        if (f.id == id) {
            return &f;
        }
    }
    return nullptr;
}

void put_bits(std::span<uint8_t, 8> data, uint16_t start_bit, uint8_t length_bits, uint64_t raw) {
    const uint64_t m = mask(length_bits);
    uint64_t word = 0;
    for (std::size_t i = 0; i < 8; ++i) {
        word |= uint64_t{data[i]} << (8 * i);
    }
    word = (word & ~(m << start_bit)) | ((raw & m) << start_bit);
    for (std::size_t i = 0; i < 8; ++i) {
        data[i] = static_cast<uint8_t>(word >> (8 * i));
    }
}

uint64_t get_bits(std::span<const uint8_t, 8> data, uint16_t start_bit, uint8_t length_bits) {
    uint64_t word = 0;
    for (std::size_t i = 0; i < 8; ++i) {
        word |= uint64_t{data[i]} << (8 * i);
    }
    return (word >> start_bit) & mask(length_bits);
}

uint64_t to_raw(const SignalLayout& s, double physical, bool* saturated) {
    bool sat = false;
    double v = physical;
    if (std::isnan(v)) {
        v = 0.0;
        sat = true;
    }
    if (v < s.min) {
        v = s.min;
        sat = sat || physical < s.min - 0.5 * s.scale;
    } else if (v > s.max) {
        v = s.max;
        sat = sat || physical > s.max + 0.5 * s.scale;
    }
    if (saturated != nullptr) {
        *saturated = sat;
    }
    const int64_t steps = std::llround((v - s.offset) / s.scale);
    return static_cast<uint64_t>(steps) & mask(s.length_bits);
}

double to_physical(const SignalLayout& s, uint64_t raw) {
    const uint64_t m = mask(s.length_bits);
    raw &= m;
    int64_t steps = static_cast<int64_t>(raw);
    if (s.is_signed && s.length_bits < 64 && (raw >> (s.length_bits - 1)) != 0) {
        steps = static_cast<int64_t>(raw | ~m);  // sign-extend
    }
    return static_cast<double>(steps) * s.scale + s.offset;
}

EncodeResult encode(const SaaveStatus& msg) {
    EncodeResult r{empty_frame(kSaaveStatusId), 0};
    for (std::size_t a = 0; a < 3; ++a) {
        put(r.frame, kStatusSignals[kSatX + a], flag(msg.saturated[a]), r.saturated_signals);
        put(r.frame,
            kStatusSignals[kSourceX + a],
            static_cast<double>(msg.source[a]),
            r.saturated_signals);
    }
    put(r.frame, kStatusSignals[kHealthy], flag(msg.healthy), r.saturated_signals);
    put(r.frame, kStatusSignals[kStatusCounter], msg.counter & 0x0F, r.saturated_signals);
    put(r.frame, kStatusSignals[kAccelClipped], flag(msg.accel_clipped), r.saturated_signals);
    put(r.frame, kStatusSignals[kRejectReason], msg.reject_reason, r.saturated_signals);
    put(r.frame, kStatusSignals[kPacketCounter], msg.packet_counter, r.saturated_signals);
    put(r.frame, kStatusSignals[kAgeUs], msg.age_us, r.saturated_signals);
    return r;
}

EncodeResult encode(const SaaveRate& msg) {
    EncodeResult r{empty_frame(kSaaveRateId), 0};
    for (std::size_t a = 0; a < 3; ++a) {
        put(r.frame, kRateSignals[kOmegaX + a], msg.omega_radps[a], r.saturated_signals);
        put(r.frame, kRateSignals[kValidX + a], flag(msg.valid[a]), r.saturated_signals);
    }
    put(r.frame, kRateSignals[kRateCounter], msg.counter & 0x0F, r.saturated_signals);
    return r;
}

EncodeResult encode(const SaaveSigma& msg) {
    EncodeResult r{empty_frame(kSaaveSigmaId), 0};
    for (std::size_t a = 0; a < 3; ++a) {
        put(r.frame, kSigmaSignals[kSigmaX + a], msg.sigma_radps[a], r.saturated_signals);
    }
    put(r.frame, kSigmaSignals[kSigmaCounter], msg.counter & 0x0F, r.saturated_signals);
    return r;
}

DecodeStatus decode(const Frame& frame, SaaveStatus* out) {
    const DecodeStatus st = check(frame, kSaaveStatusId);
    if (st != DecodeStatus::kOk) {
        return st;
    }
    SaaveStatus m;
    for (std::size_t a = 0; a < 3; ++a) {
        m.saturated[a] = get(frame, kStatusSignals[kSatX + a]) != 0.0;
        const double src = get(frame, kStatusSignals[kSourceX + a]);
        if (src > 2.0) {
            return DecodeStatus::kBadValue;  // raw 3 is not a source (VAL_ table)
        }
        m.source[a] = static_cast<AxisSource>(static_cast<uint8_t>(src));
    }
    m.healthy = get(frame, kStatusSignals[kHealthy]) != 0.0;
    m.counter = static_cast<uint8_t>(get(frame, kStatusSignals[kStatusCounter]));
    m.accel_clipped = get(frame, kStatusSignals[kAccelClipped]) != 0.0;
    m.reject_reason = static_cast<uint8_t>(get(frame, kStatusSignals[kRejectReason]));
    m.packet_counter = static_cast<uint16_t>(get(frame, kStatusSignals[kPacketCounter]));
    m.age_us = static_cast<uint16_t>(get(frame, kStatusSignals[kAgeUs]));
    *out = m;
    return DecodeStatus::kOk;
}

DecodeStatus decode(const Frame& frame, SaaveRate* out) {
    const DecodeStatus st = check(frame, kSaaveRateId);
    if (st != DecodeStatus::kOk) {
        return st;
    }
    SaaveRate m;
    for (std::size_t a = 0; a < 3; ++a) {
        m.omega_radps[a] = get(frame, kRateSignals[kOmegaX + a]);
        m.valid[a] = get(frame, kRateSignals[kValidX + a]) != 0.0;
    }
    m.counter = static_cast<uint8_t>(get(frame, kRateSignals[kRateCounter]));
    *out = m;
    return DecodeStatus::kOk;
}

DecodeStatus decode(const Frame& frame, SaaveSigma* out) {
    const DecodeStatus st = check(frame, kSaaveSigmaId);
    if (st != DecodeStatus::kOk) {
        return st;
    }
    SaaveSigma m;
    for (std::size_t a = 0; a < 3; ++a) {
        m.sigma_radps[a] = get(frame, kSigmaSignals[kSigmaX + a]);
    }
    m.counter = static_cast<uint8_t>(get(frame, kSigmaSignals[kSigmaCounter]));
    *out = m;
    return DecodeStatus::kOk;
}

}  // namespace tumble::can
