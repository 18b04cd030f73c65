#include "drivers/udp_socket.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "drivers/mono_clock.hpp"

namespace tumble::drivers {
namespace {

bool make_sockaddr(const std::string& address, uint16_t port, sockaddr_in* out) {
    *out = sockaddr_in{};
    out->sin_family = AF_INET;
    out->sin_port = htons(port);
    if (address.empty()) {
        out->sin_addr.s_addr = htonl(INADDR_ANY);
        return true;
    }
    return parse_ipv4(address, &out->sin_addr);
}

// The SCM_TIMESTAMPNS or SCM_TIMESTAMP control message (CLOCK_REALTIME), or 0.
int64_t kernel_stamp_ns(msghdr& hdr) {
    for (cmsghdr* c = CMSG_FIRSTHDR(&hdr); c != nullptr; c = CMSG_NXTHDR(&hdr, c)) {
        if (c->cmsg_level != SOL_SOCKET) {
            continue;
        }
        if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
            timespec ts{};
            std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
            return int64_t{ts.tv_sec} * 1'000'000'000 + int64_t{ts.tv_nsec};
        }
        if (c->cmsg_type == SCM_TIMESTAMP && c->cmsg_len >= CMSG_LEN(sizeof(timeval))) {
            timeval tv{};
            std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
            return int64_t{tv.tv_sec} * 1'000'000'000 + int64_t{tv.tv_usec} * 1000;
        }
    }
    return 0;
}

}  // namespace

bool parse_ipv4(const std::string& text, in_addr* out) {
    return ::inet_pton(AF_INET, text.c_str(), out) == 1;
}

UdpReceiver::UdpReceiver(UdpReceiverConfig config)
    : config_(std::move(config)), clock_map_(config_.clock) {}

IoStatus UdpReceiver::open() {
    close();
    sockaddr_in local{};
    if (!make_sockaddr(config_.bind_address, config_.port, &local)) {
        return IoStatus::kInvalid;
    }
    filter_source_ = !config_.source_address.empty();
    if (filter_source_ && !parse_ipv4(config_.source_address, &source_)) {
        return IoStatus::kInvalid;
    }
    FdHandle fd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd.valid()) {
        return IoStatus::kError;
    }
    // SO_RCVBUF is capped by net.core.rmem_max; SO_RCVBUFFORCE passes the cap but needs
    // CAP_NET_ADMIN (docs/deploy-drivers.md). Try the forced one first.
    const int want = config_.rcvbuf_bytes;
    rcvbuf_forced_ = ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) == 0;
    if (!rcvbuf_forced_) {
        ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    }
    socklen_t len = sizeof rcvbuf_granted_;
    ::getsockopt(fd.get(), SOL_SOCKET, SO_RCVBUF, &rcvbuf_granted_, &len);
    const int on = 1;
    if (::setsockopt(fd.get(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0) {
        stamp_mode_ = StampMode::kNanoseconds;
    } else if (::setsockopt(fd.get(), SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) == 0) {
        stamp_mode_ = StampMode::kMicroseconds;
    } else {
        stamp_mode_ = StampMode::kNone;  // every datagram counts in no_timestamp
    }
    if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        return errno == EADDRINUSE ? IoStatus::kBusy : IoStatus::kError;
    }
    sockaddr_in bound{};
    socklen_t blen = sizeof bound;
    ::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&bound), &blen);
    bound_port_ = ntohs(bound.sin_port);
    for (std::size_t i = 0; i < kBatch; ++i) {
        iovs_[i] = iovec{slots_[i].data(), kSlotBytes};
    }
    fd_ = std::move(fd);
    return IoStatus::kOk;
}

IoResult UdpReceiver::read(std::span<uint8_t> buf) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    const ssize_t n = ::recv(fd_.get(), buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) {
        const int e = errno;
        return {(e == EAGAIN || e == EINTR) ? IoStatus::kWouldBlock : IoStatus::kError, 0, e};
    }
    const auto got = static_cast<std::size_t>(n);
    if (got > buf.size()) {
        ++counters_.truncated;
        return {IoStatus::kInvalid, buf.size(), 0};
    }
    return {IoStatus::kOk, got, 0};
}

