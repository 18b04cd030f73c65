#include "drivers/fd.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>

#include "drivers/mono_clock.hpp"

namespace tumble::drivers {

const char* to_string(IoStatus s) {
    switch (s) {
        case IoStatus::kOk: return "ok";
        case IoStatus::kTimeout: return "timeout";
        case IoStatus::kWouldBlock: return "would block";
        case IoStatus::kLost: return "device lost";
        case IoStatus::kClosed: return "closed";
        case IoStatus::kBusy: return "busy (held by another process)";
        case IoStatus::kNotFound: return "not found";
        case IoStatus::kUnsupported: return "unsupported";
        case IoStatus::kInvalid: return "invalid argument";
        case IoStatus::kError: return "error";
    }
    return "?";
}

void FdHandle::reset(int fd) {
    if (fd_ >= 0) {
        ::close(fd_);  // the fd is released even on EINTR (Linux close(2))
    }
    fd_ = fd;
}

IoStatus poll_fd(int fd, short events, int timeout_ms, short* revents) {
    const int64_t deadline_ns = mono_now_ns() + int64_t{timeout_ms} * 1'000'000;
    int wait_ms = timeout_ms;
    for (;;) {
        pollfd p{fd, events, 0};
        const int n = ::poll(&p, 1, wait_ms);
        if (n > 0) {
            *revents = p.revents;
            return IoStatus::kOk;
        }
        if (n == 0) {
            return IoStatus::kTimeout;
        }
        if (errno != EINTR) {
            return IoStatus::kError;
        }
        if (timeout_ms >= 0) {
            wait_ms = ms_until(deadline_ns);
        }
    }
}

int ms_until(int64_t deadline_mono_ns) {
    const int64_t left_ns = deadline_mono_ns - mono_now_ns();
    if (left_ns <= 0) {
        return 0;
    }
    const int64_t ms = (left_ns + 999'999) / 1'000'000;
    return ms > 1'000'000'000 ? 1'000'000'000 : static_cast<int>(ms);
}

}  // namespace tumble::drivers
