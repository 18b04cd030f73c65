#include "drivers/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <utility>

#include "drivers/mono_clock.hpp"

namespace tumble::drivers {
namespace {

struct SpeedEntry {
    uint32_t bps;
    speed_t speed;
};

// The rates termios names (Linux). docs/protocols/xbus.md §1.1 lists the Xsens rates,
// docs/protocols/vn100.md §2.1 the VN-100's.
constexpr SpeedEntry kSpeeds[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
    {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
    {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
    {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
    {4000000, B4000000},
};

// A device that went away: pty master closed (EIO), USB adapter unplugged (ENXIO, ENODEV).
bool is_loss_errno(int e) { return e == EIO || e == ENXIO || e == ENODEV || e == EBADF; }

IoStatus status_from_open_errno(int e) {
    switch (e) {
        case ENOENT:
        case ENXIO:
        case ENODEV: return IoStatus::kNotFound;
        case EBUSY: return IoStatus::kBusy;
        default: return IoStatus::kError;
    }
}

// cfmakeraw() by hand, so every flag this driver depends on is named: no input translation
// (CR/LF, parity marking, stripping), no XON/XOFF, no output processing, no echo, no
// canonical mode or signals; 8N1, receiver on, modem lines ignored, no RTS/CTS.
void make_raw_8n1(termios& t) {
    t.c_iflag &= ~static_cast<tcflag_t>(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL |
                                        IXON | IXOFF | IXANY | INPCK | IGNPAR);
    t.c_oflag &= ~static_cast<tcflag_t>(OPOST);
    t.c_lflag &= ~static_cast<tcflag_t>(ECHO | ECHONL | ECHOE | ECHOK | ICANON | ISIG | IEXTEN);
    t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
    t.c_cflag |= static_cast<tcflag_t>(CS8 | CREAD | CLOCAL);
    // VMIN=1, VTIME=0 with O_NONBLOCK: read() returns what is there (>= 1 byte) at once,
    // EAGAIN when nothing is, and 0 only on hang-up. (VMIN=0 would return 0 for "no data",
    // indistinguishable from the end of the device.)
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
}

}  // namespace

bool baud_to_speed(uint32_t baud_bps, speed_t* speed) {
    for (const SpeedEntry& e : kSpeeds) {
        if (e.bps == baud_bps) {
            *speed = e.speed;
            return true;
        }
    }
    return false;
}

SerialPort::SerialPort(SerialConfig config)
    : config_(std::move(config)), backoff_(config_.reopen_initial_ns, config_.reopen_max_ns) {}

SerialPort::~SerialPort() { close(); }

IoStatus SerialPort::open() {
    close();
    speed_t speed{};
    if (!baud_to_speed(config_.baud_bps, &speed) || config_.path.empty()) {
        return IoStatus::kUnsupported;
    }
    // open() follows a symlink afresh each time: a re-created link finds the new device.
    FdHandle fd(::open(config_.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    if (!fd.valid()) {
        return status_from_open_errno(errno);
    }
    if (::isatty(fd.get()) == 0) {
        return IoStatus::kInvalid;
    }
    if (config_.exclusive) {
        // flock holds even against root, whom TIOCEXCL does not stop.
        if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
            return errno == EWOULDBLOCK ? IoStatus::kBusy : IoStatus::kError;
        }
        ::ioctl(fd.get(), TIOCEXCL);
    }
    baud_bps_ = config_.baud_bps;
    const IoStatus st = configure(fd.get());
    if (st != IoStatus::kOk) {
        ::ioctl(fd.get(), TIOCNXCL);
        return st;
    }
    struct stat sb {};
    dev_rdev_ = ::fstat(fd.get(), &sb) == 0 ? static_cast<uint64_t>(sb.st_rdev) : 0;
    ::tcflush(fd.get(), TCIOFLUSH);  // bytes queued before we owned the port are stale
    fd_ = std::move(fd);
    return IoStatus::kOk;
}

IoStatus SerialPort::configure(int fd) {
    termios t{};
    if (::tcgetattr(fd, &t) != 0) {
        return IoStatus::kError;
    }
    make_raw_8n1(t);
    speed_t speed{};
    baud_to_speed(baud_bps_, &speed);
    if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0) {
        return IoStatus::kUnsupported;
    }
    if (::tcsetattr(fd, TCSANOW, &t) != 0) {
        return IoStatus::kError;
    }
    // tcsetattr succeeds if any change took: read back what matters.
    termios back{};
    if (::tcgetattr(fd, &back) != 0 || ::cfgetospeed(&back) != speed ||
        (back.c_lflag & ICANON) != 0 || (back.c_cflag & CSIZE) != CS8) {
        return IoStatus::kUnsupported;
    }
    low_latency_active_ = false;
    if (config_.low_latency) {
        // Real UARTs and USB serial adapters take it (the ftdi_sio latency timer drops to
        // 1 ms); ptys answer ENOTTY/EINVAL, which is fine.
        serial_struct ss{};
        if (::ioctl(fd, TIOCGSERIAL, &ss) == 0) {
            ss.flags = static_cast<int>(static_cast<unsigned>(ss.flags) | ASYNC_LOW_LATENCY);
            low_latency_active_ = ::ioctl(fd, TIOCSSERIAL, &ss) == 0;
        }
    }
    return IoStatus::kOk;
}

void SerialPort::close() {
    if (fd_.valid()) {
        ::ioctl(fd_.get(), TIOCNXCL);  // the flag outlives our fd on the tty otherwise
        fd_.reset();                   // also drops the flock
    }
}

void SerialPort::lose(int64_t now_mono_ns) {
    ++counters_.losses;
    close();
    next_attempt_ns_ = now_mono_ns + backoff_.next_ns();
}

IoStatus SerialPort::service(int64_t now_mono_ns) {
    if (fd_.valid()) {
        return IoStatus::kOk;
    }
    if (now_mono_ns < next_attempt_ns_) {
        return IoStatus::kClosed;
    }
    const IoStatus st = open();
    if (st == IoStatus::kOk) {
        counters_.reopens += ever_opened_ ? 1 : 0;
        ever_opened_ = true;
        backoff_.reset();
        return st;
    }
    ++counters_.open_failures;
    next_attempt_ns_ = now_mono_ns + backoff_.next_ns();
    return st;
}

bool SerialPort::path_still_ours() const {
    if (!fd_.valid()) {
        return false;
    }
    struct stat sb {};
    return ::stat(config_.path.c_str(), &sb) == 0 && static_cast<uint64_t>(sb.st_rdev) == dev_rdev_;
}

IoResult SerialPort::read_ready(std::span<uint8_t> buf) {
    const ssize_t n = ::read(fd_.get(), buf.data(), buf.size());
    if (n > 0) {
        const auto got = static_cast<std::size_t>(n);
        ++counters_.reads;
        counters_.bytes_in += got;
        return {IoStatus::kOk, got, 0};
    }
    if (n == 0) {
        lose(mono_now_ns());  // hang-up: with VMIN=1 a 0 means the end of the device
        return {IoStatus::kLost, 0, 0};
    }
    const int e = errno;
    if (e == EAGAIN || e == EINTR) {
        return {IoStatus::kWouldBlock, 0, 0};
    }
    ++counters_.read_errors;
    if (is_loss_errno(e)) {
        lose(mono_now_ns());
        return {IoStatus::kLost, 0, e};
    }
    return {IoStatus::kError, 0, e};
}

IoResult SerialPort::read(std::span<uint8_t> buf) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    return read_ready(buf);
}

IoResult SerialPort::read(std::span<uint8_t> buf, int timeout_ms) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    short revents = 0;
    const IoStatus st = poll_fd(fd_.get(), POLLIN, timeout_ms, &revents);
    if (st == IoStatus::kTimeout) {
        ++counters_.timeouts;
        // Silence is also what an unplugged device behind a vanished path looks like.
        if (!path_still_ours()) {
            lose(mono_now_ns());
            return {IoStatus::kLost, 0, 0};
        }
        return {IoStatus::kTimeout, 0, 0};
    }
    if (st != IoStatus::kOk) {
        ++counters_.read_errors;
        return {st, 0, errno};
    }
    // POLLHUP/POLLERR: read() reports which (EIO, or data still buffered before the end).
    return read_ready(buf);
}

IoResult SerialPort::write(std::span<const uint8_t> buf) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    const ssize_t n = ::write(fd_.get(), buf.data(), buf.size());
    if (n >= 0) {
        const auto put = static_cast<std::size_t>(n);
        counters_.writes += put > 0 ? 1 : 0;
        counters_.bytes_out += put;
        return {put == buf.size() ? IoStatus::kOk : IoStatus::kWouldBlock, put, 0};
    }
    const int e = errno;
    if (e == EAGAIN || e == EINTR) {
        return {IoStatus::kWouldBlock, 0, 0};
    }
    ++counters_.write_errors;
    if (is_loss_errno(e)) {
        lose(mono_now_ns());
        return {IoStatus::kLost, 0, e};
    }
    return {IoStatus::kError, 0, e};
}

IoResult SerialPort::write_until(std::span<const uint8_t> buf, int64_t deadline_mono_ns) {
    std::size_t done = 0;
    while (done < buf.size()) {
        const IoResult r = write(buf.subspan(done));
        done += r.bytes;
        if (r.status == IoStatus::kOk) {
            break;
        }
        if (r.status != IoStatus::kWouldBlock) {
            return {r.status, done, r.err};
        }
        const int wait_ms = ms_until(deadline_mono_ns);
        short revents = 0;
        if (wait_ms == 0 || poll_fd(fd_.get(), POLLOUT, wait_ms, &revents) != IoStatus::kOk) {
            ++counters_.timeouts;
            return {IoStatus::kTimeout, done, 0};
        }
    }
    return {IoStatus::kOk, done, 0};
}

IoStatus SerialPort::set_baud(uint32_t baud_bps) {
    speed_t speed{};
    if (!baud_to_speed(baud_bps, &speed)) {
        return IoStatus::kUnsupported;
    }
    config_.baud_bps = baud_bps;  // a reopen after a loss keeps the new rate
    if (!fd_.valid()) {
        return IoStatus::kClosed;
    }
    termios t{};
    if (::tcgetattr(fd_.get(), &t) != 0) {
        return IoStatus::kError;
    }
    if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0) {
        return IoStatus::kUnsupported;
    }
    if (::tcsetattr(fd_.get(), TCSADRAIN, &t) != 0) {
        return IoStatus::kError;
    }
    termios back{};
    if (::tcgetattr(fd_.get(), &back) != 0 || ::cfgetospeed(&back) != speed ||
        ::cfgetispeed(&back) != speed) {
        return IoStatus::kUnsupported;
    }
    baud_bps_ = baud_bps;
    return IoStatus::kOk;
}

IoStatus SerialPort::drain() {
    if (!fd_.valid()) {
        return IoStatus::kClosed;
    }
    return ::tcdrain(fd_.get()) == 0 ? IoStatus::kOk : IoStatus::kError;
}

IoStatus SerialPort::flush_input() {
    if (!fd_.valid()) {
        return IoStatus::kClosed;
    }
    return ::tcflush(fd_.get(), TCIFLUSH) == 0 ? IoStatus::kOk : IoStatus::kError;
}

}  // namespace tumble::drivers