IoStatus UdpReceiver::receive(std::span<UdpDatagram> out, int timeout_ms, std::size_t* count) {
    *count = 0;
    if (!fd_.valid()) {
        return IoStatus::kClosed;
    }
    short revents = 0;
    const IoStatus st = poll_fd(fd_.get(), POLLIN, timeout_ms, &revents);
    if (st != IoStatus::kOk) {
        counters_.errors += st == IoStatus::kError ? 1 : 0;
        return st;
    }
    const std::size_t vlen = out.size() < kBatch ? out.size() : kBatch;
    for (std::size_t i = 0; i < vlen; ++i) {
        msghdr& h = msgs_[i].msg_hdr;
        h = msghdr{};
        h.msg_name = &addrs_[i];
        h.msg_namelen = sizeof(sockaddr_in);
        h.msg_iov = &iovs_[i];
        h.msg_iovlen = 1;
        h.msg_control = controls_[i].data();
        h.msg_controllen = controls_[i].size();
        msgs_[i].msg_len = 0;
    }
    // The offset sample just before the batch: every stamp in it is older than this.
    clock_map_.update(sample_clocks());
    const int n =
        ::recvmmsg(fd_.get(), msgs_.data(), static_cast<unsigned>(vlen), MSG_DONTWAIT, nullptr);
    const int64_t user_mono_ns = mono_now_ns();
    if (n < 0) {
        if (errno == EAGAIN || errno == EINTR) {
            return IoStatus::kWouldBlock;
        }
        ++counters_.errors;
        return IoStatus::kError;
    }
    ++counters_.batches;
    std::size_t accepted = 0;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
        msghdr& h = msgs_[i].msg_hdr;
        const std::size_t size = msgs_[i].msg_len;
        if ((h.msg_flags & MSG_TRUNC) != 0) {
            ++counters_.truncated;
            continue;
        }
        if (filter_source_ && addrs_[i].sin_addr.s_addr != source_.s_addr) {
            ++counters_.foreign_source;
            continue;
        }
        if (config_.datagram_bytes != 0 && size != config_.datagram_bytes) {
            ++counters_.wrong_size;
            continue;
        }
        UdpDatagram& d = out[accepted++];
        d.data = slots_[i].data();
        d.size = size;
        d.user_mono_ns = user_mono_ns;
        d.source_ip = ntohl(addrs_[i].sin_addr.s_addr);
        d.source_port = ntohs(addrs_[i].sin_port);
        d.kernel_realtime_ns = kernel_stamp_ns(h);
        if (d.kernel_realtime_ns == 0) {
            ++counters_.no_timestamp;
            d.recv_mono_ns = user_mono_ns;
        } else {
            const time::ConvertResult c =
                clock_map_.to_mono(d.kernel_realtime_ns, last_stamp_mono_ns_, user_mono_ns);
            counters_.stamp_fallbacks += c.source == time::ConvertSource::kFallback ? 1 : 0;
            d.recv_mono_ns = c.mono_ns;
        }
        last_stamp_mono_ns_ = d.recv_mono_ns;
        ++counters_.datagrams;
        counters_.bytes += size;
    }
    *count = accepted;
    return accepted > 0 ? IoStatus::kOk : IoStatus::kWouldBlock;
}

IoStatus UdpSender::open() {
    close();
    sockaddr_in local{};
    if (!make_sockaddr(config_.bind_address, config_.bind_port, &local) ||
        !make_sockaddr(config_.dest_address, config_.dest_port, &dest_)) {
        return IoStatus::kInvalid;
    }
    FdHandle fd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd.valid()) {
        return IoStatus::kError;
    }
    if ((!config_.bind_address.empty() || config_.bind_port != 0) &&
        ::bind(fd.get(), reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        return errno == EADDRINUSE ? IoStatus::kBusy : IoStatus::kError;
    }
    fd_ = std::move(fd);
    return IoStatus::kOk;
}

IoResult UdpSender::send(std::span<const uint8_t> payload) {
    if (!fd_.valid()) {
        return {IoStatus::kClosed, 0, 0};
    }
    const ssize_t n = ::sendto(fd_.get(),
                               payload.data(),
                               payload.size(),
                               MSG_DONTWAIT,
                               reinterpret_cast<const sockaddr*>(&dest_),
                               sizeof dest_);
    if (n < 0) {
        const int e = errno;
        ++errors_;
        return {(e == EAGAIN) ? IoStatus::kWouldBlock : IoStatus::kError, 0, e};
    }
    ++sent_;
    return {IoStatus::kOk, static_cast<std::size_t>(n), 0};
}

}  // namespace tumble::drivers
