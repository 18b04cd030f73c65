// rigd's own log: LCM log files written through LCM's log API (lcm::LogFile) on a thread of
// its own, fed through a preallocated ring so the receive path never blocks or allocates.
// Files rotate by size and are fsync'ed at a configured period, so a log cut by power loss
// is readable up to its last whole event (LCM log events are self-delimiting). On a full
// disk (or any write error) logging stops, streaming goes on, and state() says so.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>

#include "daemon/spsc_ring.hpp"

namespace lcm {
class LogFile;
}

namespace tumble::rigd {

struct LogWriterParams {
    std::string dir;
    std::string prefix = "rigd";
    int64_t rotate_bytes = 512ll << 20;
    int64_t sync_period_ns = 1'000'000'000;
    size_t ring_bytes = 8u << 20;  // ~8 s of the full sensor rate (~1 MB/s) if the disk stalls
};

enum class LogState : uint8_t { kDisabled, kOk, kDiskFull, kError };
const char* to_string(LogState s);

struct LogCounters {
    uint64_t events = 0;        // written
    uint64_t bytes = 0;         // event payload bytes written
    uint64_t dropped_full = 0;  // refused: ring full (writer behind)
    uint64_t dropped_off = 0;   // refused: logging stopped (disk full, error)
    uint64_t files = 0;         // files opened
    uint64_t syncs = 0;
};

// Where published events go besides the bus: rigd's own log (LogWriter, live) or a file
// written in order (the replay, daemon/replay.hpp).
class LogSink {
  public:
    virtual ~LogSink() = default;
    // One event; false when refused (counted by the publisher as log_dropped).
    virtual bool submit(std::string_view channel,
                        int64_t timestamp_us,
                        std::span<const uint8_t> data) = 0;
};

class LogWriter final : public LogSink {
  public:
    explicit LogWriter(LogWriterParams p);
    ~LogWriter();
    LogWriter(const LogWriter&) = delete;
    LogWriter& operator=(const LogWriter&) = delete;

    // Opens the first file and starts the thread. False (with error()) if the first file
    // cannot be created.
    bool start();
    // Receive path: queue one event. Never blocks; false when dropped (counted).
    bool submit(std::string_view channel,
                int64_t timestamp_us,
                std::span<const uint8_t> data) override;
    // Writes what is queued, syncs, closes. Idempotent.
    void stop();

    LogState state() const { return state_.load(std::memory_order_acquire); }
    LogCounters counters() const;
    std::string current_file() const;
    std::string error() const;

  private:
    void run();
    bool open_next();
    void write_record(const std::vector<uint8_t>& rec);
    void sync_file();
    void fail(LogState s, const std::string& why);

    LogWriterParams p_;
    SpscRing ring_;
    std::thread thread_;
    std::atomic<bool> stop_{false};
    std::atomic<LogState> state_{LogState::kDisabled};
    mutable std::mutex mu_;  // guards file name, error text, counters snapshot
    std::condition_variable cv_;
    std::unique_ptr<lcm::LogFile> log_;
    std::string file_;
    std::string error_;
    int64_t file_bytes_ = 0;
    int64_t last_sync_ns_ = 0;
    int64_t eventnum_ = 0;
    int file_index_ = 0;
    std::atomic<uint64_t> dropped_full_{0};
    std::atomic<uint64_t> dropped_off_{0};
    LogCounters c_;
};

}  // namespace tumble::rigd
