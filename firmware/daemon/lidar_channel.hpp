// The RS-16 as rigd runs it (docs/rigd.md): its MSOP and DIFOP sockets and the UCWP sender,
// the device state machine, the sync filter of the header time, the lidar_packet_t being
// built and its counts, together. MSOP is read in batches (rs16.batch_period_s): its socket
// is polled only once the batch period has passed since the last read.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "daemon/config.hpp"
#include "daemon/latency_histogram.hpp"
#include "daemon/publisher.hpp"
#include "daemon/state_note.hpp"
#include "devices/rs16/rs16_device.hpp"
#include "drivers/udp_socket.hpp"
#include "rig/lidar_packet_t.hpp"
#include "time/passive_sync.hpp"

namespace tumble::rigd {

class LidarChannel final : public devices::Rs16Io {
  public:
    LidarChannel(const Rs16Config& cfg, Publisher& pub);
    LidarChannel(const LidarChannel&) = delete;
    LidarChannel& operator=(const LidarChannel&) = delete;

    const char* name() const { return "rs16"; }
    // Binds both sockets (false: rigd cannot run; the reason on stderr) and opens the UCWP
    // sender (without it the rpm stays as it is: said on stderr, not fatal).
    bool open();
    int msop_fd() const { return msop_rx_.fd(); }
    int difop_fd() const { return difop_rx_.fd(); }

    // The MSOP socket is to be polled.
    bool msop_due(int64_t now_ns) const { return now_ns >= next_msop_ns_; }
    int64_t until_msop_due_ns(int64_t now_ns) const { return next_msop_ns_ - now_ns; }
    // Past half the batch period: a wake-up for another reason takes the batch along.
    bool msop_half_due(int64_t now_ns) const { return now_ns >= next_msop_ns_ - batch_ns_ / 2; }
    // Reads an MSOP batch and sets when the next one is due.
    void read_msop(int64_t now_ns);
    void read_difop();
    // The device's timers; a state change goes to stderr when verbose.
    void tick(int64_t now_ns, bool verbose);
    // Streaming (at the configured rpm or, that failing, the lidar's) and MSOP not stale.
    bool fresh(int64_t now_ns) const;

    const devices::Rs16Device& device() const { return dev_; }
    const time::PassiveSync& sync() const { return sync_; }
    const drivers::UdpCounters& msop_counters() const { return msop_rx_.counters(); }
    const drivers::UdpCounters& difop_counters() const { return difop_rx_.counters(); }
    // CLOCK_REALTIME steps the MSOP socket's stamps saw.
    int64_t clock_steps() const { return msop_rx_.clock_map().steps(); }
    uint64_t msop_count() const { return msop_count_; }
    uint64_t difop_count() const { return difop_count_; }
    const LatencyHistogram& msop_latency() const { return msop_latency_; }

    // The replay (daemon/replay.hpp): one captured datagram as if the socket had it, its
    // stamps the capture's.
    void replay(const drivers::UdpDatagram& dg, bool msop) { msop ? on_msop(dg) : on_difop(dg); }

    // devices::Rs16Io
    bool send_ucwp(std::span<const uint8_t> packet) override;

  private:
    template <typename Handle>
    size_t read_batches(drivers::UdpReceiver& rx, Handle handle);
    void on_msop(const drivers::UdpDatagram& dg);
    void on_difop(const drivers::UdpDatagram& dg);
    void build_message(const drivers::UdpDatagram& dg, int64_t seq, int dst_port);
    int64_t next_msop_period_ns(size_t batch, int64_t since_last_ns) const;

    const Rs16Config& cfg_;
    drivers::UdpReceiver msop_rx_, difop_rx_;
    drivers::UdpSender ucwp_tx_;
    devices::Rs16Device dev_;
    time::PassiveSync sync_;
    Publisher& pub_;
    // Reused for every datagram: its vector keeps its capacity (no allocation per packet once
    // it has grown to the largest).
    rig::lidar_packet_t msg_{};
    std::array<drivers::UdpDatagram, drivers::UdpReceiver::kBatch> dgrams_{};
    int64_t msop_seq_ = 0, difop_seq_ = 0;
    // rs16.batch_period_s (0: on every datagram).
    int64_t batch_ns_ = 0, next_msop_ns_ = 0, last_msop_read_ns_ = 0;
    StateNote state_note_;
    uint64_t msop_count_ = 0, difop_count_ = 0;
    LatencyHistogram msop_latency_;  // receipt to publish
};

}  // namespace tumble::rigd
