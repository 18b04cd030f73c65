// Publishes encoded LCM messages on the bus and into rigd's own log, without allocating per
// message once the buffer has grown to the largest message (the receive path calls it).
#pragma once

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "daemon/log_writer.hpp"

namespace tumble::rigd {

struct PublishCounters {
    uint64_t messages = 0;
    uint64_t bytes = 0;
    uint64_t lcm_errors = 0;   // lcm publish failed (bus down): the log still gets it
    uint64_t log_dropped = 0;  // the log refused (full ring, disk full, disabled)
};

class Publisher {
  public:
    // `lcm` may be null (the replay: no bus), `log` too (logging disabled).
    Publisher(lcm::LCM* lcm, LogSink* log) : lcm_(lcm), log_(log) { buf_.reserve(4096); }

    template <typename Msg>
    void publish(const char* channel, const Msg& msg, int64_t timestamp_ns) {
        const int n = msg.getEncodedSize();
        if (n < 0) return;
        if (buf_.size() < static_cast<size_t>(n)) buf_.resize(static_cast<size_t>(n));
        if (msg.encode(buf_.data(), 0, n) != n) return;
        send(channel, static_cast<size_t>(n), timestamp_ns);
    }
    const PublishCounters& counters() const { return c_; }

  private:
    void send(const char* channel, size_t n, int64_t timestamp_ns) {
        ++c_.messages;
        c_.bytes += n;
        if (lcm_ && lcm_->publish(channel, buf_.data(), static_cast<unsigned>(n)) != 0)
            ++c_.lcm_errors;
        if (log_ &&
            !log_->submit(channel, timestamp_ns / 1000, std::span<const uint8_t>(buf_.data(), n)))
            ++c_.log_dropped;
    }

    lcm::LCM* lcm_;
    LogSink* log_;
    std::vector<uint8_t> buf_;
    PublishCounters c_;
};

}  // namespace tumble::rigd
