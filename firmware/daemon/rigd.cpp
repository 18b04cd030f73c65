#include "daemon/rigd.hpp"

#include <poll.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>

#include "daemon/health.hpp"
#include "daemon/imu_channel.hpp"
#include "daemon/lidar_channel.hpp"
#include "daemon/log_writer.hpp"
#include "daemon/publisher.hpp"
#include "daemon/saave_stage.hpp"
#include "daemon/sd_notify.hpp"
#include "daemon/seconds.hpp"
#include "drivers/can_socket.hpp"
#include "drivers/mono_clock.hpp"
#include "io/proc_status.hpp"
#include "lcm/channels.hpp"
#include "rig/clock_map_t.hpp"
#include "rig/rig_lcm.hpp"

namespace tumble::rigd {

namespace {

using drivers::IoStatus;

constexpr int64_t kSecond = 1'000'000'000;
// The devices' retry and reopen timers run at least every 5 ms while one configures; once
// all stream, only staleness (0.2 s and up) and the 1 s health remain: 20 ms is enough.
constexpr int64_t kTickNs = 5'000'000, kStreamingTickNs = 20'000'000;

// The descriptors of one ppoll; index -1 is a descriptor not watched this round.
struct PollSet {
    std::array<pollfd, 4> fds{};
    nfds_t n = 0;
    int mti30 = -1, vn100 = -1, msop = -1, difop = -1;

    int add(int fd) {
        if (fd < 0) return -1;
        fds[n] = pollfd{fd, POLLIN, 0};
        return static_cast<int>(n++);
    }
    bool ready(int i) const { return i >= 0 && fds[static_cast<size_t>(i)].revents != 0; }
};

class Daemon {
  public:
    Daemon(const RigdConfig& cfg, const RunOptions& opt) : cfg_(cfg), opt_(opt) {}

    int setup();
    void loop(std::atomic<bool>& stop);
    void shutdown(RunStats* stats);
    // The replay: the same channels fed from captures on a virtual clock.
    void setup_replay(LogSink& sink, int64_t start_ns);
    bool replay(const std::vector<ReplayEvent>& events);
    void collect_replay_stats(ReplayStats& s) const;

  private:
    void start_log();
    bool setup_channels();
    void setup_saave();
    void feed(const ReplayEvent& e);
    void setup_can();
    int64_t poll_once(int64_t now);
    void read_ready(const PollSet& p, int64_t now);
    void periodic(int64_t now);
    void tick_devices(int64_t now);
    void notify_systemd(int64_t now);
    void publish_clock(int64_t now);
    void publish_calibration(int64_t now);
    bool sensors_fresh(int64_t now) const;
    void collect_stats(RunStats& s) const;
    void collect_sensor_stats(RunStats& s) const;
    void collect_usage(RunStats& s) const;  // CPU, memory, wall time

    const RigdConfig& cfg_;
    RunOptions opt_;
    std::unique_ptr<lcm::LCM> lcm_;  // live only
    std::unique_ptr<LogWriter> log_;
    std::unique_ptr<Publisher> pub_;
    Notifier notifier_;
    std::unique_ptr<drivers::CanSocket> can_;
    // One per enabled sensor; null when disabled.
    std::unique_ptr<LidarChannel> rs16_;
    std::unique_ptr<Mti30Channel> mti30_;
    std::unique_ptr<Vn100Channel> vn100_;
    std::unique_ptr<SaaveStage> saave_;  // on the MTi-30

