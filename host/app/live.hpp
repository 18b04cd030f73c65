// Live input (docs/rigmap.md "Live"): an LCM subscriber on its own thread copies every event of
// the mapper's channels into an unbounded FIFO (a scan's 75 datagrams arrive in 0.1 s and a
// registration may take longer: nothing is dropped inside rigmap; the kernel's socket buffer
// is sized by the URL's recv_buf_size). The main thread pops events in arrival order.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <lcm/lcm-cpp.hpp>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tumble::rigmap {

struct LiveEvent {
    std::string channel;
    std::vector<uint8_t> data;
    int64_t recv_utime = 0;
};

class LiveSource {
  public:
    LiveSource() = default;
    ~LiveSource();
    /// Subscribes to exactly `channels` on `url`; false with error() when LCM cannot start.
    bool start(const std::string& url, const std::vector<std::string>& channels);
    /// Next event, waiting up to timeout_ms; false on timeout or stop.
    bool pop(LiveEvent& ev, int timeout_ms);
    void stop();
    lcm::LCM* lcm() { return lcm_.get(); }
    const std::string& error() const { return error_; }
    std::size_t max_queue() const { return max_queue_; }

  private:
    void handler(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
    void run();

    std::unique_ptr<lcm::LCM> lcm_;
    std::thread thread_;
    std::atomic<bool> stop_{false};
    std::mutex mu_;
    std::condition_variable cv_;
    std::deque<LiveEvent> q_;
    std::size_t max_queue_ = 0;
    std::string error_;
};

/// Regex that matches `name` literally (LCM subscribes by regex).
std::string regex_escape(const std::string& name);

}  // namespace tumble::rigmap
