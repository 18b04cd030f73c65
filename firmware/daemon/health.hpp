// rigd's health message (docs/rigd.md "Health", docs/lcm.md "health_t"), built from the
// sensor channels: one device_health_t per enabled device, in the order rs16, mti30, vn100.
#pragma once

#include <cstdint>

#include "daemon/imu_channel.hpp"
#include "daemon/lidar_channel.hpp"
#include "daemon/log_writer.hpp"
#include "rig/health_t.hpp"

namespace tumble::rigd {

// What health is built from; a null channel is a disabled device, a null log no logging.
struct HealthSources {
    const LidarChannel* rs16 = nullptr;
    const Mti30Channel* mti30 = nullptr;
    const Vn100Channel* vn100 = nullptr;
    const LogWriter* log = nullptr;
};

rig::health_t build_health(int64_t now_ns, const HealthSources& src);

rig::device_health_t device_health(const LidarChannel& c);
rig::device_health_t device_health(const Mti30Channel& c);
rig::device_health_t device_health(const Vn100Channel& c);

}  // namespace tumble::rigd
