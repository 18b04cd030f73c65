// A serial port on POSIX termios alone (docs/protocols/xbus.md §1.1, docs/protocols/vn100.md §2.1:
// 8N1, no flow control, 115200 by default, up to 921600). Opened O_RDWR|O_NOCTTY|O_NONBLOCK,
// exclusive (TIOCEXCL and flock), raw, read through poll(). When the device disappears
// (EIO/ENXIO/hang-up on read, or the path vanishes or points elsewhere) the port closes itself and
// service() reopens it with a bounded exponential back-off, resolving the path again each time (so
// /dev/serial/by-id links and a test's re-created symlink work). No allocation after open().
#pragma once

#include <termios.h>

#include <cstdint>
#include <span>
#include <string>

#include "drivers/backoff.hpp"
#include "drivers/fd.hpp"

namespace tumble::drivers {

struct SerialConfig {
    std::string path;  // device or symlink to it; resolved again on every (re)open
    uint32_t baud_bps = 115200;
    bool exclusive = true;    // TIOCEXCL + flock: a second opener gets kBusy
    bool low_latency = true;  // ASYNC_LOW_LATENCY via TIOCSSERIAL; ignored where unsupported
    int64_t reopen_initial_ns = 100'000'000;  // first retry after a loss
    int64_t reopen_max_ns = 5'000'000'000;    // back-off bound
};

struct SerialCounters {
    uint64_t bytes_in = 0;
    uint64_t bytes_out = 0;
    uint64_t reads = 0;     // read calls that returned data
    uint64_t writes = 0;    // write calls that moved data
    uint64_t timeouts = 0;  // read/write calls that ran out of time
    uint64_t read_errors = 0;
    uint64_t write_errors = 0;
    uint64_t losses = 0;         // the device went away while open
    uint64_t reopens = 0;        // successful opens after the first
    uint64_t open_failures = 0;  // failed open attempts (first or re-)
};

// The termios speed constant for a rate, or false: termios has no 128000, 76800, 28800,
// 14400 or 3686400 (those would need BOTHER/termios2, which this driver does not use).
bool baud_to_speed(uint32_t baud_bps, speed_t* speed);

class SerialPort final : public FdDevice {
  public:
    explicit SerialPort(SerialConfig config);
    ~SerialPort() override;
    SerialPort(const SerialPort&) = delete;
    SerialPort& operator=(const SerialPort&) = delete;

    IoStatus open() override;
    void close() override;
    bool is_open() const override { return fd_.valid(); }
    int fd() const override { return fd_.get(); }

    // Non-blocking: kWouldBlock when no byte is waiting.
    IoResult read(std::span<uint8_t> buf) override;
    // Waits up to timeout_ms for at least one byte, then returns what is there.
    IoResult read(std::span<uint8_t> buf, int timeout_ms);
    // Non-blocking: writes what the kernel takes now.
    IoResult write(std::span<const uint8_t> buf) override;
    // Writes all of buf unless the CLOCK_MONOTONIC deadline passes (kTimeout, bytes = sent).
    IoResult write_until(std::span<const uint8_t> buf, int64_t deadline_mono_ns);

    // Changes the rate while open; queued output leaves at the old rate first (TCSADRAIN),
    // as a device's reply to its baud command must (docs/protocols/vn100.md §2.1). Read back to
    // verify.
    IoStatus set_baud(uint32_t baud_bps);
    IoStatus drain();        // wait until all output is transmitted
    IoStatus flush_input();  // discard received, unread bytes

    // Reopens after a loss once the back-off has passed (also does the first open). Returns
    // kOk when open, kClosed while waiting, or the status of a failed attempt.
    IoStatus service(int64_t now_mono_ns);
    int64_t next_attempt_mono_ns() const { return next_attempt_ns_; }
    // Whether the configured path still names the device that is open.
    bool path_still_ours() const;

    uint32_t baud_bps() const { return baud_bps_; }
    bool low_latency_active() const { return low_latency_active_; }
    const SerialCounters& counters() const { return counters_; }
    const SerialConfig& config() const { return config_; }

  private:
    IoStatus configure(int fd);
    void lose(int64_t now_mono_ns);
    IoResult read_ready(std::span<uint8_t> buf);

    SerialConfig config_;
    FdHandle fd_;
    uint64_t dev_rdev_ = 0;  // st_rdev of the open device, to notice the path moving
    uint32_t baud_bps_ = 0;
    bool low_latency_active_ = false;
    bool ever_opened_ = false;
    Backoff backoff_;
    int64_t next_attempt_ns_ = 0;
    SerialCounters counters_;
};

}  // namespace tumble::drivers
