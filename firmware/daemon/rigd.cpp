#include "daemon/rigd.hpp"

#include <poll.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <vector>

#include "can/saave_frames.hpp"
#include "daemon/log_writer.hpp"
#include "daemon/publisher.hpp"
#include "daemon/sd_notify.hpp"
#include "devices/mti30/mti30_device.hpp"
#include "devices/rs16/rs16_device.hpp"
#include "devices/vn100/vn100_device.hpp"
#include "drivers/can_socket.hpp"
#include "drivers/mono_clock.hpp"
#include "drivers/serial_port.hpp"
#include "drivers/udp_socket.hpp"
#include "io/proc_status.hpp"
#include "lcm/channels.hpp"
#include "rig/calibration_t.hpp"
#include "rig/clock_map_t.hpp"
#include "rig/health_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/rig_lcm.hpp"
#include "rig/saave_state_t.hpp"
#include "rs16/scan.hpp"
#include "saave/pipeline.hpp"
#include "time/passive_sync.hpp"

namespace tumble::rigd {

namespace {

using drivers::IoStatus;

constexpr int64_t kSecond = 1'000'000'000;
// Latency floors subtracted by the sync filters (docs/design.md "One clock"): an RS-16 MSOP
// packet leaves the sensor 1.332 ms after its first firing (docs/protocols/rs16.md §2.1, single
// return).
constexpr int64_t kRs16FloorNs = 1'332'000;
// Serial: a 54-byte MTi-30 frame takes 4.7 ms on the wire at 115200 baud (10 bits a byte);
// the sample instant precedes the frame's last byte by at least that.
int64_t serial_floor_ns(size_t frame_bytes, uint32_t baud) {
    return static_cast<int64_t>(static_cast<double>(frame_bytes) * 10.0 / baud * 1e9);
}
// Xsens SampleTimeFine: 10 kHz ticks, wraps after one day (docs/protocols/xbus.md §1.4).
constexpr uint64_t kStfModulus = 864'000'000;
constexpr int64_t kStfTickNs = 100'000;

template <size_t N>
void copy3(double (&dst)[N], const std::array<double, 3>& src) {
    for (size_t i = 0; i < 3; ++i) dst[i] = src[i];
}

class Daemon;

// Bridges a device state machine to its serial port and the daemon.
struct MtiIo final : devices::Mti30Io {
    Daemon* d = nullptr;
    drivers::SerialPort* port = nullptr;
    bool write(std::span<const uint8_t> frame) override;
    bool set_baud(uint32_t bps) override;
    void on_sample(const devices::Mti30Sample& s) override;
};
struct VnIo final : devices::Vn100Io {
    Daemon* d = nullptr;
    drivers::SerialPort* port = nullptr;
    bool write(std::span<const uint8_t> bytes) override;
    bool set_baud(uint32_t bps) override;
    void on_sample(const devices::Vn100Sample& s) override;
};
struct Rs16Io final : devices::Rs16Io {
    drivers::UdpSender* sender = nullptr;
    bool send_ucwp(std::span<const uint8_t> p) override {
        return sender && sender->send(p).status == IoStatus::kOk;
    }
};

class Daemon {
  public:
    Daemon(const RigdConfig& cfg, const RunOptions& opt)
        : cfg_(cfg),
          opt_(opt),
          lcm_(cfg.lcm.url),
          saave_(cfg.saave),
          mti_sync_(time::PassiveSyncParams{}),
          vn_sync_(time::PassiveSyncParams{}),
          rs16_sync_(time::PassiveSyncParams{.latency_floor_ns = kRs16FloorNs}),
          stf_unwrap_(kStfModulus) {}

    int setup();
    void loop(std::atomic<bool>& stop);
    void shutdown(RunStats* stats);

    void on_mti_sample(const devices::Mti30Sample& s);
    void on_vn_sample(const devices::Vn100Sample& s);

