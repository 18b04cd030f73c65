#include "drivers/can_socket.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace tumble::drivers {

can_frame to_can_frame(const can::Frame& f) {
    can_frame cf{};
    cf.can_id = f.id & CAN_SFF_MASK;
    cf.len = f.dlc > CAN_MAX_DLEN ? CAN_MAX_DLEN : f.dlc;
    std::memcpy(cf.data, f.data.data(), cf.len);
    return cf;
}

bool from_can_frame(const can_frame& cf, can::Frame* out) {
    if ((cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0 || cf.len > CAN_MAX_DLEN) {
        return false;
    }
    can::Frame f;
    f.id = cf.can_id & CAN_SFF_MASK;
    f.dlc = cf.len;
    std::memcpy(f.data.data(), cf.data, cf.len);
    *out = f;
    return true;
}

IoStatus CanSocket::open() {
    close();
    if (config_.interface.empty() || config_.interface.size() >= IFNAMSIZ) {
        return IoStatus::kInvalid;
    }
    FdHandle fd(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
    if (!fd.valid()) {
        // EAFNOSUPPORT: no can module loaded (docs/deploy-drivers.md).
        return errno == EAFNOSUPPORT ? IoStatus::kUnsupported : IoStatus::kError;
    }
    ifreq ifr{};
    std::memcpy(ifr.ifr_name, config_.interface.c_str(), config_.interface.size() + 1);
    if (::ioctl(fd.get(), SIOCGIFINDEX, &ifr) != 0) {
        return IoStatus::kNotFound;
    }
    const int own = config_.receive_own ? 1 : 0;
    ::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        return IoStatus::kError;
    }
    fd_ = std::move(fd);
    return IoStatus::kOk;
}

void CanSocket::adopt(FdHandle fd) { fd_ = std::move(fd); }

IoResult CanSocket::read(std::span<uint8_t> buf) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    const ssize_t n = ::read(fd_.get(), buf.data(), buf.size());
    if (n < 0) {
        const int e = errno;
        return {(e == EAGAIN || e == EINTR) ? IoStatus::kWouldBlock : IoStatus::kError, 0, e};
    }
    if (n == 0) {
        return {IoStatus::kLost, 0, 0};  // the peer of a socketpair closed
    }
    return {IoStatus::kOk, static_cast<std::size_t>(n), 0};
}

IoResult CanSocket::write(std::span<const uint8_t> buf) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    const ssize_t n = ::write(fd_.get(), buf.data(), buf.size());
    if (n < 0) {
        const int e = errno;
        const bool full = e == EAGAIN || e == ENOBUFS;
        return {full ? IoStatus::kWouldBlock : IoStatus::kError, 0, e};
    }
    return {IoStatus::kOk, static_cast<std::size_t>(n), 0};
}

IoStatus CanSocket::send(const can_frame& frame) {
    const IoResult r = write({reinterpret_cast<const uint8_t*>(&frame), sizeof frame});
    if (r.status == IoStatus::kOk && r.bytes == sizeof frame) {
        ++counters_.frames_out;
        return IoStatus::kOk;
    }
    if (r.status == IoStatus::kWouldBlock) {
        ++counters_.tx_full;
        return r.status;
    }
    ++counters_.errors;
    return r.status == IoStatus::kOk ? IoStatus::kError : r.status;
}

std::size_t CanSocket::send_all(std::span<const can_frame> frames) {
    if (!fd_.valid()) {
        ++counters_.errors;
        return 0;
    }
    constexpr std::size_t kMax = 8;
    std::array<iovec, kMax> iov{};
    std::array<mmsghdr, kMax> msgs{};
    const std::size_t n = frames.size() < kMax ? frames.size() : kMax;
    for (std::size_t i = 0; i < n; ++i) {
        // sendmmsg does not write through iov_base; the cast only drops the const.
        iov[i] = iovec{const_cast<can_frame*>(&frames[i]), sizeof(can_frame)};
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
    }
    const int sent = ::sendmmsg(fd_.get(), msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT);
    if (sent < 0) {
        if (errno == EAGAIN || errno == ENOBUFS)
            counters_.tx_full += n;
        else
            ++counters_.errors;
        return 0;
    }
    const auto ok = static_cast<std::size_t>(sent);
    counters_.frames_out += ok;
    counters_.tx_full += frames.size() - ok;  // the queue filled part-way (or more than kMax)
    return ok;
}

IoStatus CanSocket::receive(can_frame* frame, int timeout_ms) {
    if (!fd_.valid()) {
        return IoStatus::kClosed;
    }
    short revents = 0;
    const IoStatus st = poll_fd(fd_.get(), POLLIN, timeout_ms, &revents);
    if (st != IoStatus::kOk) {
        counters_.errors += st == IoStatus::kError ? 1 : 0;
        return st;
    }
    const IoResult r = read({reinterpret_cast<uint8_t*>(frame), sizeof *frame});
    if (r.status != IoStatus::kOk) {
        counters_.errors += r.status == IoStatus::kError ? 1 : 0;
        return r.status;
    }
    if (r.bytes != sizeof *frame) {
        ++counters_.short_reads;
        return IoStatus::kInvalid;
    }
    ++counters_.frames_in;
    return IoStatus::kOk;
}

}  // namespace tumble::drivers
