#include "daemon/log_writer.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <lcm/lcm-cpp.hpp>

#include "util/bytes.hpp"

namespace tumble::rigd {

namespace {

int64_t mono_now_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// Record in the ring: timestamp_us (8, LE), channel length (2, LE), channel, data.
constexpr size_t kRecordHeader = 10;

}  // namespace

const char* to_string(LogState s) {
    switch (s) {
        case LogState::kDisabled: return "disabled";
        case LogState::kOk: return "ok";
        case LogState::kDiskFull: return "disk-full";
        case LogState::kError: return "error";
    }
    return "?";
}

LogWriter::LogWriter(LogWriterParams p) : p_(std::move(p)), ring_(p_.ring_bytes) {}

LogWriter::~LogWriter() { stop(); }

bool LogWriter::start() {
    if (thread_.joinable()) return true;
    if (!open_next()) return false;
    state_.store(LogState::kOk, std::memory_order_release);
    thread_ = std::thread([this] { run(); });
    return true;
}

bool LogWriter::open_next() {
    char stamp[32];
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
    const std::string name =
        p_.dir + "/" + p_.prefix + "-" + stamp + "-" + std::to_string(file_index_++) + ".lcm";
    auto next = std::make_unique<lcm::LogFile>(name, "w");
    if (!next->good()) {
        fail(errno == ENOSPC ? LogState::kDiskFull : LogState::kError,
             "cannot create " + name + ": " + std::strerror(errno));
        return false;
    }
    if (log_) sync_file();
    std::lock_guard<std::mutex> lk(mu_);
    log_ = std::move(next);
    file_ = name;
    file_bytes_ = 0;
    ++c_.files;
    return true;
}

bool LogWriter::submit(std::string_view channel,
                       int64_t timestamp_us,
                       std::span<const uint8_t> data) {
    if (state_.load(std::memory_order_acquire) != LogState::kOk) {
        dropped_off_.fetch_add(1, std::memory_order_relaxed);
        return false;
    }
    uint8_t hdr[kRecordHeader + 256];
    if (channel.size() > 256) return false;
    store_le64(hdr, static_cast<uint64_t>(timestamp_us));
    store_le16(hdr + 8, static_cast<uint16_t>(channel.size()));
    std::memcpy(hdr + kRecordHeader, channel.data(), channel.size());
    if (!ring_.push(std::span<const uint8_t>(hdr, kRecordHeader + channel.size()), data)) {
        dropped_full_.fetch_add(1, std::memory_order_relaxed);
        return false;
    }
    // The writer wakes on its own every 20 ms (run()); waking it per event cost a futex
    // wake and two context switches per datagram, most of rigd's CPU time at 750 MSOP/s
    // (docs/rigd.md "Figures"). Wake it early only when the ring fills up.
    if (ring_.used_bytes() > ring_.capacity() / 8) cv_.notify_one();
    return true;
}

void LogWriter::write_record(const std::vector<uint8_t>& rec) {
    if (rec.size() < kRecordHeader) return;
    const size_t chan_len = load_le16(rec.data() + 8);
    if (rec.size() < kRecordHeader + chan_len) return;
    if (state_.load(std::memory_order_acquire) != LogState::kOk) {
        dropped_off_.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    if (file_bytes_ >= p_.rotate_bytes && !open_next()) return;
    lcm::LogEvent ev;
    ev.eventnum = eventnum_++;
    ev.timestamp = static_cast<int64_t>(load_le64(rec.data()));
    ev.channel.assign(reinterpret_cast<const char*>(rec.data() + kRecordHeader), chan_len);
    ev.datalen = static_cast<int32_t>(rec.size() - kRecordHeader - chan_len);
    ev.data = const_cast<uint8_t*>(rec.data() + kRecordHeader + chan_len);
    errno = 0;
    if (log_->writeEvent(&ev) != 0 || std::ferror(log_->getFilePtr())) {
        fail(errno == ENOSPC ? LogState::kDiskFull : LogState::kError,
             std::string("write failed: ") + std::strerror(errno ? errno : EIO));
        return;
    }
    file_bytes_ += ev.datalen + static_cast<int64_t>(chan_len) + 32;
    std::lock_guard<std::mutex> lk(mu_);
    ++c_.events;
    c_.bytes += static_cast<uint64_t>(ev.datalen);
}

void LogWriter::sync_file() {
    if (!log_) return;
    FILE* f = log_->getFilePtr();
    // fflush moves LCM's stdio buffer to the kernel; fsync to the disk. A failure here is
    // how a full disk usually shows first.
    if (std::fflush(f) != 0 || ::fsync(fileno(f)) != 0) {
        fail(errno == ENOSPC ? LogState::kDiskFull : LogState::kError,
             std::string("sync failed: ") + std::strerror(errno));
        return;
    }
    std::lock_guard<std::mutex> lk(mu_);
    ++c_.syncs;
}

void LogWriter::fail(LogState s, const std::string& why) {
    state_.store(s, std::memory_order_release);
    std::lock_guard<std::mutex> lk(mu_);
    error_ = why;
}

void LogWriter::run() {
    // Under the deployed unit (CPUSchedulingPolicy=fifo) this thread inherits rigd's
    // real-time priority; the disk is not the controller's path, so it goes back to the
    // normal scheduler (lowering needs no privilege) and never holds a CPU the loop wants.
    int policy = SCHED_OTHER;
    sched_param sp{};
    if (pthread_getschedparam(pthread_self(), &policy, &sp) == 0 && policy != SCHED_OTHER) {
        sp.sched_priority = 0;
        pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
    }
    std::vector<uint8_t> rec;
    rec.reserve(4096);
    last_sync_ns_ = mono_now_ns();
    for (;;) {
        bool any = false;
        while (ring_.pop(rec)) {
            write_record(rec);
            any = true;
        }
        const int64_t now = mono_now_ns();
        if (state_.load(std::memory_order_acquire) == LogState::kOk &&
            now - last_sync_ns_ >= p_.sync_period_ns) {
            sync_file();
            last_sync_ns_ = now;
        }
        if (stop_.load(std::memory_order_acquire) && ring_.used_bytes() == 0) break;
        if (!any) {
            std::unique_lock<std::mutex> lk(mu_);
            cv_.wait_for(lk, std::chrono::milliseconds(20));
        }
    }
    if (state_.load(std::memory_order_acquire) == LogState::kOk) sync_file();
    std::lock_guard<std::mutex> lk(mu_);
    log_.reset();
}

void LogWriter::stop() {
    if (!thread_.joinable()) {
        log_.reset();
        return;
    }
    stop_.store(true, std::memory_order_release);
    cv_.notify_one();
    thread_.join();
}

LogCounters LogWriter::counters() const {
    std::lock_guard<std::mutex> lk(mu_);
    LogCounters c = c_;
    c.dropped_full = dropped_full_.load(std::memory_order_relaxed);
    c.dropped_off = dropped_off_.load(std::memory_order_relaxed);
    return c;
}

std::string LogWriter::current_file() const {
    std::lock_guard<std::mutex> lk(mu_);
    return file_;
}

std::string LogWriter::error() const {
    std::lock_guard<std::mutex> lk(mu_);
    return error_;
}

}  // namespace tumble::rigd
