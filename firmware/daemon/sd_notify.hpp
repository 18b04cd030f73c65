// The systemd notification protocol (sd_notify(3)) without libsystemd: one datagram to the
// AF_UNIX socket named by $NOTIFY_SOCKET. Type=notify units get READY=1, the watchdog gets
// WATCHDOG=1 within WatchdogSec ($WATCHDOG_USEC). Without the variable it does nothing.
#pragma once

#include <cstdint>
#include <string_view>

namespace tumble::rigd {

class Notifier {
  public:
    Notifier();  // reads $NOTIFY_SOCKET and $WATCHDOG_USEC
    ~Notifier();
    bool enabled() const { return fd_ >= 0; }
    bool send(std::string_view state);
    // Half the watchdog period, or 0 when no watchdog is configured.
    int64_t ping_period_ns() const { return watchdog_ns_ / 2; }

  private:
    int fd_ = -1;
    int64_t watchdog_ns_ = 0;
    char path_[108] = {};
    unsigned path_len_ = 0;
};

}  // namespace tumble::rigd
