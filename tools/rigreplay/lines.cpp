#include "lines.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace tumble::rigreplay {

using drivers::IoResult;
using drivers::IoStatus;

uint32_t speed_to_bps(speed_t speed) {
    static constexpr uint32_t kRates[] = {1200,
                                          2400,
                                          4800,
                                          9600,
                                          19200,
                                          38400,
                                          57600,
                                          115200,
                                          230400,
                                          460800,
                                          500000,
                                          576000,
                                          921600,
                                          1000000,
                                          1152000,
                                          1500000,
                                          2000000};
    for (uint32_t bps : kRates) {
        speed_t s{};
        if (drivers::baud_to_speed(bps, &s) && s == speed) return bps;
    }
    return 0;
}

bool PtyLine::plug(std::string* error) {
    unplug();
    drivers::FdHandle m(::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    std::array<char, 128> name{};
    if (!m.valid() || ::grantpt(m.get()) != 0 || ::unlockpt(m.get()) != 0 ||
        ::ptsname_r(m.get(), name.data(), name.size()) != 0) {
        *error = std::string("openpty: ") + std::strerror(errno);
        return false;
    }
    slave_path_ = name.data();
    drivers::SerialConfig sc;
    sc.path = slave_path_;
    sc.baud_bps = baud_;
    sc.exclusive = false;  // the host's exclusive open must still succeed
    sc.low_latency = false;
    slave_ = std::make_unique<drivers::SerialPort>(sc);
    if (slave_->open() != IoStatus::kOk) {
        *error = "cannot configure " + slave_path_;
        return false;
    }
    // A new link under a temporary name, renamed over the old: the path never names a
    // half-made device, and a stale link from a killed run is replaced.
    const std::string tmp = link_ + ".rigreplay-tmp";
    ::unlink(tmp.c_str());
    if (::symlink(slave_path_.c_str(), tmp.c_str()) != 0 ||
        ::rename(tmp.c_str(), link_.c_str()) != 0) {
        *error = "symlink " + link_ + ": " + std::strerror(errno);
        ::unlink(tmp.c_str());
        return false;
    }
    master_ = std::move(m);
    return true;
}

void PtyLine::unplug() {
    if (!master_.valid()) return;
    ::unlink(link_.c_str());
    slave_.reset();
    master_.reset();  // the host's reads now end with EIO: the device is gone
}

IoResult PtyLine::read(std::span<uint8_t> buf) {
    if (!master_.valid()) return {IoStatus::kClosed, 0, 0};
    const ssize_t n = ::read(master_.get(), buf.data(), buf.size());
    if (n > 0) return {IoStatus::kOk, static_cast<size_t>(n), 0};
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return {IoStatus::kWouldBlock, 0, 0};
    return {IoStatus::kError, 0, errno};
}

IoResult PtyLine::write(std::span<const uint8_t> buf) {
    if (!master_.valid()) return {IoStatus::kClosed, 0, 0};
    const ssize_t n = ::write(master_.get(), buf.data(), buf.size());
    if (n >= 0) {
        const auto put = static_cast<size_t>(n);
        return {put == buf.size() ? IoStatus::kOk : IoStatus::kWouldBlock, put, 0};
    }
    if (errno == EAGAIN || errno == EINTR) return {IoStatus::kWouldBlock, 0, 0};
    return {IoStatus::kError, 0, errno};
}

size_t PtyLine::unread_bytes() const {
    int n = 0;
    // FIONREAD on our own slave fd: what waits in the slave's input queue for the host.
    if (!slave_ || !slave_->is_open() || ::ioctl(slave_->fd(), FIONREAD, &n) != 0) return 0;
    return n > 0 ? static_cast<size_t>(n) : 0;
}

uint32_t PtyLine::host_baud_bps() {
    termios t{};
    if (!master_.valid() || ::tcgetattr(master_.get(), &t) != 0) return 0;
    return speed_to_bps(::cfgetospeed(&t));
}

PortLine::PortLine(std::string path, uint32_t baud_bps)
    : port_(drivers::SerialConfig{.path = std::move(path), .baud_bps = baud_bps}) {}

bool PortLine::plug(std::string* error) {
    const IoStatus st = port_.open();
    if (st != IoStatus::kOk) {
        *error = port_.config().path + ": " + drivers::to_string(st);
        return false;
    }
    return true;
}

void PortLine::set_device_baud(uint32_t bps) {
    if (port_.set_baud(bps) != IoStatus::kOk) {
        std::fprintf(
            stderr, "rigreplay: %s: cannot switch to %u baud\n", port_.config().path.c_str(), bps);
    }
}

}  // namespace tumble::rigreplay
