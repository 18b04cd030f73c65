// The one interface between an IMU device (its state machine: devices/mti30, devices/vn100)
// and whoever owns its serial port (rigd's channel, the tests' benches): the device writes
// commands and switches the line rate through it and hands back every decoded sample and
// every other frame.
#pragma once

#include <cstdint>
#include <span>

namespace tumble::devices {

// A decoded sample of device type `Decoded`, as the daemon publishes it.
template <typename Decoded>
struct ImuDeviceSample {
    using decoded_type = Decoded;
    Decoded sample;
    std::span<const uint8_t> frame;  // the whole frame, valid during the callback
    int64_t recv_ns = 0;             // receive stamp of the chunk that completed it
};

template <typename Sample, typename Frame>
class ImuIo {
  public:
    virtual ~ImuIo() = default;
    // Send a whole command now; false when it could not be written (counted by the device).
    virtual bool write(std::span<const uint8_t> bytes) = 0;
    // Change the local line rate (after the device has switched).
    virtual bool set_baud(uint32_t bps) = 0;
    virtual void on_sample(const Sample& s) = 0;
    // Any other frame (acks, errors, replies, WakeUp): for the log, each frame once.
    virtual void on_other_frame(const Frame&, int64_t /*recv_ns*/) {}
};

}  // namespace tumble::devices
