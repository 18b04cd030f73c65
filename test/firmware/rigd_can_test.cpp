// rigd's SocketCAN output over a socketpair (RunOptions::can_fd): the SAAVE frames decode
// per docs/can.dbc (common/can, whose tables test/unit/can_frames_test.cpp checks against the
// DBC) and track the SAAVE output on LCM sample for sample: the same rolling counter, packet
// counter and flags, rates equal within the DBC's scale. The time from the IMU frame's
// arrival (saave_state_t.recv_ns) to the CAN frame's arrival at the reader is measured and
// printed, with the part spent inside rigd, under normal scheduling and at the deployed
// SCHED_FIFO priority; only a loose bound is asserted (a shared test machine is no
// real-time system).
#include <linux/can.h>
#include <sys/socket.h>

#include "can/saave_frames.hpp"
#include "daemon/latency_histogram.hpp"
#include "drivers/can_socket.hpp"
#include "lcm/channels.hpp"
#include "rig/saave_state_t.hpp"
#include "rigd_fakes.hpp"

namespace {

using namespace rigd_test;

struct CanRecord {
    can::Frame frame;
    int64_t mono_ns;
};

// One run: the MTi-30 fake streams 3 s into rigd (CAN on a socketpair). fifo > 0: rigd's
// thread at SCHED_FIFO fifo (the deployed unit's policy) and the reader at fifo + 1 (it
// stands in for the CAN controller, which is hardware and is not descheduled).
void check_can_path(int fifo) {
    int sv[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv), 0);
    TestRig tr;
    LcmTap tap(tr.lcm_url);
    ImuFake mti(tr.mti_link, {.kind = ImuKind::kXsens});
    rigd::RunOptions opt;
    opt.can_fd = sv[0];  // rigd owns it from here
    DaemonThread d;
    d.start(tr.config(false, true, false), opt, fifo);
    if (fifo > 0 && !d.realtime()) {
        d.stop();
        ::close(sv[1]);
        GTEST_SKIP() << "SCHED_FIFO not permitted here (needs root or RLIMIT_RTPRIO)";
    }

    std::vector<CanRecord> rx;
    std::atomic<bool> run{true};
    std::thread reader([&] {
        if (fifo > 0) {
            sched_param sp{};
            sp.sched_priority = fifo + 1;
            pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
        }
        while (run.load()) {
            pollfd p{sv[1], POLLIN, 0};
            if (::poll(&p, 1, 20) <= 0) continue;
            can_frame cf{};
            if (::read(sv[1], &cf, sizeof cf) != static_cast<ssize_t>(sizeof cf)) continue;
            const int64_t t = now_ns();
            can::Frame f;
            if (drivers::from_can_frame(cf, &f)) rx.push_back({f, t});
        }
    });
    RigFake fake({.rs16 = false}, nullptr, &mti, nullptr);
    fake.start();
    sleep_ns(3 * kSec);  // 300 samples through 0.5 Hz swings into saturation
    fake.stop();
    sleep_ns(100 * kMs);
    d.stop();
    sleep_ns(100 * kMs);
    run.store(false);
    reader.join();
    ::close(sv[1]);
    tap.stop();

    const auto lcm = tap.decoded<rig::saave_state_t>(channels::kSaaveMti30);
    ASSERT_GT(lcm.size(), 200u);
    ASSERT_EQ(rx.size(), 3 * lcm.size()) << "Status, Rate and Sigma per SAAVE sample";
    EXPECT_EQ(d.stats().can_frames, rx.size());
    rigd::LatencyHistogram lat;
    int saturated_samples = 0;
    for (size_t i = 0; i < lcm.size(); ++i) {
        const auto& s = lcm[i];
        can::SaaveStatus st;
        can::SaaveRate rate;
        can::SaaveSigma sig;
        ASSERT_EQ(can::decode(rx[3 * i].frame, &st), can::DecodeStatus::kOk) << i;
        ASSERT_EQ(can::decode(rx[3 * i + 1].frame, &rate), can::DecodeStatus::kOk) << i;
        ASSERT_EQ(can::decode(rx[3 * i + 2].frame, &sig), can::DecodeStatus::kOk) << i;
        const uint8_t counter = static_cast<uint8_t>(i & 0x0F);
        EXPECT_EQ(st.counter, counter);
        EXPECT_EQ(rate.counter, counter);
        EXPECT_EQ(sig.counter, counter);
        EXPECT_EQ(st.packet_counter, static_cast<uint16_t>(s.packet_counter)) << i;
        EXPECT_EQ(st.reject_reason, static_cast<uint8_t>(s.reject_reason)) << i;
        EXPECT_TRUE(st.healthy) << i;
        for (size_t k = 0; k < 3; ++k) {
            EXPECT_EQ(st.saturated[k], s.saturated[k]) << i;
            EXPECT_EQ(static_cast<int>(st.source[k]), s.source[k]) << i;
            // Rounded to the nearest 0.002 rad/s step (DBC Omega scale): half a step.
            EXPECT_NEAR(rate.omega_radps[k], s.omega_radps[k], 0.001 + 1e-9) << i << " axis " << k;
            // Sigma: 0.0001 rad/s steps, saturating at 6.5535.
            EXPECT_NEAR(sig.sigma_radps[k],
                        std::min(std::sqrt(s.cov_rad2ps2[k * 4]), 6.5535),
                        0.00005 + 1e-9);
        }
        saturated_samples += s.saturated[2];
        lat.add(rx[3 * i + 2].mono_ns - s.recv_ns);
    }
    EXPECT_GT(saturated_samples, 10) << "the fake's swings reach the saturation point";
    std::printf(
        "%s: frame arrival -> last CAN frame of the sample at the reader: p50 %.0f us, "
        "p99 %.0f us, max %.0f us (%llu samples)\n",
        fifo > 0 ? "SCHED_FIFO" : "normal scheduling",
        us(lat.quantile_ns(0.5)),
        us(lat.quantile_ns(0.99)),
        us(lat.max_ns()),
        static_cast<unsigned long long>(lat.count()));
    // The part inside rigd (read returned -> third frame written): the rest is the socket
    // and the reader thread's wake-up, i.e. this machine's scheduler.
    const auto& in = d.stats().can_latency;
    std::printf(
        "  of which in rigd (frame read -> 3 frames written): p50 %.0f us, p99 %.0f us, "
        "max %.0f us\n",
        us(in.quantile_ns(0.5)),
        us(in.quantile_ns(0.99)),
        us(in.max_ns()));
    EXPECT_EQ(in.count(), lcm.size());
    // Loose: 50 ms catches a CAN path that waits for something (a poll period, the log).
    EXPECT_LT(lat.quantile_ns(0.99), 50 * kMs);
}

TEST(RigdCan, SaaveFramesTrackLcmAndLeaveQuickly) { check_can_path(0); }

// As deployed (rigd.service: CPUSchedulingPolicy=fifo, priority 50): the p99 here is what
// rigd itself costs, without the shared machine's other processes in front of it.
TEST(RigdCan, SaaveFramesAtTheDeployedRealtimePriority) { check_can_path(50); }

}  // namespace
