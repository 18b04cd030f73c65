#include "live.hpp"

#include <chrono>

namespace tumble::rigmap {

std::string regex_escape(const std::string& name) {
    std::string r;
    for (char c : name) {
        if (std::string_view("\\^$.|?*+()[]{}").find(c) != std::string_view::npos)
            r.push_back('\\');
        r.push_back(c);
    }
    return r;
}

LiveSource::~LiveSource() { stop(); }

bool LiveSource::start(const std::string& url, const std::vector<std::string>& channels) {
    lcm_ = std::make_unique<lcm::LCM>(url);
    if (!lcm_->good()) {
        error_ = "cannot start LCM on " + (url.empty() ? std::string("the default URL") : url);
        return false;
    }
    for (const auto& ch : channels) {
        lcm::Subscription* sub = lcm_->subscribe(regex_escape(ch), &LiveSource::handler, this);
        // LCM queues at most 30 messages per subscription by default and drops the rest
        // silently while this thread waits for a core: 30 MSOP datagrams are 40 ms of lidar.
        // No limit here (0): the FIFO behind it is unbounded anyway (live.hpp), and a lost
        // datagram is a lost part of a scan.
        if (sub != nullptr) sub->setQueueCapacity(0);
    }
    thread_ = std::thread([this] { run(); });
    return true;
}

void LiveSource::handler(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    LiveEvent ev;
    ev.channel = channel;
    const auto* p = static_cast<const uint8_t*>(rbuf->data);
    ev.data.assign(p, p + rbuf->data_size);
    ev.recv_utime = rbuf->recv_utime;
    {
        std::lock_guard<std::mutex> lock(mu_);
        q_.push_back(std::move(ev));
        max_queue_ = std::max(max_queue_, q_.size());
    }
    cv_.notify_one();
}

void LiveSource::run() {
    while (!stop_.load()) lcm_->handleTimeout(50);
}

bool LiveSource::pop(LiveEvent& ev, int timeout_ms) {
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [this] { return !q_.empty(); }))
        return false;
    ev = std::move(q_.front());
    q_.pop_front();
    return true;
}

void LiveSource::stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
}

}  // namespace tumble::rigmap
