#include "daemon/lidar_channel.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "daemon/seconds.hpp"
#include "drivers/mono_clock.hpp"
#include "lcm/channels.hpp"
#include "lcm/schema.hpp"
#include "rs16/scan.hpp"

namespace tumble::rigd {

namespace {

using drivers::IoStatus;

// The parts of the first firing -> receipt delay that rigd can know (docs/rigd.md "Times"):
// an MSOP packet leaves the sensor one packet span after its first firing (1.332 ms single
// return, docs/protocols/rs16.md §2.1), then takes its frame's time on the RS-16's 100 Mbit/s
// Ethernet (1248 B of payload in 1290 B of Ethernet, IPv4 and UDP: 103.2 us). What the switch,
// NIC and kernel add is not known here and stays in t_ns.
constexpr int64_t kRs16LinkBitNs = 10;  // 100 Mbit/s
constexpr int64_t kRs16WireNs = static_cast<int64_t>(rs16::kPacketBytes + 42) * 8 * kRs16LinkBitNs;
constexpr int64_t kRs16FloorNs =
    rs16::packet_duration_ns(rs16::ReturnMode::kStrongest) + kRs16WireNs;

drivers::UdpReceiverConfig receiver_config(const Rs16Config& r, int port) {
    drivers::UdpReceiverConfig rc;
    rc.bind_address = r.bind_address;
    rc.source_address = r.lidar_address;
    rc.rcvbuf_bytes = r.rcvbuf_bytes;
    rc.port = static_cast<uint16_t>(port);
    return rc;
}

drivers::UdpSenderConfig ucwp_config(const Rs16Config& r) {
    drivers::UdpSenderConfig uc;
    uc.dest_address = r.lidar_address;
    uc.dest_port = static_cast<uint16_t>(r.ucwp_port);
    return uc;
}

devices::Rs16Params device_params(const Rs16Config& r) {
    return devices::Rs16Params{.rpm = static_cast<uint16_t>(r.rpm),
                               .stale_ns = seconds_to_ns(r.stale_after_s),
                               .range_resolution_override_m = r.range_resolution_m};
}

std::span<const uint8_t> payload(const drivers::UdpDatagram& dg) { return {dg.data, dg.size}; }

}  // namespace

LidarChannel::LidarChannel(const Rs16Config& cfg, Publisher& pub)
    : cfg_(cfg),
      msop_rx_(receiver_config(cfg, cfg.msop_port)),
      difop_rx_(receiver_config(cfg, cfg.difop_port)),
      ucwp_tx_(ucwp_config(cfg)),
      dev_(device_params(cfg), *this),
      sync_(time::PassiveSyncParams{.latency_floor_ns = kRs16FloorNs}),
      pub_(pub),
      batch_ns_(seconds_to_ns(cfg.batch_period_s)) {
    msg_.data.reserve(2048);
}

bool LidarChannel::open() {
    for (auto* rx : {&msop_rx_, &difop_rx_}) {
        if (rx->open() != IoStatus::kOk) {
            std::fprintf(stderr,
                         "rigd: cannot bind UDP %s: %s\n",
                         cfg_.bind_address.c_str(),
                         std::strerror(errno));
            return false;
        }
    }
    if (ucwp_tx_.open() != IoStatus::kOk)
        std::fprintf(stderr, "rigd: cannot open the UCWP sender; rpm stays as it is\n");
    return true;
}

bool LidarChannel::send_ucwp(std::span<const uint8_t> packet) {
    return ucwp_tx_.send(packet).status == IoStatus::kOk;
}

void LidarChannel::read_msop(int64_t now_ns) {
    const size_t got = read_batches(msop_rx_, [this](const auto& dg) { on_msop(dg); });
    next_msop_ns_ = now_ns + next_msop_period_ns(got, now_ns - last_msop_read_ns_);
    last_msop_read_ns_ = now_ns;
}

void LidarChannel::read_difop() {
    read_batches(difop_rx_, [this](const auto& dg) { on_difop(dg); });
}

template <typename Handle>
size_t LidarChannel::read_batches(drivers::UdpReceiver& rx, Handle handle) {
    // A batch period's worth can exceed one recvmmsg batch at replay rates well above the
    // nominal 750/s: take full batches while they come (bounded, so the serial ports are
    // looked at again within a few hundred datagrams).
    size_t total = 0;
    for (int b = 0; b < 8; ++b) {
        size_t n = 0;
        if (rx.receive(dgrams_, 0, &n) != IoStatus::kOk) break;
        for (size_t i = 0; i < n; ++i) handle(dgrams_[i]);
        total += n;
        if (n < dgrams_.size()) break;
    }
    return total;
}

int64_t LidarChannel::next_msop_period_ns(size_t batch, int64_t since_last_ns) const {
    // Bursts on LCM stay short: the period is cut so that a batch holds about kMaxBurst
    // datagrams at the rate just seen (above 800/s; replays faster than the lidar), which
    // keeps subscribers' queues from seeing hundreds back to back. At the nominal 750/s
    // (7.5 a 10 ms period) the full period stays. From the rate, not the last count alone,
    // so it does not swing between a long and a short period.
    constexpr int64_t kMaxBurst = 8;
    if (batch_ns_ <= 0 || batch == 0 || since_last_ns <= 0) return batch_ns_;
    const int64_t per_datagram_ns = since_last_ns / static_cast<int64_t>(batch);
    return std::clamp<int64_t>(
        per_datagram_ns * kMaxBurst, std::min<int64_t>(500'000, batch_ns_), batch_ns_);
}

void LidarChannel::on_msop(const drivers::UdpDatagram& dg) {
    const auto info = dev_.on_msop(payload(dg), dg.user_mono_ns);
    build_message(dg, msop_seq_++, cfg_.msop_port);
    if (info.continuity) {
        msg_.continuity = static_cast<int8_t>(info.continuity->kind);
        msg_.missing_before = static_cast<int32_t>(info.continuity->missing);
    }
    if (info.header_utc_ns) {
        msg_.device_time_ns = *info.header_utc_ns;
        const bool suspect =
            sync_.add(msg_.device_time_ns, dg.recv_mono_ns) == time::SyncUpdate::kSuspect;
        // The filter removes the single-return span and the wire time (kRs16FloorNs); a
        // dual-return packet spans half as long, so its floor is that much smaller (rs16.md
        // §2.1). A suspect header time (time/passive_sync.hpp) keeps the receive-based time.
        if (cfg_.sync_device_clock && sync_.valid() && !suspect)
            msg_.t_ns = sync_.to_mono(msg_.device_time_ns) +
                        rs16::packet_duration_ns(rs16::ReturnMode::kStrongest) -
                        rs16::packet_duration_ns(dev_.return_mode());
    }
    pub_.publish(channels::kRs16Msop, msg_, dg.recv_mono_ns);
    ++msop_count_;
    msop_latency_.add(drivers::mono_now_ns() - dg.recv_mono_ns);
}

void LidarChannel::on_difop(const drivers::UdpDatagram& dg) {
    dev_.on_difop(payload(dg), dg.user_mono_ns);
    build_message(dg, difop_seq_++, cfg_.difop_port);
    pub_.publish(channels::kRs16Difop, msg_, dg.recv_mono_ns);
    ++difop_count_;
}

// Everything but the header time, which only MSOP has.
void LidarChannel::build_message(const drivers::UdpDatagram& dg, int64_t seq, int dst_port) {
    const auto bytes = payload(dg);
    rig::lidar_packet_t& m = msg_;
    m.recv_ns = dg.recv_mono_ns;
    m.recv_user_ns = dg.user_mono_ns;
    m.device_time_ns = 0;
    // Without a synced header time: receipt less the packet's span (docs/protocols/rs16.md
    // §2.1: 24 sequences single return, 12 dual) and its wire time.
    m.t_ns = dg.recv_mono_ns - rs16::packet_duration_ns(dev_.return_mode()) - kRs16WireNs;
    m.seq = seq;
    m.src_port = static_cast<int16_t>(dg.source_port);
    m.dst_port = static_cast<int16_t>(dst_port);
    m.src_ip = static_cast<int32_t>(dg.source_ip);
    m.len = static_cast<int32_t>(dg.size);
    m.data.assign(bytes.begin(), bytes.end());
    m.continuity = lcmmsg::kContinuityNotJudged;
    m.missing_before = 0;
}

void LidarChannel::tick(int64_t now_ns, bool verbose) {
    dev_.tick(now_ns);
    state_note_.note(name(), devices::to_string(dev_.state()), verbose);
}

bool LidarChannel::fresh(int64_t now_ns) const {
    const auto s = dev_.state();
    if (s != devices::Rs16State::kStreaming && s != devices::Rs16State::kRpmFailed) return false;
    return now_ns - dev_.last_msop_ns() <= seconds_to_ns(cfg_.stale_after_s);
}

}  // namespace tumble::rigd
