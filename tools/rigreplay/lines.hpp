// The serial line an emulated IMU sits behind: a pseudo-terminal with a stable symlink (the
// host opens it like /dev/ttyUSB0), or a real serial port through rigd's SerialPort driver
// (the bench, docs/rigreplay.md "Bench mode"). Unplugging closes the line; plugging it in
// again makes a new one under the same path.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "drivers/fd.hpp"
#include "drivers/serial_port.hpp"

namespace tumble::rigreplay {

class Line {
  public:
    virtual ~Line() = default;
    virtual bool plug(std::string* error) = 0;
    virtual void unplug() = 0;
    virtual bool plugged() const = 0;
    virtual int fd() const = 0;
    virtual drivers::IoResult read(std::span<uint8_t> buf) = 0;
    virtual drivers::IoResult write(std::span<const uint8_t> buf) = 0;
    // The rate the host's end runs at. A pty has no baud rate of its own: this is the termios
    // speed the host set on the slave (tcgetattr on the master sees it). A real port: the
    // device's own rate (a mismatch is physical there, nothing to emulate).
    virtual uint32_t host_baud_bps() = 0;
    // The emulated device switched its line rate (a real port follows it).
    virtual void set_device_baud(uint32_t bps) = 0;
    virtual std::string describe() const = 0;
    // Bytes written but not yet read by the host (a pty throws them away when it closes).
    virtual size_t unread_bytes() const { return 0; }
};

// openpty-style pair: the fake holds the master and one slave fd (opened through SerialPort,
// raw at the device's rate, so nothing echoes before the host opens it and the master never
// sees a hang-up while no host is there); `link` is a symlink to the slave.
class PtyLine final : public Line {
  public:
    PtyLine(std::string link, uint32_t baud_bps) : link_(std::move(link)), baud_(baud_bps) {}
    ~PtyLine() override { unplug(); }
    bool plug(std::string* error) override;
    void unplug() override;
    bool plugged() const override { return master_.valid(); }
    int fd() const override { return master_.get(); }
    drivers::IoResult read(std::span<uint8_t> buf) override;
    drivers::IoResult write(std::span<const uint8_t> buf) override;
    uint32_t host_baud_bps() override;
    void set_device_baud(uint32_t bps) override { baud_ = bps; }
    std::string describe() const override { return link_ + " -> " + slave_path_; }
    const std::string& slave_path() const { return slave_path_; }
    size_t unread_bytes() const override;

  private:
    std::string link_;
    uint32_t baud_;
    drivers::FdHandle master_;
    std::unique_ptr<drivers::SerialPort> slave_;
    std::string slave_path_;
};

class PortLine final : public Line {
  public:
    PortLine(std::string path, uint32_t baud_bps);
    bool plug(std::string* error) override;
    void unplug() override { port_.close(); }
    bool plugged() const override { return port_.is_open(); }
    int fd() const override { return port_.fd(); }
    drivers::IoResult read(std::span<uint8_t> buf) override { return port_.read(buf); }
    drivers::IoResult write(std::span<const uint8_t> buf) override { return port_.write(buf); }
    uint32_t host_baud_bps() override { return port_.baud_bps(); }
    void set_device_baud(uint32_t bps) override;
    std::string describe() const override { return port_.config().path; }

  private:
    drivers::SerialPort port_;
};

// The bps of a termios speed constant, 0 if it is none of the driver's rates.
uint32_t speed_to_bps(speed_t speed);

}  // namespace tumble::rigreplay
