// The small fd-based interface every driver shares (serial port, UDP socket, SocketCAN), so the
// event loop polls them alike and tests swap the hardware for a pty, a loopback UDP socket or a
// socketpair. Status codes, no exceptions, no allocation on the read/write path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace tumble::drivers {

enum class IoStatus : uint8_t {
    kOk,
    kTimeout,      // nothing within the timeout or deadline (a partial write says how much)
    kWouldBlock,   // non-blocking call with nothing to do
    kLost,         // the device went away (EIO/ENXIO/EOF/POLLHUP, or the path vanished)
    kClosed,       // the driver is not open (e.g. waiting for its reopen back-off)
    kBusy,         // another process holds the device (exclusive open)
    kNotFound,     // no such path or interface
    kUnsupported,  // the request cannot be honoured (e.g. a baud rate termios lacks)
    kInvalid,      // a bad argument or configuration
    kError,        // any other errno; IoResult::err has it
};

const char* to_string(IoStatus s);

struct IoResult {
    IoStatus status = IoStatus::kOk;
    std::size_t bytes = 0;  // transferred, also when the status is not kOk
    int err = 0;            // errno, when there was one
};

// Owns one file descriptor; closes it on destruction. Movable, not copyable.
class FdHandle {
  public:
    FdHandle() = default;
    explicit FdHandle(int fd) : fd_(fd) {}
    ~FdHandle() { reset(); }
    FdHandle(FdHandle&& other) noexcept : fd_(other.release()) {}
    FdHandle& operator=(FdHandle&& other) noexcept {
        if (this != &other) {
            reset(other.release());
        }
        return *this;
    }
    FdHandle(const FdHandle&) = delete;
    FdHandle& operator=(const FdHandle&) = delete;

    int get() const { return fd_; }
    bool valid() const { return fd_ >= 0; }
    int release() {
        const int fd = fd_;
        fd_ = -1;
        return fd;
    }
    void reset(int fd = -1);

  private:
    int fd_ = -1;
};

// poll() one fd for `events` (POLLIN/POLLOUT) up to timeout_ms (<0: forever); restarts on EINTR
// with the remaining time. kOk with *revents filled, kTimeout, or kError.
IoStatus poll_fd(int fd, short events, int timeout_ms, short* revents);

// Milliseconds left until a CLOCK_MONOTONIC deadline, rounded up, >= 0.
int ms_until(int64_t deadline_mono_ns);

// What the event loop needs of every driver. read/write never block: the loop polls fd().
class FdDevice {
  public:
    virtual ~FdDevice() = default;
    virtual IoStatus open() = 0;
    virtual void close() = 0;
    virtual bool is_open() const = 0;
    virtual int fd() const = 0;  // -1 while closed
    virtual IoResult read(std::span<uint8_t> buf) = 0;
    virtual IoResult write(std::span<const uint8_t> buf) = 0;
};

}  // namespace tumble::drivers