  private:
    void setup_devices();
    void service_serial(drivers::SerialPort& port,
                        bool& was_open,
                        int64_t now,
                        void (Daemon::*opened)(int64_t),
                        void (Daemon::*lost)(int64_t));
    void mti_opened(int64_t now) { mti_dev_->on_open(now); }
    void mti_lost(int64_t now) { mti_dev_->on_lost(now); }
    void vn_opened(int64_t now) { vn_dev_->on_open(now); }
    void vn_lost(int64_t now) { vn_dev_->on_lost(now); }
    void read_serial(drivers::SerialPort& port, bool is_mti, int64_t now);
    size_t read_udp(drivers::UdpReceiver& rx, bool msop);
    int64_t next_msop_period_ns(size_t batch, int64_t since_last_ns) const;
    void handle_datagram(const drivers::UdpDatagram& dg, bool msop);
    bool run_saave(const devices::Mti30Sample& s, int64_t t_ns);
    void publish_saave(int64_t recv_ns);
    void send_can(const saave::PipelineOutput& out, uint16_t packet_counter, int64_t t_ns);
    void periodic(int64_t now);
    void publish_health(int64_t now);
    void publish_clock(int64_t now);
    void publish_calibration(int64_t now);
    bool sensors_fresh(int64_t now) const;
    void note_state(const char* device, const char* state);

    const RigdConfig& cfg_;
    RunOptions opt_;
    lcm::LCM lcm_;
    std::unique_ptr<LogWriter> log_;
    std::unique_ptr<Publisher> pub_;
    Notifier notifier_;

    std::unique_ptr<drivers::UdpReceiver> msop_rx_, difop_rx_;
    std::unique_ptr<drivers::UdpSender> ucwp_tx_;
    std::unique_ptr<drivers::SerialPort> mti_port_, vn_port_;
    std::unique_ptr<drivers::CanSocket> can_;
    MtiIo mti_io_;
    VnIo vn_io_;
    Rs16Io rs16_io_;
    std::unique_ptr<devices::Mti30Device> mti_dev_;
    std::unique_ptr<devices::Vn100Device> vn_dev_;
    std::unique_ptr<devices::Rs16Device> rs16_dev_;
    bool mti_open_ = false, vn_open_ = false;

    saave::Pipeline saave_;
    time::PassiveSync mti_sync_, vn_sync_, rs16_sync_;
    time::Unwrapper stf_unwrap_;
    int64_t msop_seq_ = 0, difop_seq_ = 0, mti_seq_ = 0, vn_seq_ = 0;
    uint8_t can_counter_ = 0;

    // Messages reused for every frame: their vectors keep their capacity (no allocation per
    // packet once they have grown to the largest frame).
    rig::lidar_packet_t lidar_msg_{};
    rig::imu_sample_t imu_msg_{};
    rig::saave_state_t saave_msg_{};
    std::array<drivers::UdpDatagram, drivers::UdpReceiver::kBatch> dgrams_{};
    std::array<uint8_t, 4096> serial_buf_{};

