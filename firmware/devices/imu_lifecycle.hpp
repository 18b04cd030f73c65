// The life of an IMU device (devices/mti30, devices/vn100) around its own configuration
// dialogue: open at the initial rate, loss of the port, configuration steps with bounded
// retries (StepTimer), back-off that alternates the line rate before starting over, streaming
// and its staleness, and the release of a partial frame once the line has gone quiet. The
// protocol stays in the device, which derives from ImuLifecycle<Device, ...> (CRTP) and gives
//   static constexpr State kFirstStep              the first configuration step
//   static bool is_command_state(State)            a step that sends a command and awaits it
//   static bool is_waiting_state(State)            back-off-like: wait, then start over
//   std::span<const uint8_t> command(State)        the command of a step (empty: none sent)
//   void handle_frame(const Frame&, int64_t recv_ns, int64_t now_ns)
//   void count_sequence(const Decoded&)            gaps, duplicates, reorders of a sample
//   void forget_sequence()                         drop the sample-order reference
// State has kClosed, kStreaming and kBackoff; Params and Counters carry the fields used below.
#pragma once

#include <cstdint>
#include <span>

#include "devices/imu_io.hpp"
#include "devices/step_timer.hpp"
#include "util/framer_counters.hpp"

namespace tumble::devices {

template <typename Device,
          typename State,
          typename Params,
          typename Counters,
          typename Sample,
          typename Framer>
class ImuLifecycle {
  public:
    using Frame = typename Framer::frame_type;
    using Io = ImuIo<Sample, Frame>;

    // The port is open at initial_baud_bps: configure.
    void on_open(int64_t now_ns) {
        framer_.reset();
        set_line_baud(p_.initial_baud_bps);
        restart_configuration(now_ns);
    }
    // The port went away.
    void on_lost(int64_t now_ns) {
        framer_.reset();
        enter(State::kClosed, now_ns);
    }
    void on_bytes(std::span<const uint8_t> bytes, int64_t recv_ns, int64_t now_ns) {
        last_bytes_ns_ = now_ns;
        last_recv_ns_ = recv_ns;
        tumble::feed_all(
            framer_, bytes, [&](const Frame& f) { device().handle_frame(f, recv_ns, now_ns); });
    }
    // Timeouts, retries, staleness.
    void tick(int64_t now_ns) {
        release_partial(now_ns);
        if (Device::is_command_state(state_)) {
            if (timer_.expired(now_ns)) retry_step(now_ns);
        } else if (Device::is_waiting_state(state_)) {
            if (timer_.expired(now_ns)) start_over(now_ns);
        } else if (state_ == State::kStreaming && now_ns - last_sample_ns_ > p_.stale_ns) {
            ++counters_.stale;
            restart_configuration(now_ns);
        }
    }

    State state() const { return state_; }
    const Counters& counters() const { return counters_; }
    // Over the device's whole life: a reconnect resets the framer, not the history.
    const FramerCounters& framer_counters() const { return framer_.counters(); }
    uint32_t line_baud_bps() const { return line_baud_; }
    int64_t last_sample_ns() const { return last_sample_ns_; }

  protected:
    ImuLifecycle(const Params& p, Io& io)
        : p_(p), io_(io), timer_(p.retry), line_baud_(p.initial_baud_bps) {}

    void enter(State s, int64_t now_ns) {
        state_ = s;
        if (Device::is_command_state(s)) {
            timer_.start(now_ns);
            send_for_state();
        } else if (s == State::kStreaming) {
            timer_.configured();
            ++counters_.configured;
            last_sample_ns_ = now_ns;
        } else if (Device::is_waiting_state(s)) {
            timer_.back_off(now_ns);
        }
    }
    // Every new start of the configuration dialogue; after the first streaming, a reconnect.
    void restart_configuration(int64_t now_ns) {
        device().forget_sequence();
        if (counters_.configured > 0) ++counters_.reconnects;
        enter(Device::kFirstStep, now_ns);
    }
    // The reply did not come, or the device refused: the step is sent again while tries are
    // left, else the whole configuration backs off.
    void retry_step(int64_t now_ns) {
        if (!Device::is_command_state(state_)) return;
        if (timer_.retry(now_ns))
            send_for_state();
        else
            step_failed(now_ns);
    }
    void step_failed(int64_t now_ns) {
        ++counters_.config_failures;
        enter(State::kBackoff, now_ns);
    }
    // Writes a command now; a failed write is counted, the step's timer retries it.
    void write(std::span<const uint8_t> bytes) {
        if (!io_.write(bytes)) ++counters_.write_failures;
    }
    void set_line_baud(uint32_t bps) {
        line_baud_ = bps;
        io_.set_baud(bps);
    }
    // A decoded sample to the owner once the device has checked its place in the sequence;
    // while streaming it also proves the data is alive.
    void publish(const typename Sample::decoded_type& decoded,
                 std::span<const uint8_t> frame,
                 int64_t recv_ns) {
        Sample s;
        s.sample = decoded;
        s.frame = frame;
        s.recv_ns = recv_ns;
        ++counters_.samples;
        device().count_sequence(s.sample);
        if (state_ == State::kStreaming) last_sample_ns_ = recv_ns;
        io_.on_sample(s);
    }

    Params p_;
    Io& io_;
    State state_ = State::kClosed;
    Counters counters_;

  private:
    Device& device() { return static_cast<Device&>(*this); }

    void send_for_state() {
        ++counters_.config_attempts;
        const std::span<const uint8_t> bytes = device().command(state_);
        if (!bytes.empty()) write(bytes);
    }
    // A device that reset to its factory rate answers at initial_baud_bps, one that kept a
    // switched rate at baud_bps: alternate between them on each new start.
    void start_over(int64_t now_ns) {
        if (p_.baud_bps != p_.initial_baud_bps)
            set_line_baud(line_baud_ == p_.baud_bps ? p_.initial_baud_bps : p_.baud_bps);
        restart_configuration(now_ns);
    }
    // A false start in the last bytes of a burst would hold the valid frames behind it until
    // the device sends again: after a quiet partial_frame_timeout_ns it is given up.
    void release_partial(int64_t now_ns) {
        if (framer_.pending_bytes() == 0 || now_ns - last_bytes_ns_ < p_.partial_frame_timeout_ns)
            return;
        ++counters_.partial_timeouts;
        tumble::finish_all(
            framer_, [&](const Frame& f) { device().handle_frame(f, last_recv_ns_, now_ns); });
    }

    Framer framer_;
    StepTimer timer_;
    uint32_t line_baud_;
    int64_t last_sample_ns_ = 0;
    int64_t last_bytes_ns_ = 0;  // when on_bytes last ran
    int64_t last_recv_ns_ = 0;   // its chunk's receive stamp
};

}  // namespace tumble::devices
