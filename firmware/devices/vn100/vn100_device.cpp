#include "devices/vn100/vn100_device.hpp"

#include <algorithm>
#include <cmath>

namespace tumble::devices {

namespace {

constexpr uint64_t kRestartBackNs = 1'000'000'000;

// Group indices of vn_binary.hpp: group 1 (common) is 0, group 3 (IMU) is 2.
constexpr int kCommon = 0;
constexpr int kImuGroup = 2;

}  // namespace

const char* to_string(Vn100State s) {
    switch (s) {
        case Vn100State::kClosed: return "closed";
        case Vn100State::kPause: return "pause-async";
        case Vn100State::kSetBaud: return "set-baud";
        case Vn100State::kAdorOff: return "ascii-output-off";
        case Vn100State::kSetBinary: return "set-binary-output";
        case Vn100State::kReadBack: return "read-back-binary-output";
        case Vn100State::kResume: return "resume-async";
        case Vn100State::kStreaming: return "streaming";
        case Vn100State::kBackoff: return "no-answer-backoff";
    }
    return "?";
}

Vn100Device::Vn100Device(const Vn100Params& p, Vn100Io& io) : ImuLifecycle(p, io) {
    requested_.async_mode = 1;  // port 1
    // 800 Hz / divisor (docs/protocols/vn100.md §2.1); the config limits rate_hz to 1..400 Hz.
    const double rate_hz = std::clamp(p.rate_hz, 1.0, 800.0);
    requested_.rate_divisor = static_cast<uint16_t>(std::lround(800.0 / rate_hz));
    requested_.sel.add(kCommon, vn100::common::kTimeStartup);
    requested_.sel.add(kImuGroup,
                       vn100::imu::kAccel | vn100::imu::kAngularRate | vn100::imu::kSensSat);
}

bool Vn100Device::is_command_state(Vn100State s) {
    return s == Vn100State::kPause || s == Vn100State::kSetBaud || s == Vn100State::kAdorOff ||
           s == Vn100State::kSetBinary || s == Vn100State::kReadBack || s == Vn100State::kResume;
}

std::span<const uint8_t> Vn100Device::command(Vn100State s) {
    vn100::Command& c = command_;
    switch (s) {
        case Vn100State::kPause: c = vn100::async_output(false, p_.checksum); break;
        case Vn100State::kSetBaud: c = vn100::write_baud_rate(p_.baud_bps, 0, p_.checksum); break;
        case Vn100State::kAdorOff: c = vn100::write_ador(0, 0, p_.checksum); break;
        case Vn100State::kSetBinary:
            c = vn100::write_binary_output(1, requested_, p_.checksum);
            break;
        case Vn100State::kReadBack:
            c = vn100::read_register(vn100::kRegBinaryOutput1, p_.checksum);
            break;
        case Vn100State::kResume: c = vn100::async_output(true, p_.checksum); break;
        default: c.len = 0; break;
    }
    return std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(c.buf.data()), c.len);
}

void Vn100Device::handle_frame(const vn100::Frame& f, int64_t recv_ns, int64_t now_ns) {
    if (f.kind == vn100::FrameKind::kBinary)
        handle_binary(f, recv_ns);
    else
        handle_reply(f, recv_ns, now_ns);
}

void Vn100Device::handle_binary(const vn100::Frame& f, int64_t recv_ns) {
    if (vn100::decode_packet(f.bytes, scratch_) != vn100::DecodeStatus::kOk) {
        ++counters_.decode_errors;
        return;
    }
    publish(vn100::to_sample(scratch_), f.bytes, recv_ns);
}

void Vn100Device::count_sequence(const vn100::ImuSample& s) {
    if (!s.has_time_startup) return;
    const uint64_t t = s.time_startup_ns;
    if (!last_time_ns_) {
        last_time_ns_ = t;
        return;
    }
    const uint64_t last = *last_time_ns_;
    const double period_ns = 1e9 / p_.rate_hz;
    if (t == last) {
        ++counters_.duplicates;
    } else if (t + kRestartBackNs < last) {
        // TimeStartup far back: the device restarted (reset or power): new reference.
        ++counters_.time_restarts;
        last_time_ns_ = t;
    } else if (t < last) {
        ++counters_.reorders;
    } else {
        const double dt = static_cast<double>(t - last);
        if (dt > 1.5 * period_ns) {
            ++counters_.gap_events;
            counters_.missing += static_cast<uint64_t>(std::llround(dt / period_ns)) - 1u;
        }
        last_time_ns_ = t;
    }
}

void Vn100Device::handle_reply(const vn100::Frame& f, int64_t recv_ns, int64_t now_ns) {
    io_.on_other_frame(f, recv_ns);
    vn100::Reply r;
    if (!f.sentence.checksum_ok || !vn100::parse_reply(f.sentence.body, r) || r.talker != "VN") {
        ++counters_.ascii_other;
        return;
    }
    if (r.is_error()) {
        ++counters_.vn_errors;
        counters_.last_error_code = r.error_code;
        retry_step(now_ns);
        return;
    }
    const auto is_asy = [&](const char* v) {
        return r.command == "ASY" && r.n_params >= 1 && r.params[0] == v;
    };
    switch (state_) {
        case Vn100State::kPause:
            if (!is_asy("0")) break;
            enter(line_baud_bps() != p_.baud_bps ? Vn100State::kSetBaud : Vn100State::kAdorOff,
                  now_ns);
            return;
        case Vn100State::kSetBaud:
            if (r.command != "WRG" || r.reg != vn100::kRegBaudRate) break;
            // The reply leaves at the old rate; the device switches after it
            // (docs/protocols/vn100.md §2.1).
            set_line_baud(p_.baud_bps);
            enter(Vn100State::kAdorOff, now_ns);
            return;
        case Vn100State::kAdorOff:
            if (r.command != "WRG" || r.reg != vn100::kRegAdor) break;
            enter(Vn100State::kSetBinary, now_ns);
            return;
        case Vn100State::kSetBinary:
            if (r.command != "WRG" || r.reg != vn100::kRegBinaryOutput1) break;
            enter(Vn100State::kReadBack, now_ns);
            return;
        case Vn100State::kReadBack: {
            if (r.command != "RRG" || r.reg != vn100::kRegBinaryOutput1) break;
            int output = 0;
            vn100::BinaryOutputConfig got;
            if (!vn100::parse_binary_output(r, output, got) || !(got == requested_)) {
                ++counters_.readback_mismatch;
                step_failed(now_ns);
                return;
            }
            enter(Vn100State::kResume, now_ns);
            return;
        }
        case Vn100State::kResume:
            if (!is_asy("1")) break;
            enter(Vn100State::kStreaming, now_ns);
            return;
        default: break;
    }
    ++counters_.ascii_other;
}

}  // namespace tumble::devices
