#include "devices/mti30/mti30_device.hpp"

#include <cmath>

namespace tumble::devices {

namespace {

// docs/protocols/xbus.md §1.4 data ids (float32 base) of the stream rigd asks for.
constexpr uint16_t kIdPacketCounter = 0x1020;
constexpr uint16_t kIdSampleTimeFine = 0x1060;
constexpr uint16_t kIdStatusWord = 0xE020;
constexpr uint16_t kIdRateOfTurn = 0x8020;
constexpr uint16_t kIdAcceleration = 0x4020;

// Frames this many counts behind the newest are late (reordered); further back, a restart.
constexpr unsigned kMaxReorder = 256;

// A forward step of the packet counter by `lost` + 1: that many samples missing.
void count_missing(Mti30Counters& c, unsigned lost) {
    if (lost == 0) return;
    ++c.gap_events;
    c.missing += lost;
}

// MTi 10-series ids: 0368xxxx, 0369xxxx, 036Bxxxx (docs/protocols/xbus.md §1.3), a 4-byte id.
bool is_mti10_id(uint64_t id) {
    const uint64_t family = id >> 16;
    return id <= 0xFFFFFFFFu && (family == 0x0368 || family == 0x0369 || family == 0x036B);
}

}  // namespace

const char* to_string(Mti30State s) {
    switch (s) {
        case Mti30State::kClosed: return "closed";
        case Mti30State::kGoToConfig: return "go-to-config";
        case Mti30State::kReqDid: return "req-did";
        case Mti30State::kSetBaud: return "set-baud";
        case Mti30State::kReset: return "reset";
        case Mti30State::kSetOutput: return "set-output";
        case Mti30State::kReqOutput: return "read-back-output";
        case Mti30State::kGoToMeasurement: return "go-to-measurement";
        case Mti30State::kStreaming: return "streaming";
        case Mti30State::kBackoff: return "no-answer-backoff";
        case Mti30State::kWrongDevice: return "wrong-device";
    }
    return "?";
}

Mti30Device::Mti30Device(const Mti30Params& p, Mti30Io& io) : ImuLifecycle(p, io) {
    // Timestamp and status go with every message (0xFFFF); the data at the configured rate.
    const auto rate = static_cast<uint16_t>(std::lround(p.rate_hz));
    requested_.add(kIdPacketCounter, xbus::kRateMax);
    requested_.add(kIdSampleTimeFine, xbus::kRateMax);
    requested_.add(kIdStatusWord, xbus::kRateMax);
    requested_.add(kIdRateOfTurn, rate);
    requested_.add(kIdAcceleration, rate);
}

bool Mti30Device::is_command_state(Mti30State s) {
    switch (s) {
        case Mti30State::kGoToConfig:
        case Mti30State::kReqDid:
        case Mti30State::kSetBaud:
        case Mti30State::kReset:
        case Mti30State::kSetOutput:
        case Mti30State::kReqOutput:
        case Mti30State::kGoToMeasurement: return true;
        default: return false;
    }
}

std::span<const uint8_t> Mti30Device::command(Mti30State s) {
    size_t n = 0;
    switch (s) {
        case Mti30State::kGoToConfig: n = xbus::encode_go_to_config(tx_); break;
        case Mti30State::kReqDid: n = xbus::encode_req_did(tx_); break;
        case Mti30State::kSetBaud: n = xbus::encode_set_baudrate(p_.baud_bps, tx_); break;
        case Mti30State::kReset: n = xbus::encode_reset(tx_); break;
        case Mti30State::kSetOutput:
            n = xbus::encode_set_output_configuration(requested_, tx_);
            break;
        case Mti30State::kReqOutput: n = xbus::encode_req_output_configuration(tx_); break;
        case Mti30State::kGoToMeasurement: n = xbus::encode_go_to_measurement(tx_); break;
        default: break;
    }
    return std::span<const uint8_t>(tx_.data(), n);
}

bool Mti30Device::output_matches(std::span<const uint8_t> payload) const {
    xbus::OutputConfiguration applied;
    if (!xbus::decode_output_configuration(payload, applied)) return false;
    if (applied.count != requested_.count) return false;
    for (size_t i = 0; i < applied.count; ++i) {
        const auto& a = applied.entries[i];
        const auto& r = requested_.entries[i];
        // 0 and 0xFFFF both mean "every message" (docs/protocols/xbus.md §1.3).
        const bool every_a = a.rate_hz == 0 || a.rate_hz == xbus::kRateMax;
        const bool every_r = r.rate_hz == 0 || r.rate_hz == xbus::kRateMax;
        if (a.data_id != r.data_id || (every_a != every_r) || (!every_a && a.rate_hz != r.rate_hz))
            return false;
    }
    return true;
}

bool Mti30Device::reply_advances(const xbus::FrameView& f, int64_t now_ns) {
    using namespace xbus::mid;
    switch (state_) {
        case Mti30State::kGoToConfig:
            if (f.mid != kGoToConfigAck) return false;
            enter(Mti30State::kReqDid, now_ns);
            return true;
        case Mti30State::kReqDid: {
            if (f.mid != kDeviceId || !xbus::decode_device_id(f.payload, device_id_)) return false;
            if (p_.require_mti10_id && !is_mti10_id(device_id_)) {
                ++counters_.wrong_device;
                enter(Mti30State::kWrongDevice, now_ns);
                return true;
            }
            enter(line_baud_bps() != p_.baud_bps ? Mti30State::kSetBaud : Mti30State::kSetOutput,
                  now_ns);
            return true;
        }
        case Mti30State::kSetBaud:
            if (f.mid != kSetBaudrateAck) return false;
            enter(Mti30State::kReset, now_ns);
            return true;
        case Mti30State::kReset:
            if (f.mid != kResetAck) return false;
            // The stored rate takes effect on the reset (docs/protocols/xbus.md §1.1): follow it.
            set_line_baud(p_.baud_bps);
            enter(Mti30State::kGoToConfig, now_ns);
            return true;
        case Mti30State::kSetOutput:
        case Mti30State::kReqOutput:
            if (f.mid != kSetOutputConfigurationAck) return false;
            if (!output_matches(f.payload)) {
                ++counters_.readback_mismatch;
                step_failed(now_ns);
                return true;
            }
            enter(state_ == Mti30State::kSetOutput ? Mti30State::kReqOutput
                                                   : Mti30State::kGoToMeasurement,
                  now_ns);
            return true;
        case Mti30State::kGoToMeasurement:
            if (f.mid != kGoToMeasurementAck) return false;
            enter(Mti30State::kStreaming, now_ns);
            return true;
        default: return false;
    }
}

void Mti30Device::handle_frame(const xbus::FrameView& f, int64_t recv_ns, int64_t now_ns) {
    if (f.mid == xbus::mid::kMtData2) {
        handle_mtdata2(f, recv_ns);
        return;
    }
    io_.on_other_frame(f, recv_ns);
    if (f.mid == xbus::mid::kWakeUp) {
        // Answer within 500 ms to keep the device in Config (docs/protocols/xbus.md §1.3), then
        // configure.
        write(std::span<const uint8_t>(tx_.data(), xbus::encode_wake_up_ack(tx_)));
        if (state_ != Mti30State::kClosed && state_ != Mti30State::kGoToConfig)
            restart_configuration(now_ns);
        return;
    }
    if (f.mid == xbus::mid::kError) {
        ++counters_.device_errors;
        retry_step(now_ns);
        return;
    }
    reply_advances(f, now_ns);
}

void Mti30Device::handle_mtdata2(const xbus::FrameView& f, int64_t recv_ns) {
    if (xbus::decode_mtdata2(f.payload, scratch_) != xbus::Mtdata2Status::kOk) {
        ++counters_.decode_errors;
        return;
    }
    publish(xbus::to_imu_sample(scratch_), f.frame, recv_ns);
}

void Mti30Device::count_sequence(const xbus::ImuSample& s) {
    if (!s.has_packet_counter) return;
    if (!last_counter_) {
        last_counter_ = s.packet_counter;
        return;
    }
    const auto d = static_cast<uint16_t>(s.packet_counter - *last_counter_);
    // A few counts back is a late frame; far back is the device restarting its count (a
    // reset): take the new count as the reference, or every later frame would look late and
    // hide the real gaps.
    if (d == 0)
        ++counters_.duplicates;
    else if (d < 0x8000)
        count_missing(counters_, d - 1u);
    else if (d >= 0x10000 - kMaxReorder)
        ++counters_.reorders;
    else
        ++counters_.counter_restarts;
    if (d != 0 && (d < 0x8000 || d < 0x10000 - kMaxReorder)) last_counter_ = s.packet_counter;
}

}  // namespace tumble::devices
