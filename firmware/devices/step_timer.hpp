// Retries of one configuration step: a command is sent, its reply awaited for a period, and
// sent again up to a bounded number of times (docs/protocols/xbus.md and docs/protocols/vn100.md
// §4: Xsens GoToConfig about every 200 ms, VN commands about every 200 ms). After the last try the
// device backs off with a bounded exponential delay before the whole configuration starts over.
#pragma once

#include <cstdint>

#include "drivers/backoff.hpp"

namespace tumble::devices {

struct RetryParams {
    int tries_per_step = 10;
    int64_t retry_period_ns = 200'000'000;
    int64_t backoff_initial_ns = 500'000'000;
    int64_t backoff_max_ns = 5'000'000'000;
};

class StepTimer {
  public:
    explicit StepTimer(const RetryParams& p)
        : p_(p), backoff_(p.backoff_initial_ns, p.backoff_max_ns) {}

    // A new step: the first send happens now.
    void start(int64_t now_ns) {
        tries_ = 1;
        deadline_ns_ = now_ns + p_.retry_period_ns;
    }
    // The reply did not come in time: true when another try is allowed (and counted).
    bool retry(int64_t now_ns) {
        if (tries_ >= p_.tries_per_step) return false;
        ++tries_;
        deadline_ns_ = now_ns + p_.retry_period_ns;
        return true;
    }
    bool expired(int64_t now_ns) const { return now_ns >= deadline_ns_; }
    // All tries used: wait before starting over; returns the instant to start again.
    int64_t back_off(int64_t now_ns) {
        deadline_ns_ = now_ns + backoff_.next_ns();
        return deadline_ns_;
    }
    void configured() { backoff_.reset(); }
    int tries() const { return tries_; }
    int64_t deadline_ns() const { return deadline_ns_; }

  private:
    RetryParams p_;
    drivers::Backoff backoff_;
    int tries_ = 0;
    int64_t deadline_ns_ = 0;
};

}  // namespace tumble::devices
