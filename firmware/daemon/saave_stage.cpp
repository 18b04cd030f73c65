#include "daemon/saave_stage.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "can/saave_frames.hpp"
#include "daemon/copy_axes.hpp"
#include "drivers/mono_clock.hpp"
#include "lcm/channels.hpp"

namespace tumble::rigd {

SaaveStage::SaaveStage(const saave::PipelineParams& params,
                       Publisher& pub,
                       drivers::CanSocket* can,
                       const devices::Mti30Device& mti)
    : pipeline_(params), pub_(pub), can_(can), mti_(mti) {}

bool SaaveStage::before_publish(const devices::Mti30Sample& s, int64_t t_ns) {
    return s.sample.has_rate_of_turn && s.sample.has_acceleration && run(s, t_ns);
}

void SaaveStage::after_publish(int64_t recv_ns) {
    pub_.publish(channels::kSaaveMti30, msg_, recv_ns);
    ++published_;
    latency_.add(drivers::mono_now_ns() - recv_ns);
    // After the rate: the lever arm is for the people and programs that check the
    // calibration, the rate for the controller (CAN and SAAVE_MTI30 go first).
    if (lever_arm_pending_) {
        lever_arm_pending_ = false;
        fill_lever_arm();
        pub_.publish(channels::kSaaveLeverArm, lever_arm_msg_, recv_ns);
        ++lever_arm_published_;
    }
}

void SaaveStage::fill_lever_arm() {
    const saave::LeverArmFilter& f = pipeline_.lever_arm_filter();
    const saave::LeverArmState st = f.state();
    const saave::LeverArmCounters& c = f.counters();
    const Eigen::Vector3d prior = pipeline_.prior_lever_arm_m();
    const double prior_sigma = pipeline_.params().imu.lever_arm_sigma_m;
    const Eigen::Vector3d disc = saave::lever_arm_discrepancy_sigmas(prior, prior_sigma, st);
    rig::lever_arm_t& m = lever_arm_msg_;
    // The filter's time is the block's last sample's t_s = t_ns × 1e-9 (saave/pipeline.hpp):
    // rounding gives that t_ns back exactly below 2^22 s (48 days) of uptime, within a few ns
    // beyond.
    m.t_ns = std::llround(st.t_s * 1e9);
    m.source = rig::lever_arm_t::SOURCE_CAUSAL;
    for (int i = 0; i < 3; ++i) {
        m.lever_arm_m[i] = st.lever_arm_m[i];
        m.bias_mps2[i] = st.bias_mps2[i];
        m.prior_lever_arm_m[i] = prior[i];
        m.discrepancy_sigmas[i] = disc[i];
        for (int j = 0; j < 3; ++j) {
            m.lever_arm_cov_m2[3 * i + j] = st.lever_arm_cov_m2(i, j);
            m.bias_cov_m2ps4[3 * i + j] = st.bias_cov_m2ps4(i, j);
        }
    }
    m.prior_sigma_m = prior_sigma;
    m.blocks_fused = static_cast<int64_t>(c.blocks_fused);
    m.samples_fused = static_cast<int64_t>(c.samples_fused);
    // Indexed by saave::LeverArmReject; an index the filter does not have stays 0.
    constexpr size_t kSlots = sizeof(m.rejected) / sizeof(m.rejected[0]);
    static_assert(saave::kLeverArmRejectCount <= kSlots,
                  "lever_arm_t.rejected needs a slot per saave::LeverArmReject");
    for (size_t i = 0; i < kSlots; ++i)
        m.rejected[i] = i < c.rejected.size() ? static_cast<int64_t>(c.rejected[i]) : 0;
}

bool SaaveStage::run(const devices::Mti30Sample& s, int64_t t_ns) {
    saave::PipelineInput in;
    in.t_s = static_cast<double>(t_ns) * 1e-9;
    in.gyro_radps = s.sample.rate_of_turn_radps;
    in.accel_mps2 = s.sample.acceleration_mps2;
    in.gyro_clip = s.sample.gyro_clip;
    in.accel_clip = s.sample.accel_clip;
    saave::PipelineOutput out;
    if (pipeline_.step(in, out) != saave::PipelineStatus::kOk) return false;
    rig::saave_state_t& m = msg_;
    m.t_ns = t_ns;
    m.recv_ns = s.recv_ns;
    m.packet_counter = s.sample.packet_counter;
    copy_axes(m.omega_radps, out.omega_radps);
    copy_axes(m.cov_rad2ps2, out.cov_rad2ps2);
    copy_axes(m.raw_estimate_radps, out.raw_radps);
    copy_axes(m.saturated, out.saturated);
    copy_axes(m.source, out.source);
    m.reject_reason = static_cast<int8_t>(out.reason);
    lever_arm_pending_ = out.lever_arm_updated;
    send_can(out, s.sample.packet_counter, t_ns);
    if (can_) can_latency_.add(drivers::mono_now_ns() - s.recv_ns);
    return true;
}

void SaaveStage::send_can(const saave::PipelineOutput& out, uint16_t packet_counter, int64_t t_ns) {
    if (!can_) return;
    const uint8_t counter = can_counter_++ & 0x0F;
    can::SaaveStatus st;
    st.counter = counter;
    st.healthy = mti_.state() == devices::Mti30State::kStreaming;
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
    can_frames_ += can_->send_all(frames);
}

}  // namespace tumble::rigd
