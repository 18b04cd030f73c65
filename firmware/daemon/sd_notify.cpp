#include "daemon/sd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace tumble::rigd {

Notifier::Notifier() {
    const char* sock = std::getenv("NOTIFY_SOCKET");
    if (!sock || !*sock) return;
    const size_t len = std::strlen(sock);
    if (len >= sizeof path_) return;
    std::memcpy(path_, sock, len);
    path_len_ = static_cast<unsigned>(len);
    if (path_[0] == '@') path_[0] = '\0';  // abstract namespace
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (const char* w = std::getenv("WATCHDOG_USEC")) watchdog_ns_ = std::atoll(w) * 1000;
}

Notifier::~Notifier() {
    if (fd_ >= 0) ::close(fd_);
}

bool Notifier::send(std::string_view state) {
    if (fd_ < 0) return false;
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, path_, path_len_);
    const auto alen = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path_len_);
    return ::sendto(fd_,
                    state.data(),
                    state.size(),
                    MSG_NOSIGNAL,
                    reinterpret_cast<const sockaddr*>(&addr),
                    alen) == static_cast<ssize_t>(state.size());
}

}  // namespace tumble::rigd
