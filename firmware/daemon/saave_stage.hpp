// SAAVE on the MTi-30 stream (docs/rigd.md "How it works", docs/design.md "SAAVE"): each sample
// with rate and acceleration goes through the pipeline; its result goes out on SocketCAN first
// (docs/can.md), before the sample's own publish, then on SAAVE_MTI30; a sample at which the
// lever-arm filter fused a block is followed by the filter's state on SAAVE_LEVER_ARM.
#pragma once

#include <cstdint>

#include "daemon/imu_channel.hpp"
#include "daemon/latency_histogram.hpp"
#include "daemon/publisher.hpp"
#include "devices/mti30/mti30_device.hpp"
#include "drivers/can_socket.hpp"
#include "rig/lever_arm_t.hpp"
#include "rig/saave_state_t.hpp"
#include "saave/pipeline.hpp"

namespace tumble::rigd {

class SaaveStage final : public SampleTap<devices::Mti30Sample> {
  public:
    // `can` may be null (CAN output off); `mti` says whether the stream is healthy.
    SaaveStage(const saave::PipelineParams& params,
               Publisher& pub,
               drivers::CanSocket* can,
               const devices::Mti30Device& mti);

    bool before_publish(const devices::Mti30Sample& s, int64_t t_ns) override;
    void after_publish(int64_t recv_ns) override;

    uint64_t published() const { return published_; }
    uint64_t can_frames() const { return can_frames_; }
    uint64_t lever_arm_published() const { return lever_arm_published_; }
    const LatencyHistogram& latency() const { return latency_; }
    const LatencyHistogram& can_latency() const { return can_latency_; }

  private:
    bool run(const devices::Mti30Sample& s, int64_t t_ns);
    void send_can(const saave::PipelineOutput& out, uint16_t packet_counter, int64_t t_ns);
    void fill_lever_arm();

    saave::Pipeline pipeline_;
    Publisher& pub_;
    drivers::CanSocket* can_;
    const devices::Mti30Device& mti_;
    // Reused for every sample (no allocation per sample).
    rig::saave_state_t msg_{};
    rig::lever_arm_t lever_arm_msg_{};
    // This sample's step fused a lever-arm block: its state goes out after SAAVE_MTI30.
    bool lever_arm_pending_ = false;
    uint8_t can_counter_ = 0;
    uint64_t published_ = 0, can_frames_ = 0, lever_arm_published_ = 0;
    LatencyHistogram latency_;      // MTi-30 frame receipt to SAAVE_MTI30 publish
    LatencyHistogram can_latency_;  // MTi-30 frame receipt to its 3 frames written
};

}  // namespace tumble::rigd
