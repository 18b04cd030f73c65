#include "emulate/xsens_emulator.hpp"

#include <algorithm>

namespace tumble::emulate {

using namespace xbus;

XsensEmulator::XsensEmulator(const XsensEmulatorParams& p)
    : SerialEmulator(p), measuring_(p.start_in_measurement), stored_baud_(p.baud_bps) {}

void XsensEmulator::reply(size_t n) { out_.push(std::span<const uint8_t>(tx_).first(n)); }

void XsensEmulator::on_host_bytes(std::span<const uint8_t> bytes) {
    const uint64_t resync_before = host_framer_.counters().resync_bytes;
    host_framer_.feed(bytes);
    FrameView f;
    while (host_framer_.next(f)) handle(f);
    counters_.host_bad_bytes += host_framer_.counters().resync_bytes - resync_before;
}

void XsensEmulator::reset_device() {
    // The new rate takes effect on reset (docs/protocols/xbus.md §1.1); the device wakes up and,
    // without a WakeUpAck within 500 ms, goes to measurement: the host's GoToConfig catches it.
    ++counters_.resets;
    out_.switch_baud_after_queued(stored_baud_);  // the ResetAck before it leaves at the old rate
    measuring_ = true;
    reply(encode_wake_up(tx_));
}

void XsensEmulator::handle(const FrameView& f) {
    if (!p_.answer_config) {
        ++counters_.ignored;
        return;
    }
    ++counters_.commands;
    switch (f.mid) {
        case mid::kGoToConfig:
            measuring_ = false;
            reply(encode_go_to_config_ack(tx_));
            break;
        case mid::kGoToMeasurement:
            if (measuring_) {  // valid in Config state only (docs/protocols/xbus.md §1.3)
                reply(encode_error(error_code::kInvalidMessage, {}, tx_));
                break;
            }
            measuring_ = true;
            reply(encode_go_to_measurement_ack(tx_));
            break;
        case mid::kReset:
            reply(encode_reset_ack(tx_));
            reset_device();
            break;
        case mid::kReqDid: reply(encode_device_id(p_.device_id, 4, tx_)); break;
        case mid::kWakeUpAck: measuring_ = false; break;
        case mid::kSetBaudrate: {
            if (f.payload.empty()) {
                reply(encode_req_baudrate_ack(stored_baud_, tx_));
                break;
            }
            uint32_t bps = 0;
            if (!decode_baudrate(f.payload, bps)) {
                reply(encode_error(error_code::kBaudrateOutOfRange, {}, tx_));
                break;
            }
            stored_baud_ = bps;
            reply(encode_set_baudrate_ack(tx_));
            break;
        }
        case mid::kSetOutputConfiguration: {
            if (f.payload.empty()) {
                reply(encode_set_output_configuration_ack(config_, tx_));
                break;
            }
            OutputConfiguration c;
            if (measuring_ || !decode_output_configuration(f.payload, c)) {
                reply(encode_error(error_code::kInvalidParameter, {}, tx_));
                break;
            }
            // Timestamp and status ids are sent with every message (docs/protocols/xbus.md §1.3).
            for (size_t i = 0; i < c.count; ++i) {
                auto& e = c.entries[i];
                const uint16_t group = e.data_id & 0xF000;
                if (group == 0x1000 || group == 0xE000 || e.rate_hz == 0) e.rate_hz = kRateMax;
            }
            config_ = c;
            configured_by_host_ = true;
            phase_.fill(0.0);
            reply(encode_set_output_configuration_ack(config_, tx_));
            break;
        }
        default:
            ++counters_.ignored;
            --counters_.commands;
            break;
    }
}

bool XsensEmulator::on_recorded_sample(std::span<const uint8_t> payload) {
    if (!measuring_) return false;
    if (!configured_by_host_) {
        // Never configured: stream what was recorded, as it was.
        const size_t n = encode_frame(mid::kMtData2, payload, tx_);
        if (n == 0) return false;
        reply(n);
        ++counters_.sent_frames;
        return true;
    }
    if (decode_mtdata2(payload, in_) != Mtdata2Status::kOk) return false;
    outmsg_ = MtData2{};
    bool any_data = false;
    for (size_t i = 0; i < config_.count; ++i) {
        const auto& e = config_.entries[i];
        const FieldInfo* fi = find_field(e.data_id);
        if (!fi) continue;
        if (e.rate_hz != kRateMax) {
            // Decimate to the asked rate: send when the accumulated phase passes 1.
            phase_[i] += static_cast<double>(e.rate_hz) / p_.source_rate_hz;
            if (phase_[i] < 1.0 - 1e-9) continue;
            phase_[i] -= 1.0;
        }
        if (fi->field == Field::kPacketCounter) {
            outmsg_.set(Field::kPacketCounter);
            continue;
        }
        if (!in_.has(fi->field)) continue;
        outmsg_.set(fi->field);
        if (fi->reals > 0) {
            auto& r = outmsg_.r(fi->field);
            r = in_.r(fi->field);
            r.precision = static_cast<Precision>(e.data_id & kPrecisionMask);
            r.frame = static_cast<CoordFrame>(e.data_id & kFrameMask);
            any_data = true;
        }
    }
    outmsg_.sample_time_fine = in_.sample_time_fine;
    outmsg_.sample_time_coarse = in_.sample_time_coarse;
    outmsg_.status_word = in_.status_word;
    outmsg_.status_byte = static_cast<uint8_t>(in_.status_word & 0xFF);
    outmsg_.utc = in_.utc;
    if (!any_data) {
        ++counters_.decimated;
        return false;
    }
    outmsg_.packet_counter = packet_counter_++;
    std::array<uint8_t, 1024> payload_out{};
    const size_t m = encode_mtdata2(outmsg_, payload_out);
    const size_t n =
        encode_frame(mid::kMtData2, std::span<const uint8_t>(payload_out.data(), m), tx_);
    if (m == 0 || n == 0) return false;
    reply(n);
    ++counters_.sent_frames;
    return true;
}

size_t XsensEmulator::on_recorded_bytes(std::span<const uint8_t> bytes) {
    return relay_recorded(
        bytes,
        measuring_,
        counters_.sent_frames,
        [](const FrameView& f) { return f.mid == mid::kMtData2; },
        [&](const FrameView& f) { return on_recorded_sample(f.payload); });
}

}  // namespace tumble::emulate
