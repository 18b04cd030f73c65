// SocketCAN raw socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to an interface by name, moving
// `struct can_frame` records. rigd sends the SAAVE frames (docs/can.dbc, common/can/) on it.
// Behind the FdDevice interface; adopt() takes any fd that carries can_frame records one per
// message, which is how tests run it over socketpair(AF_UNIX, SOCK_SEQPACKET).
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <span>
#include <string>
#include <utility>

#include "can/saave_frames.hpp"
#include "drivers/fd.hpp"

namespace tumble::drivers {

struct CanConfig {
    std::string interface = "can0";
    bool receive_own = false;  // CAN_RAW_RECV_OWN_MSGS
};

struct CanCounters {
    uint64_t frames_out = 0;
    uint64_t frames_in = 0;
    uint64_t short_reads = 0;  // a record that is not one whole can_frame
    uint64_t tx_full = 0;      // ENOBUFS/EAGAIN: the interface queue is full, frame dropped
    uint64_t errors = 0;
};

// The wire form of a frame (standard 11-bit id, data frame) and back.
can_frame to_can_frame(const can::Frame& f);
bool from_can_frame(const can_frame& cf, can::Frame* out);  // false for RTR/error/extended

class CanSocket final : public FdDevice {
  public:
    explicit CanSocket(CanConfig config) : config_(std::move(config)) {}

    IoStatus open() override;  // socket + SIOCGIFINDEX + bind; kNotFound: no interface
    void adopt(FdHandle fd);   // use an existing record-oriented fd instead (tests)
    void close() override { fd_.reset(); }
    bool is_open() const override { return fd_.valid(); }
    int fd() const override { return fd_.get(); }
    // Raw records (buf must hold a whole can_frame).
    IoResult read(std::span<uint8_t> buf) override;
    IoResult write(std::span<const uint8_t> buf) override;

    // One frame, non-blocking: kWouldBlock if the queue is full (counted, the frame is not
    // retried: a newer SAAVE sample follows within 10 ms).
    IoStatus send(const can_frame& frame);
    // Several frames in one system call (sendmmsg), in order, non-blocking; returns how many
    // went. One call, so the sender is not preempted between frames by a reader it wakes.
    std::size_t send_all(std::span<const can_frame> frames);
    // Waits up to timeout_ms for one frame.
    IoStatus receive(can_frame* frame, int timeout_ms);

    const CanCounters& counters() const { return counters_; }

  private:
    CanConfig config_;
    FdHandle fd_;
    CanCounters counters_;
};

}  // namespace tumble::drivers