    int64_t next_health_ns_ = 0, next_watchdog_ns_ = 0;
    bool ready_sent_ = false;
    int64_t start_ns_ = 0;
    uint64_t wakeups_ = 0;  // returns from the loop's poll
};

int Daemon::setup() {
    lcm_ = std::make_unique<lcm::LCM>(cfg_.lcm.url);
    if (!lcm_->good()) {
        std::fprintf(stderr, "rigd: cannot open LCM at %s\n", cfg_.lcm.url.c_str());
        return 1;
    }
    start_log();
    pub_ = std::make_unique<Publisher>(lcm_.get(), log_ ? log_.get() : nullptr);
    if (!setup_channels()) return 1;
    setup_can();
    setup_saave();
    start_ns_ = drivers::mono_now_ns();
    next_health_ns_ = start_ns_ + kSecond;
    // The log describes its rig from its first event on (then once a second).
    publish_calibration(start_ns_);
    // READY=1 waits for every enabled sensor to be fresh (periodic()): systemd's start
    // timeout then catches a rig that never comes up.
    return 0;
}

void Daemon::setup_saave() {
    if (!mti30_) return;
    saave_ = std::make_unique<SaaveStage>(cfg_.saave, *pub_, can_.get(), mti30_->device());
    mti30_->set_tap(saave_.get());
}

void Daemon::setup_replay(LogSink& sink, int64_t start_ns) {
    pub_ = std::make_unique<Publisher>(nullptr, &sink);
    // The channels without their sockets and ports: nothing is bound or opened.
    if (cfg_.rs16.enabled) rs16_ = std::make_unique<LidarChannel>(cfg_.rs16, *pub_);
    if (cfg_.mti30.enabled) mti30_ = std::make_unique<Mti30Channel>(cfg_.mti30, *pub_);
    if (cfg_.vn100.enabled) vn100_ = std::make_unique<Vn100Channel>(cfg_.vn100, *pub_);
    setup_saave();
    start_ns_ = start_ns;
    next_health_ns_ = start_ns_ + kSecond;
    publish_calibration(start_ns_);
}

// Before each event: the device timers and the once-a-second calibration up to its stamp.
bool Daemon::replay(const std::vector<ReplayEvent>& events) {
    int64_t last_ns = start_ns_;
    for (const ReplayEvent& e : events) {
        if (e.recv_ns < last_ns) {
            std::fprintf(stderr, "rigd: replay: events out of receive-stamp order\n");
            return false;
        }
        last_ns = e.recv_ns;
        while (next_health_ns_ <= e.recv_ns) {
            publish_calibration(next_health_ns_);
            next_health_ns_ += seconds_to_ns(cfg_.health_period_s);
        }
        tick_devices(e.recv_ns);
        feed(e);
        ++wakeups_;
    }
    return true;
}

void Daemon::feed(const ReplayEvent& e) {
    using Source = ReplayEvent::Source;
    const std::span<const uint8_t> bytes(e.bytes);
    switch (e.source) {
        case Source::kMsop:
        case Source::kDifop: {
            if (!rs16_) return;
            drivers::UdpDatagram dg;
            dg.data = e.bytes.data();
            dg.size = e.bytes.size();
            dg.recv_mono_ns = dg.user_mono_ns = e.recv_ns;
            dg.source_ip = e.src_ip;
            dg.source_port = e.src_port;
            rs16_->replay(dg, e.source == Source::kMsop);
            return;
        }
        case Source::kMti30:
            if (mti30_) mti30_->replay(bytes, e.recv_ns);
            return;
        case Source::kVn100:
            if (vn100_) vn100_->replay(bytes, e.recv_ns);
            return;
    }
}

void Daemon::collect_replay_stats(ReplayStats& s) const {
    s = ReplayStats{};
    s.events = wakeups_;
    if (rs16_) {
        s.msop = rs16_->msop_count();
        s.difop = rs16_->difop_count();
    }
    if (mti30_) s.mti_frames = mti30_->frames();
    if (vn100_) s.vn_frames = vn100_->frames();
    if (saave_) {
        s.saave = saave_->published();
        s.saave_lever_arm = saave_->lever_arm_published();
    }
    s.published = pub_->counters().messages;
    s.log_dropped = pub_->counters().log_dropped;
}

void Daemon::start_log() {
    if (!cfg_.log.enabled || !opt_.log_enabled) return;
    LogWriterParams lp;
    lp.dir = opt_.log_dir_override.empty() ? cfg_.log.dir : opt_.log_dir_override;
    lp.rotate_bytes = cfg_.log.rotate_bytes;
    lp.sync_period_ns = seconds_to_ns(cfg_.log.sync_period_s);
    log_ = std::make_unique<LogWriter>(lp);
    if (!log_->start()) {
        // The log is not the stream: go on without it and say so in health.
        std::fprintf(stderr, "rigd: logging disabled: %s\n", log_->error().c_str());
    }
}

// False when the RS-16's sockets cannot be bound (the message is on stderr).
bool Daemon::setup_channels() {
    if (cfg_.rs16.enabled) rs16_ = std::make_unique<LidarChannel>(cfg_.rs16, *pub_);
    if (cfg_.mti30.enabled) mti30_ = std::make_unique<Mti30Channel>(cfg_.mti30, *pub_);
    if (cfg_.vn100.enabled) vn100_ = std::make_unique<Vn100Channel>(cfg_.vn100, *pub_);
    return !rs16_ || rs16_->open();
}

void Daemon::setup_can() {
    if (opt_.can_fd >= 0) {
        can_ = std::make_unique<drivers::CanSocket>(drivers::CanConfig{});
        can_->adopt(drivers::FdHandle(opt_.can_fd));
    } else if (cfg_.can.enabled) {
        can_ = std::make_unique<drivers::CanSocket>(
            drivers::CanConfig{.interface = cfg_.can.interface});
        if (can_->open() != IoStatus::kOk) {
            std::fprintf(stderr,
                         "rigd: CAN interface %s not available: CAN output off\n",
                         cfg_.can.interface.c_str());
            can_.reset();
        }
    }
}

bool Daemon::sensors_fresh(int64_t now) const {
    if (rs16_ && !rs16_->fresh(now)) return false;
    if (mti30_ && !mti30_->streaming()) return false;
    if (vn100_ && !vn100_->streaming()) return false;
    return true;
}

void Daemon::periodic(int64_t now) {
    tick_devices(now);
    if (now >= next_health_ns_) {
        next_health_ns_ += seconds_to_ns(cfg_.health_period_s);
        if (next_health_ns_ <= now) next_health_ns_ = now + kSecond;
        pub_->publish(channels::kHealth,
                      build_health(now,
                                   HealthSources{.rs16 = rs16_.get(),
                                                 .mti30 = mti30_.get(),
                                                 .vn100 = vn100_.get(),
                                                 .log = log_.get()}),
                      now);
        publish_clock(now);
        publish_calibration(now);
    }
    notify_systemd(now);
}

void Daemon::tick_devices(int64_t now) {
    if (rs16_) rs16_->tick(now, opt_.verbose);
    if (mti30_) mti30_->tick(now, opt_.verbose);
    if (vn100_) vn100_->tick(now, opt_.verbose);
}

void Daemon::notify_systemd(int64_t now) {
    if (!ready_sent_ && sensors_fresh(now)) {
        notifier_.send("READY=1");
        ready_sent_ = true;
    }
    const int64_t ping = notifier_.ping_period_ns();
    if (cfg_.watchdog.enabled && ping > 0 && now >= next_watchdog_ns_ && sensors_fresh(now)) {
        notifier_.send("WATCHDOG=1");
        next_watchdog_ns_ = now + ping;
    }
}

void Daemon::publish_clock(int64_t now) {
    rig::clock_map_t m{};
    const auto c = drivers::sample_clocks();
    m.mono_ns = (c.mono_before_ns + c.mono_after_ns) / 2;
    m.realtime_ns = c.realtime_ns;
    m.offset_ns = m.realtime_ns - m.mono_ns;
    m.steps = rs16_ ? rs16_->clock_steps() : 0;
    const auto add = [&](const auto& channel) {
        const time::PassiveSync& s = channel.sync();
        if (!s.valid()) return;
        m.device.push_back(channel.name());
        m.device_offset_ns.push_back(s.offset_ns_at(0));
        m.device_drift_ppm.push_back(s.drift_ppm());
    };
    if (rs16_) add(*rs16_);
    if (mti30_) add(*mti30_);
    if (vn100_) add(*vn100_);
    m.num_devices = static_cast<int32_t>(m.device.size());
    pub_->publish(channels::kClock, m, now);
}

// The rig as configured, with the one fact rigd learns from the lidar: the range resolution it
// decodes with (docs/protocols/rs16.md §1.3), configured or by the DIFOP rule once a DIFOP came
// (0 before), so that a reader of the log uses rigd's value instead of working it out again.
void Daemon::publish_calibration(int64_t now) {
    rigspec::Rig rig = cfg_.rig;  // once a second, outside the sensor path
    if (rs16_ && (rig.lidar_range_resolution_m > 0 || rs16_->device().last_difop()))
        rig.lidar_range_resolution_m = rs16_->device().range_resolution_m();
    pub_->publish(channels::kCalibration, rigspec::to_message(rig, now), now);
}

void Daemon::loop(std::atomic<bool>& stop) {
    const int64_t end_ns = opt_.duration_s > 0 ? start_ns_ + seconds_to_ns(opt_.duration_s) : 0;
    while (!stop.load(std::memory_order_relaxed)) {
        const int64_t now = drivers::mono_now_ns();
        if (end_ns && now >= end_ns) break;
        if (mti30_) mti30_->service(now);
        if (vn100_) vn100_->service(now);
        periodic(poll_once(now));
    }
}

// One wait and what it found; returns the time after the wait.
int64_t Daemon::poll_once(int64_t now) {
    // The serial ports are always watched (the MTi-30 -> SAAVE -> CAN path); the MSOP
    // socket only once its batch period has passed since the last read: one wake-up
    // per period instead of one per datagram (750/s), which was most of rigd's CPU.
    // The datagrams wait in the socket buffer meanwhile; their receive stamps are the
    // kernel's, so only the publish is later, not the times (docs/rigd.md "How it works").
    PollSet p;
    const bool msop_due = rs16_ && rs16_->msop_due(now);
    if (mti30_) p.mti30 = p.add(mti30_->fd());
    if (vn100_) p.vn100 = p.add(vn100_->fd());
    if (msop_due) p.msop = p.add(rs16_->msop_fd());
    if (rs16_) p.difop = p.add(rs16_->difop_fd());
    int64_t wait_ns = ready_sent_ && sensors_fresh(now) ? kStreamingTickNs : kTickNs;
    if (rs16_ && !msop_due) wait_ns = std::min(wait_ns, rs16_->until_msop_due_ns(now));
    const timespec ts{.tv_sec = 0, .tv_nsec = static_cast<long>(wait_ns)};
    const int r = ::ppoll(p.fds.data(), p.n, &ts, nullptr);
    now = drivers::mono_now_ns();
    ++wakeups_;
    if (r > 0) read_ready(p, now);
    return now;
}

void Daemon::read_ready(const PollSet& p, int64_t now) {
    // Serial first: an MTi-30 frame does not wait behind a batch of datagrams.
    if (p.ready(p.mti30)) mti30_->read(now);
    if (p.ready(p.vn100)) vn100_->read(now);
    // A serial wake-up past half the batch period takes the MSOP batch along: its own
    // wake-up (a few ms later) is then not needed.
    if (p.ready(p.msop) || (rs16_ && p.msop < 0 && rs16_->msop_half_due(now)))
        rs16_->read_msop(now);
    if (p.ready(p.difop)) rs16_->read_difop();
}

void Daemon::shutdown(RunStats* stats) {
    notifier_.send("STOPPING=1");
    if (log_) log_->stop();
    if (stats) collect_stats(*stats);
}

void Daemon::collect_stats(RunStats& s) const {
    s = RunStats{};
    collect_sensor_stats(s);
    s.wakeups = wakeups_;
    const auto& p = pub_->counters();
    s.published = p.messages;
    s.lcm_errors = p.lcm_errors;
    s.log_dropped = p.log_dropped;
    s.log_state = log_ ? to_string(log_->state()) : "disabled";
    if (log_) {
        s.log_events = log_->counters().events;
        s.log_file = log_->current_file();
    }
    collect_usage(s);
}

void Daemon::collect_sensor_stats(RunStats& s) const {
    if (rs16_) {
        s.msop = rs16_->msop_count();
        s.difop = rs16_->difop_count();
        s.msop_latency = rs16_->msop_latency();
    }
    if (mti30_) {
        s.mti_frames = mti30_->frames();
        s.mti_latency = mti30_->latency();
    }
    if (vn100_) {
        s.vn_frames = vn100_->frames();
        s.vn_latency = vn100_->latency();
    }
    if (saave_) {
        s.saave = saave_->published();
        s.saave_lever_arm = saave_->lever_arm_published();
        s.can_frames = saave_->can_frames();
        s.saave_latency = saave_->latency();
        s.can_latency = saave_->can_latency();
    }
}

void Daemon::collect_usage(RunStats& s) const {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    s.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
              static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
    s.max_rss_kib = io::peak_rss_kib();
    s.wall_s = static_cast<double>(drivers::mono_now_ns() - start_ns_) * 1e-9;
}

}  // namespace

int run_daemon(const RigdConfig& cfg,
               const RunOptions& opt,
               std::atomic<bool>& stop,
               RunStats* stats) {
    Daemon d(cfg, opt);
    if (const int rc = d.setup(); rc != 0) return rc;
    d.loop(stop);
    d.shutdown(stats);
    return 0;
}

int replay_daemon(const RigdConfig& cfg,
                  const std::vector<ReplayEvent>& events,
                  LogSink& sink,
                  ReplayStats* stats) {
    Daemon d(cfg, RunOptions{});
    d.setup_replay(sink, events.empty() ? 0 : events.front().recv_ns);
    const bool ok = d.replay(events);
    if (stats) d.collect_replay_stats(*stats);
    return ok ? 0 : 1;
}

}  // namespace tumble::rigd
