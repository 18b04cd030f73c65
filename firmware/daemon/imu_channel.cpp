#include "daemon/imu_channel.hpp"

#include "daemon/copy_axes.hpp"
#include "daemon/seconds.hpp"
#include "drivers/mono_clock.hpp"

namespace tumble::rigd {

namespace {

using drivers::IoStatus;

// Serial: a 54-byte MTi-30 frame takes 4.7 ms on the wire at 115200 baud (10 bits a byte);
// the sample instant precedes the frame's last byte by at least that.
int64_t serial_floor_ns(size_t frame_bytes, uint32_t baud) {
    return static_cast<int64_t>(static_cast<double>(frame_bytes) * 10.0 / baud * 1e9);
}
// Xsens SampleTimeFine: 10 kHz ticks, wraps after one day (docs/protocols/xbus.md §1.4).
constexpr uint64_t kStfModulus = 864'000'000;
constexpr int64_t kStfTickNs = 100'000;
// A command not written within this long counts as failed to the device.
constexpr int64_t kWriteTimeoutNs = 50'000'000;

devices::RetryParams retry_params(const ImuDeviceConfig& c) {
    return devices::RetryParams{.tries_per_step = c.config_retries,
                                .retry_period_ns = seconds_to_ns(c.retry_period_s),
                                .backoff_initial_ns = seconds_to_ns(c.retry_period_s) * 2,
                                .backoff_max_ns = seconds_to_ns(c.backoff_max_s)};
}

drivers::SerialConfig serial_config(const ImuDeviceConfig& c) {
    drivers::SerialConfig sc;
    sc.path = c.device;
    sc.baud_bps = static_cast<uint32_t>(c.initial_baud);
    sc.reopen_max_ns = seconds_to_ns(c.reopen_max_s);
    return sc;
}

}  // namespace

Mti30Kind::Mti30Kind() : stf_unwrap(kStfModulus) {}

devices::Mti30Params Mti30Kind::params(const ImuDeviceConfig& c) {
    return devices::Mti30Params{.rate_hz = c.rate_hz,
                                .baud_bps = static_cast<uint32_t>(c.baud),
                                .initial_baud_bps = static_cast<uint32_t>(c.initial_baud),
                                .stale_ns = seconds_to_ns(c.stale_after_s),
                                .retry = retry_params(c),
                                .require_mti10_id = c.require_mti10_id};
}

std::optional<int64_t> Mti30Kind::device_time_ns(const xbus::ImuSample& x) {
    if (!x.has_sample_time_fine) return std::nullopt;
    return stf_unwrap.unwrap(x.sample_time_fine) * kStfTickNs;
}

void Mti30Kind::fill(rig::imu_sample_t& m, const xbus::ImuSample& x) {
    m.device = rig::imu_sample_t::DEVICE_MTI30;
    m.packet_counter = x.has_packet_counter ? x.packet_counter : -1;
    copy_axes(m.gyro_radps, x.rate_of_turn_radps);
    copy_axes(m.accel_mps2, x.acceleration_mps2);
    copy_axes(m.gyro_clip, x.gyro_clip);
    copy_axes(m.accel_clip, x.accel_clip);
    m.status = static_cast<int32_t>(x.status_word);
}

devices::Vn100Params Vn100Kind::params(const ImuDeviceConfig& c) {
    return devices::Vn100Params{.rate_hz = c.rate_hz,
                                .baud_bps = static_cast<uint32_t>(c.baud),
                                .initial_baud_bps = static_cast<uint32_t>(c.initial_baud),
                                .stale_ns = seconds_to_ns(c.stale_after_s),
                                .retry = retry_params(c)};
}

std::optional<int64_t> Vn100Kind::device_time_ns(const vn100::ImuSample& x) const {
    if (!x.has_time_startup) return std::nullopt;
    return static_cast<int64_t>(x.time_startup_ns);
}

void Vn100Kind::fill(rig::imu_sample_t& m, const vn100::ImuSample& x) {
    m.device = rig::imu_sample_t::DEVICE_VN100;
    // The VN-100 sends no counter: the low 16 bits of rigd's sequence (docs/lcm.md).
    m.packet_counter = static_cast<int32_t>(m.seq & 0xFFFF);
    copy_axes(m.gyro_radps, x.angular_rate_radps);
    copy_axes(m.accel_mps2, x.accel_mps2);
    copy_axes(m.gyro_clip, x.gyro_sat);
    copy_axes(m.accel_clip, x.accel_sat);
    m.status = x.sens_sat;
}

template <typename Kind>
ImuChannel<Kind>::ImuChannel(const ImuDeviceConfig& cfg, Publisher& pub)
    : port_(serial_config(cfg)),
      dev_(Kind::params(cfg), *this),
      sync_(time::PassiveSyncParams{}),
      pub_(pub),
      configured_baud_bps_(static_cast<uint32_t>(cfg.baud)),
      half_period_ns_(static_cast<int64_t>(0.5e9 / cfg.rate_hz)),
      sync_device_clock_(cfg.sync_device_clock) {
    msg_.raw.reserve(1024);
}

template <typename Kind>
void ImuChannel<Kind>::replay(std::span<const uint8_t> bytes, int64_t recv_ns) {
    if (!replaying_) {
        replaying_ = true;
        dev_.on_open(recv_ns);
    }
    dev_.on_bytes(bytes, recv_ns, recv_ns);
}

template <typename Kind>
void ImuChannel<Kind>::service(int64_t now_ns) {
    if (port_.is_open()) return;
    port_lost(now_ns);
    if (port_.service(now_ns) == IoStatus::kOk) {
        open_ = true;
        dev_.on_open(now_ns);
    }
}

template <typename Kind>
void ImuChannel<Kind>::port_lost(int64_t now_ns) {
    if (!open_) return;
    open_ = false;
    dev_.on_lost(now_ns);
}

template <typename Kind>
void ImuChannel<Kind>::read(int64_t now_ns) {
    for (int i = 0; i < 8; ++i) {
        const auto r = port_.read(buf_);
        // The stamp of a chunk is the moment its read returned (docs/design.md "One clock").
        const int64_t recv_ns = drivers::mono_now_ns();
        if (r.status == IoStatus::kOk && r.bytes > 0) {
            dev_.on_bytes(std::span<const uint8_t>(buf_.data(), r.bytes), recv_ns, now_ns);
            if (r.bytes < buf_.size()) return;
            continue;
        }
        if (r.status == IoStatus::kLost || r.status == IoStatus::kClosed) port_lost(now_ns);
        return;
    }
}

template <typename Kind>
void ImuChannel<Kind>::tick(int64_t now_ns, bool verbose) {
    dev_.tick(now_ns);
    state_note_.note(name(), devices::to_string(dev_.state()), verbose);
}

template <typename Kind>
bool ImuChannel<Kind>::write(std::span<const uint8_t> bytes) {
    if (!port_.is_open()) return false;
    return port_.write_until(bytes, drivers::mono_now_ns() + kWriteTimeoutNs).status ==
           IoStatus::kOk;
}

template <typename Kind>
bool ImuChannel<Kind>::set_baud(uint32_t bps) {
    return port_.is_open() && port_.set_baud(bps) == IoStatus::kOk;
}

template <typename Kind>
void ImuChannel<Kind>::on_sample(const Sample& s) {
    build_message(s);
    // A tap (SAAVE and its CAN frames) runs before this sample's LCM publish and log submit:
    // CAN is the controller's path (1 ms from the frame's arrival); the bus and the log can
    // wait.
    const bool tapped = tap_ && tap_->before_publish(s, msg_.t_ns);
    pub_.publish(Kind::kLcmChannel, msg_, s.recv_ns);
    ++frames_;
    latency_.add(drivers::mono_now_ns() - s.recv_ns);
    if (tapped) tap_->after_publish(s.recv_ns);
}

template <typename Kind>
void ImuChannel<Kind>::build_message(const Sample& s) {
    rig::imu_sample_t& m = msg_;
    // The parts of the sample -> receipt delay rigd can know (docs/rigd.md "Times"): the frame's
    // bytes on the wire, and half the output period, since the device time marks the middle
    // of the period the output averages (docs/rigsim.md "IMUs"). The device's processing and
    // the USB adapter's delay are not known here and stay in t_ns.
    const int64_t floor_ns =
        serial_floor_ns(s.frame.size(), replaying_ ? configured_baud_bps_ : port_.baud_bps()) +
        half_period_ns_;
    m.recv_ns = s.recv_ns;
    m.device_time_ns = 0;
    m.t_ns = s.recv_ns - floor_ns;
    if (const auto device_ns = kind_.device_time_ns(s.sample)) {
        m.device_time_ns = *device_ns;
        // A suspect device time (time/passive_sync.hpp) keeps the receive-based instant.
        const bool suspect = sync_.add(m.device_time_ns, s.recv_ns) == time::SyncUpdate::kSuspect;
        if (sync_device_clock_ && sync_.valid() && !suspect)
            m.t_ns = sync_.to_mono(m.device_time_ns) - floor_ns;
    }
    m.seq = seq_++;
    Kind::fill(m, s.sample);
    m.raw_len = static_cast<int32_t>(s.frame.size());
    m.raw.assign(s.frame.begin(), s.frame.end());
}

template class ImuChannel<Mti30Kind>;
template class ImuChannel<Vn100Kind>;

}  // namespace tumble::rigd
