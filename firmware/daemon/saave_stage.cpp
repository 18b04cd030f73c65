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
