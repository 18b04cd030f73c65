#include "devices/rs16/rs16_device.hpp"

#include <cmath>

#include "rs16/scan.hpp"
#include "rs16/ucwp.hpp"
#include "rs16/ymd_time.hpp"

namespace tumble::devices {

namespace {}  // namespace

const char* to_string(Rs16State s) {
    switch (s) {
        case Rs16State::kWaitDifop: return "wait-difop";
        case Rs16State::kSetRpm: return "set-rpm";
        case Rs16State::kStreaming: return "streaming";
        case Rs16State::kStale: return "stale";
        case Rs16State::kRpmFailed: return "rpm-not-applied";
    }
    return "?";
}

Rs16Device::Rs16Device(const Rs16Params& p, Rs16Io& io) : p_(p), io_(io), timer_(p.retry) {}

double Rs16Device::range_resolution_m() const {
    if (p_.range_resolution_override_m > 0) return p_.range_resolution_override_m;
    return difop_ ? rs16::range_resolution_m(*difop_) : 0.005;
}

rs16::ReturnMode Rs16Device::return_mode() const {
    return difop_ ? rs16::return_mode(*difop_) : rs16::ReturnMode::kStrongest;
}

// Continuity from the header time by the rule rigmap's scan splitter uses too
// (rs16::PacketContinuity, docs/protocols/rs16.md §2.1: a packet spans 1332 us single, 666 us
// dual; later by more than 1.5 packets is a gap of round(dt / packet) - 1 packets).
rs16::ContinuityResult Rs16Device::check_continuity(int64_t t_ns) {
    const rs16::ContinuityResult c = continuity_.feed(t_ns, return_mode());
    switch (c.kind) {
        case rs16::Continuity::kDuplicate: ++counters_.duplicates; break;
        case rs16::Continuity::kReorder: ++counters_.reorders; break;
        case rs16::Continuity::kClockStep: ++counters_.time_jumps; break;
        case rs16::Continuity::kGap:
            ++counters_.gap_events;
            counters_.missing += c.missing;
            break;
        case rs16::Continuity::kFirst:
        case rs16::Continuity::kNext: break;
    }
    return c;
}

Rs16MsopInfo Rs16Device::on_msop(std::span<const uint8_t> datagram, int64_t now_ns) {
    Rs16MsopInfo info;
    rs16::YmdTime header_time{};
    if (rs16::check_msop(datagram, header_time) != rs16::DecodeStatus::kOk) {
        ++counters_.bad_msop;
        return info;
    }
    ++counters_.msop;
    info.ok = true;
    info.header_utc_ns = rs16::ymd_to_utc_ns(header_time);
    if (info.header_utc_ns) info.continuity = check_continuity(*info.header_utc_ns);
    last_msop_ns_ = now_ns;
    seen_msop_ = true;
    if (state_ == Rs16State::kStale) state_ = Rs16State::kStreaming;
    return info;
}

void Rs16Device::send_ucwp() {
    auto u = rs16::ucwp_from_difop(*difop_, p_.rpm);
    if (!u) return;
    rs16::encode_ucwp(*u, tx_);
    ++counters_.ucwp_sent;
    if (!io_.send_ucwp(tx_)) ++counters_.ucwp_send_failures;
}

void Rs16Device::on_difop(std::span<const uint8_t> datagram, int64_t now_ns) {
    rs16::Difop d;
    if (rs16::decode_difop(datagram, d) != rs16::DecodeStatus::kOk) {
        ++counters_.bad_difop;
        return;
    }
    ++counters_.difop;
    difop_ = d;
    const bool rpm_ok = p_.rpm == 0 || static_cast<uint16_t>(rs16::difop_rpm(d)) == p_.rpm;
    switch (state_) {
        case Rs16State::kWaitDifop:
            if (rpm_ok) {
                state_ = Rs16State::kStreaming;
            } else {
                state_ = Rs16State::kSetRpm;
                timer_.start(now_ns);
                send_ucwp();
            }
            break;
        case Rs16State::kSetRpm:
            if (rpm_ok) {
                timer_.configured();
                state_ = Rs16State::kStreaming;
            }
            break;
        default: break;
    }
}

void Rs16Device::tick(int64_t now_ns) {
    if (state_ == Rs16State::kSetRpm && timer_.expired(now_ns)) {
        if (timer_.retry(now_ns)) {
            send_ucwp();
        } else {
            ++counters_.rpm_failures;
            state_ = Rs16State::kRpmFailed;
        }
    }
    if ((state_ == Rs16State::kStreaming || state_ == Rs16State::kRpmFailed) && seen_msop_ &&
        now_ns - last_msop_ns_ > p_.stale_ns) {
        ++counters_.stale;
        state_ = Rs16State::kStale;
    }
}

}  // namespace tumble::devices
