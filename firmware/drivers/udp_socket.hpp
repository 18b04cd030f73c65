// UDP for the RS-16 (docs/protocols/rs16.md §1, §4.3): a receiver for MSOP (6699) / DIFOP (7788)
// that takes datagrams in batches with recvmmsg into preallocated buffers, stamps each with the
// kernel's receive time (SO_TIMESTAMPNS, CLOCK_REALTIME) converted to CLOCK_MONOTONIC
// (docs/design.md "One clock"), and drops and counts what is not the lidar's (wrong source address,
// wrong size, truncated); and a sender for UCWP configuration packets (docs/protocols/rs16.md
// §4.2).
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <utility>

#include "drivers/fd.hpp"
#include "time/realtime_mono.hpp"

namespace tumble::drivers {

struct UdpReceiverConfig {
    std::string bind_address = "0.0.0.0";  // local address (the PC is 192.168.1.102 by default)
    uint16_t port = 6699;                  // MSOP; DIFOP is 7788 (docs/protocols/rs16.md §4.3)
    std::string source_address = "192.168.1.200";  // lidar; empty accepts any source
    std::size_t datagram_bytes = 1248;             // expected payload size; 0 accepts any size
    int rcvbuf_bytes = 8 * 1024 * 1024;            // ~6000 packets of headroom at ~840 packets/s
    time::RealtimeMonoParams clock;                // step detection of CLOCK_REALTIME
};

struct UdpCounters {
    uint64_t datagrams = 0;  // accepted
    uint64_t bytes = 0;      // accepted payload bytes
    uint64_t batches = 0;    // recvmmsg calls that returned datagrams
    uint64_t wrong_size = 0;
    uint64_t foreign_source = 0;
    uint64_t truncated = 0;        // larger than the slot (MSG_TRUNC)
    uint64_t no_timestamp = 0;     // kernel stamp missing: user-space time used
    uint64_t stamp_fallbacks = 0;  // kernel stamp implausible after a clock step
    uint64_t errors = 0;
};

struct UdpDatagram {
    const uint8_t* data = nullptr;  // into the receiver's buffers, valid until the next receive
    std::size_t size = 0;
    int64_t recv_mono_ns = 0;        // kernel receive time on CLOCK_MONOTONIC
    int64_t kernel_realtime_ns = 0;  // the kernel's stamp as it came (0 if none)
    int64_t user_mono_ns = 0;        // when recvmmsg returned
    uint32_t source_ip = 0;          // host byte order
    uint16_t source_port = 0;
};

// Which kernel receive stamp the socket got: SO_TIMESTAMPNS (ns), else SO_TIMESTAMP (us; e.g.
// under qemu-user, which refuses SO_TIMESTAMPNS), else none (user-space time, counted).
enum class StampMode : uint8_t { kNanoseconds, kMicroseconds, kNone };

// Parses a dotted IPv4 address; false if it is not one.
bool parse_ipv4(const std::string& text, in_addr* out);

class UdpReceiver final : public FdDevice {
  public:
    static constexpr std::size_t kBatch = 64;
    // A slot larger than an MSOP packet, so a wrong size is seen as such and only datagrams
    // beyond even this are "truncated".
    static constexpr std::size_t kSlotBytes = 2048;

    explicit UdpReceiver(UdpReceiverConfig config);
    ~UdpReceiver() override = default;
    UdpReceiver(const UdpReceiver&) = delete;
    UdpReceiver& operator=(const UdpReceiver&) = delete;

    IoStatus open() override;
    void close() override { fd_.reset(); }
    bool is_open() const override { return fd_.valid(); }
    int fd() const override { return fd_.get(); }
    // One datagram without filtering or stamping (the FdDevice contract).
    IoResult read(std::span<uint8_t> buf) override;
    // Receiving sockets do not send; see UdpSender.
    IoResult write(std::span<const uint8_t>) override { return {IoStatus::kUnsupported, 0, 0}; }

    // Waits up to timeout_ms, then takes every queued datagram (up to kBatch and out.size()).
    // Accepted ones go to `out` in arrival order; *count says how many. kTimeout if none came.
    IoStatus receive(std::span<UdpDatagram> out, int timeout_ms, std::size_t* count);

    StampMode stamp_mode() const { return stamp_mode_; }
    int rcvbuf_granted_bytes() const { return rcvbuf_granted_; }  // as getsockopt reports it
    bool rcvbuf_forced() const { return rcvbuf_forced_; }         // SO_RCVBUFFORCE took
    uint16_t bound_port() const { return bound_port_; }           // the real port if 0 asked
    const UdpCounters& counters() const { return counters_; }
    const time::RealtimeMonoMap& clock_map() const { return clock_map_; }

  private:
    UdpReceiverConfig config_;
    FdHandle fd_;
    in_addr source_{};
    bool filter_source_ = false;
    int rcvbuf_granted_ = 0;
    bool rcvbuf_forced_ = false;
    StampMode stamp_mode_ = StampMode::kNone;
    uint16_t bound_port_ = 0;
    time::RealtimeMonoMap clock_map_;
    int64_t last_stamp_mono_ns_ = 0;
    UdpCounters counters_;
    // Preallocated batch: payload slots, addresses, control buffers, headers.
    std::array<std::array<uint8_t, kSlotBytes>, kBatch> slots_{};
    std::array<sockaddr_in, kBatch> addrs_{};
    std::array<std::array<uint8_t, 64>, kBatch> controls_{};
    std::array<iovec, kBatch> iovs_{};
    std::array<mmsghdr, kBatch> msgs_{};
};

struct UdpSenderConfig {
    std::string bind_address;  // empty: any; set it to send from a chosen address
    uint16_t bind_port = 0;
    std::string dest_address = "192.168.1.200";
    uint16_t dest_port = 6699;  // UCWP's port is not confirmed (rs16.md §4.2): configure it
};

class UdpSender {
  public:
    explicit UdpSender(UdpSenderConfig config) : config_(std::move(config)) {}
    IoStatus open();
    void close() { fd_.reset(); }
    int fd() const { return fd_.get(); }
    IoResult send(std::span<const uint8_t> payload);
    uint64_t sent() const { return sent_; }
    uint64_t errors() const { return errors_; }

  private:
    UdpSenderConfig config_;
    FdHandle fd_;
    sockaddr_in dest_{};
    uint64_t sent_ = 0;
    uint64_t errors_ = 0;
};

}  // namespace tumble::drivers