    int64_t next_health_ns_ = 0, next_watchdog_ns_ = 0;
    // MSOP is read in batches: its socket is polled again only this long after a read
    // (rs16.batch_period_s; 0 = on every datagram).
    int64_t msop_batch_ns_ = 0, next_msop_ns_ = 0, last_msop_read_ns_ = 0;
    bool ready_sent_ = false;
    int64_t start_ns_ = 0;
    RunStats stats_;
    const char* last_state_[3] = {nullptr, nullptr, nullptr};
};

bool MtiIo::write(std::span<const uint8_t> frame) {
    if (!port || !port->is_open()) return false;
    return port->write_until(frame, drivers::mono_now_ns() + 50'000'000).status == IoStatus::kOk;
}
bool MtiIo::set_baud(uint32_t bps) {
    return port && port->is_open() && port->set_baud(bps) == IoStatus::kOk;
}
void MtiIo::on_sample(const devices::Mti30Sample& s) { d->on_mti_sample(s); }
bool VnIo::write(std::span<const uint8_t> bytes) {
    if (!port || !port->is_open()) return false;
    return port->write_until(bytes, drivers::mono_now_ns() + 50'000'000).status == IoStatus::kOk;
}
bool VnIo::set_baud(uint32_t bps) {
    return port && port->is_open() && port->set_baud(bps) == IoStatus::kOk;
}
void VnIo::on_sample(const devices::Vn100Sample& s) { d->on_vn_sample(s); }

int Daemon::setup() {
    if (!lcm_.good()) {
        std::fprintf(stderr, "rigd: cannot open LCM at %s\n", cfg_.lcm.url.c_str());
        return 1;
    }
    if (cfg_.log.enabled && opt_.log_enabled) {
        LogWriterParams lp;
        lp.dir = opt_.log_dir_override.empty() ? cfg_.log.dir : opt_.log_dir_override;
        lp.rotate_bytes = cfg_.log.rotate_bytes;
        lp.sync_period_ns = static_cast<int64_t>(cfg_.log.sync_period_s * 1e9);
        log_ = std::make_unique<LogWriter>(lp);
        if (!log_->start()) {
            // The log is not the stream: go on without it and say so in health.
            std::fprintf(stderr, "rigd: logging disabled: %s\n", log_->error().c_str());
        }
    }
    pub_ = std::make_unique<Publisher>(lcm_, log_ ? log_.get() : nullptr);
    setup_devices();
    if (cfg_.rs16.enabled) {
        for (auto* rx : {msop_rx_.get(), difop_rx_.get()}) {
            if (rx->open() != IoStatus::kOk) {
                std::fprintf(stderr,
                             "rigd: cannot bind UDP %s: %s\n",
                             cfg_.rs16.bind_address.c_str(),
                             std::strerror(errno));
                return 1;
            }
        }
        if (ucwp_tx_->open() != IoStatus::kOk)
            std::fprintf(stderr, "rigd: cannot open the UCWP sender; rpm stays as it is\n");
    }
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
    start_ns_ = drivers::mono_now_ns();
    next_health_ns_ = start_ns_ + kSecond;
    msop_batch_ns_ = static_cast<int64_t>(cfg_.rs16.batch_period_s * 1e9);
    // READY=1 waits for every enabled sensor to be fresh (periodic()): systemd's start
    // timeout then catches a rig that never comes up.
    return 0;
}

void Daemon::setup_devices() {
    const auto to_ns = [](double s) { return static_cast<int64_t>(s * 1e9); };
    if (cfg_.rs16.enabled) {
        const auto& r = cfg_.rs16;
        drivers::UdpReceiverConfig rc;
        rc.bind_address = r.bind_address;
        rc.source_address = r.lidar_address;
        rc.rcvbuf_bytes = r.rcvbuf_bytes;
        rc.port = static_cast<uint16_t>(r.msop_port);
        msop_rx_ = std::make_unique<drivers::UdpReceiver>(rc);
        rc.port = static_cast<uint16_t>(r.difop_port);
        difop_rx_ = std::make_unique<drivers::UdpReceiver>(rc);
        drivers::UdpSenderConfig uc;
        uc.dest_address = r.lidar_address;
        uc.dest_port = static_cast<uint16_t>(r.ucwp_port);
        ucwp_tx_ = std::make_unique<drivers::UdpSender>(uc);
        rs16_io_.sender = ucwp_tx_.get();
        rs16_dev_ = std::make_unique<devices::Rs16Device>(
            devices::Rs16Params{.rpm = static_cast<uint16_t>(r.rpm),
                                .stale_ns = to_ns(r.stale_after_s),
                                .range_resolution_override_m = r.range_resolution_m},
            rs16_io_);
    }
    const auto retry = [&](const ImuDeviceConfig& d) {
        return devices::RetryParams{.tries_per_step = d.config_retries,
                                    .retry_period_ns = to_ns(d.retry_period_s),
                                    .backoff_initial_ns = to_ns(d.retry_period_s) * 2,
                                    .backoff_max_ns = to_ns(d.backoff_max_s)};
    };
    const auto serial = [&](const ImuDeviceConfig& d) {
        drivers::SerialConfig sc;
        sc.path = d.device;
        sc.baud_bps = static_cast<uint32_t>(d.initial_baud);
        sc.reopen_max_ns = to_ns(d.reopen_max_s);
        return std::make_unique<drivers::SerialPort>(sc);
    };
    if (cfg_.mti30.enabled) {
        const auto& d = cfg_.mti30;
        mti_port_ = serial(d);
        mti_io_.d = this;
        mti_io_.port = mti_port_.get();
        mti_dev_ = std::make_unique<devices::Mti30Device>(
            devices::Mti30Params{.rate_hz = d.rate_hz,
                                 .baud_bps = static_cast<uint32_t>(d.baud),
                                 .initial_baud_bps = static_cast<uint32_t>(d.initial_baud),
                                 .stale_ns = to_ns(d.stale_after_s),
                                 .retry = retry(d),
                                 .require_mti10_id = d.require_mti10_id},
            mti_io_);
    }
    if (cfg_.vn100.enabled) {
        const auto& d = cfg_.vn100;
        vn_port_ = serial(d);
        vn_io_.d = this;
        vn_io_.port = vn_port_.get();
        vn_dev_ = std::make_unique<devices::Vn100Device>(
            devices::Vn100Params{.rate_hz = d.rate_hz,
                                 .baud_bps = static_cast<uint32_t>(d.baud),
                                 .initial_baud_bps = static_cast<uint32_t>(d.initial_baud),
                                 .stale_ns = to_ns(d.stale_after_s),
                                 .retry = retry(d)},
            vn_io_);
    }
    lidar_msg_.data.reserve(2048);
    imu_msg_.raw.reserve(1024);
}

void Daemon::note_state(const char* device, const char* state) {
    const int i = device[0] == 'r' ? 0 : device[0] == 'm' ? 1 : 2;
    if (last_state_[i] == state) return;
    last_state_[i] = state;
    if (opt_.verbose) std::fprintf(stderr, "rigd: %s: %s\n", device, state);
}

void Daemon::service_serial(drivers::SerialPort& port,
                            bool& was_open,
                            int64_t now,
                            void (Daemon::*opened)(int64_t),
                            void (Daemon::*lost)(int64_t)) {
    if (port.is_open()) return;
    if (was_open) {
        was_open = false;
        (this->*lost)(now);
    }
    if (port.service(now) == IoStatus::kOk) {
        was_open = true;
        (this->*opened)(now);
    }
}

void Daemon::read_serial(drivers::SerialPort& port, bool is_mti, int64_t now) {
    for (int i = 0; i < 8; ++i) {
        const auto r = port.read(serial_buf_);
        // The stamp of a chunk is the moment its read returned (docs/design.md "One clock").
        const int64_t recv_ns = drivers::mono_now_ns();
        if (r.status == IoStatus::kOk && r.bytes > 0) {
            const std::span<const uint8_t> chunk(serial_buf_.data(), r.bytes);
            if (is_mti)
                mti_dev_->on_bytes(chunk, recv_ns, now);
            else
                vn_dev_->on_bytes(chunk, recv_ns, now);
            if (r.bytes < serial_buf_.size()) return;
            continue;
        }
        if (r.status == IoStatus::kLost || r.status == IoStatus::kClosed) {
            if (is_mti && mti_open_) {
                mti_open_ = false;
                mti_dev_->on_lost(now);
            }
            if (!is_mti && vn_open_) {
                vn_open_ = false;
                vn_dev_->on_lost(now);
            }
        }
        return;
    }
}

void Daemon::on_mti_sample(const devices::Mti30Sample& s) {
    const auto& x = s.sample;
    rig::imu_sample_t& m = imu_msg_;
    m.device = rig::imu_sample_t::DEVICE_MTI30;
    m.recv_ns = s.recv_ns;
    m.device_time_ns = 0;
    m.t_ns = s.recv_ns - serial_floor_ns(s.frame.size(), mti_port_->baud_bps());
    if (x.has_sample_time_fine) {
        m.device_time_ns = stf_unwrap_.unwrap(x.sample_time_fine) * kStfTickNs;
        mti_sync_.add(m.device_time_ns, s.recv_ns);
        if (mti_sync_.valid())
            m.t_ns = mti_sync_.to_mono(m.device_time_ns) -
                     serial_floor_ns(s.frame.size(), mti_port_->baud_bps());
    }
    m.seq = mti_seq_++;
    m.packet_counter = x.has_packet_counter ? x.packet_counter : -1;
    copy3(m.gyro_radps, x.rate_of_turn_radps);
    copy3(m.accel_mps2, x.acceleration_mps2);
    for (size_t i = 0; i < 3; ++i) {
        m.gyro_clip[i] = x.gyro_clip[i];
        m.accel_clip[i] = x.accel_clip[i];
    }
    m.status = static_cast<int32_t>(x.status_word);
    m.raw_len = static_cast<int32_t>(s.frame.size());
    m.raw.assign(s.frame.begin(), s.frame.end());
    // SAAVE (and its CAN frames) before this sample's LCM publish and log submit: CAN is the
    // controller's path (1 ms from the frame's arrival); the bus and the log can wait.
    const bool saave_ran = x.has_rate_of_turn && x.has_acceleration && run_saave(s, m.t_ns);
    pub_->publish(channels::kImuMti30, m, s.recv_ns);
    ++stats_.mti_frames;
    stats_.mti_latency.add(drivers::mono_now_ns() - s.recv_ns);
    if (saave_ran) publish_saave(s.recv_ns);
}

bool Daemon::run_saave(const devices::Mti30Sample& s, int64_t t_ns) {
    saave::PipelineInput in;
    in.t_s = static_cast<double>(t_ns) * 1e-9;
    in.gyro_radps = s.sample.rate_of_turn_radps;
    in.accel_mps2 = s.sample.acceleration_mps2;
    in.gyro_clip = s.sample.gyro_clip;
    in.accel_clip = s.sample.accel_clip;
    saave::PipelineOutput out;
    if (saave_.step(in, out) != saave::PipelineStatus::kOk) return false;
    rig::saave_state_t& m = saave_msg_;
    m.t_ns = t_ns;
    m.recv_ns = s.recv_ns;
    m.packet_counter = s.sample.packet_counter;
    copy3(m.omega_radps, out.omega_radps);
    for (size_t i = 0; i < 9; ++i) m.cov_rad2ps2[i] = out.cov_rad2ps2[i];
    copy3(m.raw_estimate_radps, out.raw_radps);
    for (size_t i = 0; i < 3; ++i) {
        m.saturated[i] = out.saturated[i];
        m.source[i] = static_cast<int8_t>(out.source[i]);
    }
    m.reject_reason = static_cast<int8_t>(out.reason);
    send_can(out, s.sample.packet_counter, t_ns);
    if (can_) stats_.can_latency.add(drivers::mono_now_ns() - s.recv_ns);
    return true;
}

void Daemon::publish_saave(int64_t recv_ns) {
    pub_->publish(channels::kSaaveMti30, saave_msg_, recv_ns);
    ++stats_.saave;
    stats_.saave_latency.add(drivers::mono_now_ns() - recv_ns);
}

void Daemon::send_can(const saave::PipelineOutput& out, uint16_t packet_counter, int64_t t_ns) {
    if (!can_) return;
    const uint8_t counter = can_counter_++ & 0x0F;
    can::SaaveStatus st;
    st.counter = counter;
    st.healthy = mti_dev_ && mti_dev_->state() == devices::Mti30State::kStreaming;
    st.reject_reason = static_cast<uint8_t>(out.reason);
    st.packet_counter = packet_counter;
    const int64_t age = drivers::mono_now_ns() - t_ns;
    st.age_us = static_cast<uint16_t>(std::clamp<int64_t>(age / 1000, 0, 65535));
    can::SaaveRate rate;
    rate.counter = counter;
    can::SaaveSigma sig;
    sig.counter = counter;
    for (size_t i = 0; i < 3; ++i) {
        st.saturated[i] = out.saturated[i];
        st.source[i] = static_cast<can::AxisSource>(out.source[i]);
        rate.omega_radps[i] = out.omega_radps[i];
        rate.valid[i] = std::isfinite(out.omega_radps[i]);
        sig.sigma_radps[i] = std::sqrt(out.cov_rad2ps2[i * 4]);
    }
    const std::array<can_frame, 3> frames = {drivers::to_can_frame(can::encode(st).frame),
                                             drivers::to_can_frame(can::encode(rate).frame),
                                             drivers::to_can_frame(can::encode(sig).frame)};
    // One sendmmsg: three writes would let the reader each one wakes preempt rigd between
    // the frames (seen as ms between the Status and the Sigma frame on a loaded machine).
    stats_.can_frames += can_->send_all(frames);
}

void Daemon::on_vn_sample(const devices::Vn100Sample& s) {
    const auto& x = s.sample;
    rig::imu_sample_t& m = imu_msg_;
    m.device = rig::imu_sample_t::DEVICE_VN100;
    m.recv_ns = s.recv_ns;
    m.device_time_ns = x.has_time_startup ? static_cast<int64_t>(x.time_startup_ns) : 0;
    const int64_t floor_ns = serial_floor_ns(s.frame.size(), vn_port_->baud_bps());
    m.t_ns = s.recv_ns - floor_ns;
    if (x.has_time_startup) {
        vn_sync_.add(m.device_time_ns, s.recv_ns);
        if (vn_sync_.valid()) m.t_ns = vn_sync_.to_mono(m.device_time_ns) - floor_ns;
    }
    m.seq = vn_seq_++;
    m.packet_counter = static_cast<int32_t>(m.seq & 0xFFFF);
    for (size_t i = 0; i < 3; ++i) {
        m.gyro_radps[i] = static_cast<double>(x.angular_rate_radps[i]);
        m.accel_mps2[i] = static_cast<double>(x.accel_mps2[i]);
        m.gyro_clip[i] = x.gyro_sat[i];
        m.accel_clip[i] = x.accel_sat[i];
    }
    m.status = x.sens_sat;
    m.raw_len = static_cast<int32_t>(s.frame.size());
    m.raw.assign(s.frame.begin(), s.frame.end());
    pub_->publish(channels::kImuVn100, m, s.recv_ns);
    ++stats_.vn_frames;
    stats_.vn_latency.add(drivers::mono_now_ns() - s.recv_ns);
}

size_t Daemon::read_udp(drivers::UdpReceiver& rx, bool msop) {
    // A batch period's worth can exceed one recvmmsg batch at replay rates well above the
    // nominal 750/s: take full batches while they come (bounded, so the serial ports are
    // looked at again within a few hundred datagrams).
    size_t total = 0;
    for (int b = 0; b < 8; ++b) {
        size_t n = 0;
        if (rx.receive(dgrams_, 0, &n) != IoStatus::kOk) break;
        for (size_t i = 0; i < n; ++i) handle_datagram(dgrams_[i], msop);
        total += n;
        if (n < dgrams_.size()) break;
    }
    return total;
}

int64_t Daemon::next_msop_period_ns(size_t batch, int64_t since_last_ns) const {
    // Bursts on LCM stay short: the period is cut so that a batch holds about kMaxBurst
    // datagrams at the rate just seen (above 800/s; replays faster than the lidar), which
    // keeps subscribers' queues from seeing hundreds back to back. At the nominal 750/s
    // (7.5 a 10 ms period) the full period stays. From the rate, not the last count alone,
    // so it does not swing between a long and a short period.
    constexpr int64_t kMaxBurst = 8;
    if (msop_batch_ns_ <= 0 || batch == 0 || since_last_ns <= 0) return msop_batch_ns_;
    const int64_t per_datagram_ns = since_last_ns / static_cast<int64_t>(batch);
    return std::clamp<int64_t>(
        per_datagram_ns * kMaxBurst, std::min<int64_t>(500'000, msop_batch_ns_), msop_batch_ns_);
}

void Daemon::handle_datagram(const drivers::UdpDatagram& dg, bool msop) {
    const std::span<const uint8_t> bytes(dg.data, dg.size);
    const int64_t now = dg.user_mono_ns;
    rig::lidar_packet_t& m = lidar_msg_;
    m.recv_ns = dg.recv_mono_ns;
    m.recv_user_ns = dg.user_mono_ns;
    m.device_time_ns = 0;
    m.t_ns = dg.recv_mono_ns - kRs16FloorNs;
    if (msop) {
        const auto info = rs16_dev_->on_msop(bytes, now);
        if (info.header_utc_ns) {
            m.device_time_ns = *info.header_utc_ns;
            rs16_sync_.add(m.device_time_ns, dg.recv_mono_ns);
            if (rs16_sync_.valid()) m.t_ns = rs16_sync_.to_mono(m.device_time_ns);
        }
        m.seq = msop_seq_++;
    } else {
        rs16_dev_->on_difop(bytes, now);
        m.seq = difop_seq_++;
    }
    m.src_port = static_cast<int16_t>(dg.source_port);
    m.dst_port = static_cast<int16_t>(msop ? cfg_.rs16.msop_port : cfg_.rs16.difop_port);
    m.src_ip = static_cast<int32_t>(dg.source_ip);
    m.len = static_cast<int32_t>(dg.size);
    m.data.assign(bytes.begin(), bytes.end());
    pub_->publish(msop ? channels::kRs16Msop : channels::kRs16Difop, m, dg.recv_mono_ns);
    if (msop) {
        ++stats_.msop;
        stats_.msop_latency.add(drivers::mono_now_ns() - dg.recv_mono_ns);
    } else {
        ++stats_.difop;
    }
}

bool Daemon::sensors_fresh(int64_t now) const {
    if (rs16_dev_ && rs16_dev_->state() != devices::Rs16State::kStreaming &&
        rs16_dev_->state() != devices::Rs16State::kRpmFailed)
        return false;
    if (rs16_dev_ &&
        now - rs16_dev_->last_msop_ns() > static_cast<int64_t>(cfg_.rs16.stale_after_s * 1e9))
        return false;
    if (mti_dev_ && mti_dev_->state() != devices::Mti30State::kStreaming) return false;
    if (vn_dev_ && vn_dev_->state() != devices::Vn100State::kStreaming) return false;
    return true;
}

void Daemon::periodic(int64_t now) {
    if (rs16_dev_) {
        rs16_dev_->tick(now);
        note_state("rs16", devices::to_string(rs16_dev_->state()));
    }
    if (mti_dev_) {
        mti_dev_->tick(now);
        note_state("mti30", devices::to_string(mti_dev_->state()));
    }
    if (vn_dev_) {
        vn_dev_->tick(now);
        note_state("vn100", devices::to_string(vn_dev_->state()));
    }
    if (now >= next_health_ns_) {
        next_health_ns_ += static_cast<int64_t>(cfg_.health_period_s * 1e9);
        if (next_health_ns_ <= now) next_health_ns_ = now + kSecond;
        publish_health(now);
        publish_clock(now);
        publish_calibration(now);
    }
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

namespace {

// The health of one IMU (docs/rigd.md "Health"): both device classes expose the same counters;
// `missing` is what each counts as lost samples (MTi-30: packet-counter gaps, VN-100: the
// samples missing across TimeStartup jumps).
template <typename Device>
rig::device_health_t imu_health(const char* name,
                                const Device& dev,
                                const time::PassiveSync& sync,
                                uint64_t missing) {
    const auto& c = dev.counters();
    const auto& f = dev.framer_counters();
    rig::device_health_t d{};
    d.name = name;
    d.state = static_cast<int8_t>(dev.state());
    d.state_name = devices::to_string(dev.state());
    d.frames = static_cast<int64_t>(f.frames);
    d.checksum_errors = static_cast<int64_t>(f.checksum_errors + f.length_errors);
    d.resync_bytes = static_cast<int64_t>(f.resync_bytes);
    d.gaps = static_cast<int64_t>(missing);
    d.drops = static_cast<int64_t>(c.decode_errors + f.overflow_bytes);
    d.duplicates = static_cast<int64_t>(c.duplicates);
    d.reorders = static_cast<int64_t>(c.reorders);
    d.reconnects = static_cast<int64_t>(c.reconnects);
    d.last_frame_ns = dev.last_sample_ns();
    d.clock_offset_ns = sync.valid() ? sync.offset_ns_at(0) : 0.0;
    d.clock_drift_ppm = sync.drift_ppm();
    return d;
}

}  // namespace

void Daemon::publish_health(int64_t now) {
    rig::health_t h{};
    const auto clocks = drivers::sample_clocks();
    h.mono_ns = now;
    h.realtime_ns = clocks.realtime_ns;
    h.clock_steps = msop_rx_ ? msop_rx_->clock_map().steps() : 0;
    h.logging = log_ && log_->state() == LogState::kOk;
    h.log_state = log_ ? to_string(log_->state()) : "disabled";
    if (rs16_dev_) {
        const auto& c = rs16_dev_->counters();
        const auto& u1 = msop_rx_->counters();
        const auto& u2 = difop_rx_->counters();
        rig::device_health_t d{};
        d.name = "rs16";
        d.state = static_cast<int8_t>(rs16_dev_->state());
        d.state_name = devices::to_string(rs16_dev_->state());
        d.frames = static_cast<int64_t>(c.msop + c.difop);
        d.checksum_errors = static_cast<int64_t>(c.bad_msop + c.bad_difop);
        d.gaps = static_cast<int64_t>(c.missing);
        d.drops = static_cast<int64_t>(u1.wrong_size + u1.foreign_source + u1.truncated +
                                       u2.wrong_size + u2.foreign_source + u2.truncated);
        d.duplicates = static_cast<int64_t>(c.duplicates);
        d.reorders = static_cast<int64_t>(c.reorders);
        d.last_frame_ns = rs16_dev_->last_msop_ns();
        d.clock_offset_ns = rs16_sync_.valid() ? rs16_sync_.offset_ns_at(0) : 0.0;
        d.clock_drift_ppm = rs16_sync_.drift_ppm();
        h.devices.push_back(d);
    }
    if (mti_dev_)
        h.devices.push_back(imu_health("mti30", *mti_dev_, mti_sync_, mti_dev_->counters().gaps));
    if (vn_dev_)
        h.devices.push_back(imu_health("vn100", *vn_dev_, vn_sync_, vn_dev_->counters().missing));
    h.num_devices = static_cast<int32_t>(h.devices.size());
    pub_->publish(channels::kHealth, h, now);
}

void Daemon::publish_clock(int64_t now) {
    rig::clock_map_t m{};
    const auto c = drivers::sample_clocks();
    m.mono_ns = (c.mono_before_ns + c.mono_after_ns) / 2;
    m.realtime_ns = c.realtime_ns;
    m.offset_ns = m.realtime_ns - m.mono_ns;
    m.steps = msop_rx_ ? msop_rx_->clock_map().steps() : 0;
    const auto add = [&](const char* name, const time::PassiveSync& s) {
        if (!s.valid()) return;
        m.device.push_back(name);
        m.device_offset_ns.push_back(s.offset_ns_at(0));
        m.device_drift_ppm.push_back(s.drift_ppm());
    };
    add("rs16", rs16_sync_);
    add("mti30", mti_sync_);
    add("vn100", vn_sync_);
    m.num_devices = static_cast<int32_t>(m.device.size());
    pub_->publish(channels::kClock, m, now);
}

void Daemon::publish_calibration(int64_t now) {
    pub_->publish(channels::kCalibration, rigspec::to_message(cfg_.rig, now), now);
}

void Daemon::loop(std::atomic<bool>& stop) {
    const int64_t end_ns =
        opt_.duration_s > 0 ? start_ns_ + static_cast<int64_t>(opt_.duration_s * 1e9) : 0;
    // The devices' retry and reopen timers run at least every 5 ms while one configures; once
    // all stream, only staleness (0.2 s and up) and the 1 s health remain: 20 ms is enough.
    constexpr int64_t kTickNs = 5'000'000, kStreamingTickNs = 20'000'000;
    std::array<pollfd, 4> fds{};
    while (!stop.load(std::memory_order_relaxed)) {
        int64_t now = drivers::mono_now_ns();
        if (end_ns && now >= end_ns) break;
        if (mti_port_)
            service_serial(*mti_port_, mti_open_, now, &Daemon::mti_opened, &Daemon::mti_lost);
        if (vn_port_)
            service_serial(*vn_port_, vn_open_, now, &Daemon::vn_opened, &Daemon::vn_lost);
        nfds_t n = 0;
        const auto add = [&](int fd) -> int {
            if (fd < 0) return -1;
            fds[n] = pollfd{fd, POLLIN, 0};
            return static_cast<int>(n++);
        };
        // The serial ports are always watched (the MTi-30 -> SAAVE -> CAN path); the MSOP
        // socket only once its batch period has passed since the last read: one wake-up
        // per period instead of one per datagram (750/s), which was most of rigd's CPU.
        // The datagrams wait in the socket buffer meanwhile; their receive stamps are the
        // kernel's, so only the publish is later, not the times.
        const bool msop_due = now >= next_msop_ns_;
        const int i_mti = mti_port_ ? add(mti_port_->fd()) : -1;
        const int i_vn = vn_port_ ? add(vn_port_->fd()) : -1;
        const int i_msop = msop_rx_ && msop_due ? add(msop_rx_->fd()) : -1;
        const int i_difop = difop_rx_ ? add(difop_rx_->fd()) : -1;
        int64_t wait_ns = ready_sent_ && sensors_fresh(now) ? kStreamingTickNs : kTickNs;
        if (msop_rx_ && !msop_due) wait_ns = std::min(wait_ns, next_msop_ns_ - now);
        const timespec ts{.tv_sec = 0, .tv_nsec = static_cast<long>(wait_ns)};
        const int r = ::ppoll(fds.data(), n, &ts, nullptr);
        now = drivers::mono_now_ns();
        ++stats_.wakeups;
        if (r > 0) {
            const auto ready = [&](int i) {
                return i >= 0 && (fds[static_cast<size_t>(i)].revents != 0);
            };
            // Serial first: an MTi-30 frame does not wait behind a batch of datagrams.
            if (ready(i_mti)) read_serial(*mti_port_, true, now);
            if (ready(i_vn)) read_serial(*vn_port_, false, now);
            // A serial wake-up past half the batch period takes the MSOP batch along: its own
            // wake-up (a few ms later) is then not needed.
            if (ready(i_msop) ||
                (msop_rx_ && i_msop < 0 && now >= next_msop_ns_ - msop_batch_ns_ / 2)) {
                const size_t got = read_udp(*msop_rx_, true);
                next_msop_ns_ = now + next_msop_period_ns(got, now - last_msop_read_ns_);
                last_msop_read_ns_ = now;
            }
            if (ready(i_difop)) read_udp(*difop_rx_, false);
        }
        periodic(now);
    }
}

void Daemon::shutdown(RunStats* stats) {
    notifier_.send("STOPPING=1");
    if (log_) log_->stop();
    if (!stats) return;
    *stats = stats_;
    const auto& p = pub_->counters();
    stats->published = p.messages;
    stats->lcm_errors = p.lcm_errors;
    stats->log_dropped = p.log_dropped;
    if (log_) {
        stats->log_events = log_->counters().events;
        stats->log_state = to_string(log_->state());
        stats->log_file = log_->current_file();
    } else {
        stats->log_state = "disabled";
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    stats->cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                   static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
    stats->max_rss_kib = io::peak_rss_kib();
    stats->wall_s = static_cast<double>(drivers::mono_now_ns() - start_ns_) * 1e-9;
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

}  // namespace tumble::rigd
