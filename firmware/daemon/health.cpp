#include "daemon/health.hpp"

#include "drivers/mono_clock.hpp"

namespace tumble::rigd {

namespace {

template <typename T>
int64_t count(T n) {
    return static_cast<int64_t>(n);
}

// What every channel says the same way: its name, its device's state and the sync filter's
// mapping of the device clock (docs/design.md "One clock").
template <typename Channel>
rig::device_health_t channel_health(const Channel& ch) {
    rig::device_health_t d{};
    d.name = ch.name();
    d.state = static_cast<int8_t>(ch.device().state());
    d.state_name = devices::to_string(ch.device().state());
    const time::PassiveSync& sync = ch.sync();
    d.clock_offset_ns = sync.valid() ? sync.offset_ns_at(0) : 0.0;
    d.clock_drift_ppm = sync.drift_ppm();
    return d;
}

// Both IMU device classes expose the same counters (docs/rigd.md "Health").
template <typename Kind>
rig::device_health_t imu_health(const ImuChannel<Kind>& ch) {
    const auto& dev = ch.device();
    const auto& c = dev.counters();
    const auto& f = dev.framer_counters();
    rig::device_health_t d = channel_health(ch);
    d.frames = count(f.frames);
    d.checksum_errors = count(f.checksum_errors + f.length_errors);
    d.resync_bytes = count(f.resync_bytes);
    // The published field keeps its name `gaps` (common/lcm/device_health_t.lcm): samples
    // missing by the device's counter or time.
    d.gaps = count(c.missing);
    d.drops = count(c.decode_errors + f.overflow_bytes);
    d.duplicates = count(c.duplicates);
    d.reorders = count(c.reorders);
    d.reconnects = count(c.reconnects);
    d.last_frame_ns = dev.last_sample_ns();
    return d;
}

// Datagrams the receivers filtered out: lost to rigd, not to the lidar.
uint64_t filtered(const drivers::UdpCounters& u) {
    return u.wrong_size + u.foreign_source + u.truncated;
}

}  // namespace

rig::device_health_t device_health(const LidarChannel& ch) {
    const auto& dev = ch.device();
    const auto& c = dev.counters();
    rig::device_health_t d = channel_health(ch);
    d.frames = count(c.msop + c.difop);
    d.checksum_errors = count(c.bad_msop + c.bad_difop);
    d.gaps = count(c.missing);  // as for the IMUs: packets missing by the header time
    d.drops = count(filtered(ch.msop_counters()) + filtered(ch.difop_counters()));
    d.duplicates = count(c.duplicates);
    d.reorders = count(c.reorders);
    d.last_frame_ns = dev.last_msop_ns();
    return d;
}

rig::device_health_t device_health(const Mti30Channel& ch) { return imu_health(ch); }
rig::device_health_t device_health(const Vn100Channel& ch) { return imu_health(ch); }

rig::health_t build_health(int64_t now_ns, const HealthSources& src) {
    rig::health_t h{};
    h.mono_ns = now_ns;
    h.realtime_ns = drivers::sample_clocks().realtime_ns;
    h.clock_steps = src.rs16 ? src.rs16->clock_steps() : 0;
    h.logging = src.log && src.log->state() == LogState::kOk;
    h.log_state = src.log ? to_string(src.log->state()) : "disabled";
    if (src.rs16) h.devices.push_back(device_health(*src.rs16));
    if (src.mti30) h.devices.push_back(device_health(*src.mti30));
    if (src.vn100) h.devices.push_back(device_health(*src.vn100));
    h.num_devices = static_cast<int32_t>(h.devices.size());
    return h;
}

}  // namespace tumble::rigd
