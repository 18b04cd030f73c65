// One IMU as rigd runs it (docs/rigd.md): its serial port, its device state machine, the sync
// filter of its clock, the imu_sample_t being built and its counts, together. Both IMUs run
// this one code path; what differs between them (device class, parameters, how a sample
// fills the message) is the Kind (Mti30Kind, Vn100Kind).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "daemon/config.hpp"
#include "daemon/latency_histogram.hpp"
#include "daemon/publisher.hpp"
#include "daemon/state_note.hpp"
#include "devices/mti30/mti30_device.hpp"
#include "devices/vn100/vn100_device.hpp"
#include "drivers/serial_port.hpp"
#include "lcm/channels.hpp"
#include "rig/imu_sample_t.hpp"
#include "time/passive_sync.hpp"

namespace tumble::rigd {

// A stage that sees each sample of one IMU around its publish (SAAVE on the MTi-30).
template <typename Sample>
class SampleTap {
  public:
    virtual ~SampleTap() = default;
    // Runs before the sample's LCM publish and log submit; true: after_publish follows it.
    virtual bool before_publish(const Sample& s, int64_t t_ns) = 0;
    virtual void after_publish(int64_t recv_ns) = 0;
};

// The classes an IMU's device code is made of (docs/protocols/*.md: one state machine each).
template <typename DeviceT, typename IoT, typename SampleT>
struct ImuKindTypes {
    using Device = DeviceT;
    using Io = IoT;
    using Sample = SampleT;
};

// The MTi-30 over Xbus (docs/protocols/xbus.md).
struct Mti30Kind : ImuKindTypes<devices::Mti30Device, devices::Mti30Io, devices::Mti30Sample> {
    static constexpr const char* kName = "mti30";
    static constexpr const char* kLcmChannel = channels::kImuMti30;

    Mti30Kind();
    static devices::Mti30Params params(const ImuDeviceConfig& c);
    // SampleTimeFine unwrapped to ns (it wraps daily); none when the frame lacks it.
    std::optional<int64_t> device_time_ns(const xbus::ImuSample& x);
    static void fill(rig::imu_sample_t& m, const xbus::ImuSample& x);

    time::Unwrapper stf_unwrap;
};

// The VN-100 binary output (docs/protocols/vn100.md).
struct Vn100Kind : ImuKindTypes<devices::Vn100Device, devices::Vn100Io, devices::Vn100Sample> {
    static constexpr const char* kName = "vn100";
    static constexpr const char* kLcmChannel = channels::kImuVn100;

    static devices::Vn100Params params(const ImuDeviceConfig& c);
    // TimeStartup; none when the packet lacks it.
    std::optional<int64_t> device_time_ns(const vn100::ImuSample& x) const;
    static void fill(rig::imu_sample_t& m, const vn100::ImuSample& x);
};

template <typename Kind>
class ImuChannel final : public Kind::Io {
  public:
    using Device = typename Kind::Device;
    using Sample = typename Kind::Sample;

    ImuChannel(const ImuDeviceConfig& cfg, Publisher& pub);
    ImuChannel(const ImuChannel&) = delete;
    ImuChannel& operator=(const ImuChannel&) = delete;

    const char* name() const { return Kind::kName; }
    void set_tap(SampleTap<Sample>* tap) { tap_ = tap; }
    int fd() const { return port_.fd(); }

    // (Re)opens a closed port and tells the device what happened to it.
    void service(int64_t now_ns);
    // Feeds the device what the port has, a bounded number of reads.
    void read(int64_t now_ns);
    // The device's timers; a state change goes to stderr when verbose.
    void tick(int64_t now_ns, bool verbose);
    // The replay (daemon/replay.hpp): one captured chunk as if the port had read it, stamped
    // with the capture's receive time. The port stays closed: the device's commands go
    // nowhere (counted as write failures) and the line runs at the configured baud.
    void replay(std::span<const uint8_t> bytes, int64_t recv_ns);
    bool streaming() const { return dev_.state() == decltype(dev_.state())::kStreaming; }

    const Device& device() const { return dev_; }
    const time::PassiveSync& sync() const { return sync_; }
    uint64_t frames() const { return frames_; }
    const LatencyHistogram& latency() const { return latency_; }

    // Kind::Io
    bool write(std::span<const uint8_t> bytes) override;
    bool set_baud(uint32_t bps) override;
    void on_sample(const Sample& s) override;

  private:
    void port_lost(int64_t now_ns);
    void build_message(const Sample& s);

    Kind kind_;
    drivers::SerialPort port_;
    Device dev_;
    time::PassiveSync sync_;
    Publisher& pub_;
    SampleTap<Sample>* tap_ = nullptr;
    // Reused for every frame: its vector keeps its capacity (no allocation per frame once
    // it has grown to the largest).
    rig::imu_sample_t msg_{};
    int64_t seq_ = 0;
    bool open_ = false;
    bool replaying_ = false;
    uint32_t configured_baud_bps_;
    int64_t half_period_ns_;  // half the output period [ns]
    bool sync_device_clock_;
    StateNote state_note_;
    std::array<uint8_t, 4096> buf_{};
    uint64_t frames_ = 0;
    LatencyHistogram latency_;  // receipt to publish
};

using Mti30Channel = ImuChannel<Mti30Kind>;
using Vn100Channel = ImuChannel<Vn100Kind>;

extern template class ImuChannel<Mti30Kind>;
extern template class ImuChannel<Vn100Kind>;

}  // namespace tumble::rigd
