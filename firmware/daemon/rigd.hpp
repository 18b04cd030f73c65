// The rig daemon: one event loop (poll) over the RS-16's UDP sockets and the two IMUs'
// serial ports. Every datagram and frame is stamped at receipt on CLOCK_MONOTONIC, its
// device clock translated by a passive synchronisation filter, published raw with its
// decoded values on LCM (each once, on one channel) and into rigd's own log; the MTi-30
// stream runs through SAAVE (detector, estimator, causal filter) and goes out on LCM and
// SocketCAN right away. Health, the clock mapping and the rig calibration go out at 1 Hz.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/latency_histogram.hpp"

namespace tumble::rigd {

struct RunOptions {
    bool log_enabled = true;       // with the config's log.enabled
    std::string log_dir_override;  // non-empty: replaces log.dir
    double duration_s = 0.0;       // > 0: stop after this long (tests, bench)
    bool verbose = false;          // state changes on stderr
    int can_fd = -1;               // >= 0: send CAN frames on this fd (a socketpair in tests)
};

struct RunStats {
    uint64_t msop = 0, difop = 0, mti_frames = 0, vn_frames = 0, saave = 0, can_frames = 0;
    uint64_t saave_lever_arm = 0;  // SAAVE_LEVER_ARM messages (lever-arm blocks fused)
    uint64_t published = 0, lcm_errors = 0, log_events = 0, log_dropped = 0;
    std::string log_state;
    std::string log_file;
    uint64_t wakeups = 0;  // returns from the loop's poll
    // Receipt to publish; can: MTi-30 frame receipt to its 3 SAAVE frames written (CAN on).
    LatencyHistogram msop_latency, mti_latency, vn_latency, saave_latency, can_latency;
    double cpu_s = 0.0;  // user + system
    double wall_s = 0.0;
    long max_rss_kib = 0;
};

// Runs until `stop` becomes true (signal) or the duration passes. Returns the exit status:
// 0 clean stop, 1 a resource could not be set up (message on stderr).
int run_daemon(const RigdConfig& cfg,
               const RunOptions& opt,
               std::atomic<bool>& stop,
               RunStats* stats = nullptr);

class LogSink;

// One captured datagram or serial chunk, as the replay feeds it (daemon/replay.hpp).
struct ReplayEvent {
    enum class Source : uint8_t { kMsop, kDifop, kMti30, kVn100 };
    Source source = Source::kMsop;
    int64_t recv_ns = 0;  // the capture's receive stamp, CLOCK_MONOTONIC of the rig
    uint32_t src_ip = 0;  // datagrams: IPv4 source, host byte order
    uint16_t src_port = 0;
    std::vector<uint8_t> bytes;
};

struct ReplayStats {
    uint64_t events = 0, msop = 0, difop = 0, mti_frames = 0, vn_frames = 0, saave = 0;
    uint64_t saave_lever_arm = 0;
    uint64_t published = 0, log_dropped = 0;
};

// rigd offline (docs/rigd.md "Replay"): the events, in receive-stamp order, through the same
// channels as live (decoding, stamping, passive sync, SAAVE) on a virtual clock that is the
// stamp of the event being fed; nothing is read from a clock, nothing goes on a bus, device
// commands go nowhere. Every message goes to `sink` with its stamp, the calibration first and
// then once a second of the virtual clock; health and the clock mapping, which describe the
// machine rigd runs on, are not made. Returns 0, or 1 when an event is out of order.
int replay_daemon(const RigdConfig& cfg,
                  const std::vector<ReplayEvent>& events,
                  LogSink& sink,
                  ReplayStats* stats = nullptr);

}  // namespace tumble::rigd
