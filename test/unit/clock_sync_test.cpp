// common/time: CLOCK_REALTIME -> MONOTONIC conversion with step detection, the passive
// synchronisation filter (Olson, IROS 2010) on synthetic clocks of known drift, offset and
// latency jitter, and the device-counter unwrapper (Xsens SampleTimeFine, docs/protocols/xbus.md
// §1.4).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "time/passive_sync.hpp"
#include "time/realtime_mono.hpp"

namespace {

using tumble::time::ClockSample;
using tumble::time::ConvertSource;
using tumble::time::PassiveSync;
using tumble::time::PassiveSyncParams;
using tumble::time::RealtimeMonoMap;
using tumble::time::SyncUpdate;
using tumble::time::Unwrapper;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kS = 1'000'000'000;

ClockSample sample_at(int64_t mono_ns, int64_t offset_ns) {
    return {mono_ns, mono_ns + 1000 + offset_ns, mono_ns + 2000};
}

TEST(RealtimeMono, TracksOffsetAndCountsOnlySteps) {
    RealtimeMonoMap map;
    const int64_t off0 = 1'700'000'000 * kS;
    int64_t off = off0;
    for (int i = 0; i < 100; ++i) {
        // 100 ppm slew (NTP slews at most 500 ppm): 0.1 ms per second, never a step.
        off += 100'000;
        ASSERT_TRUE(map.update(sample_at(i * kS, off)));
    }
    EXPECT_EQ(map.steps(), 0);
    EXPECT_EQ(map.offset_ns(), off);  // bracket middle: exact for these synthetic samples
    off += 3 * kS;                    // the time daemon's boot step
    map.update(sample_at(100 * kS, off));
    EXPECT_EQ(map.steps(), 1);
    EXPECT_EQ(map.last_step_ns(), 3 * kS + 0);
    off -= 5 * kMs;  // a backward step beyond the 2 ms threshold
    map.update(sample_at(101 * kS, off));
    EXPECT_EQ(map.steps(), 2);
}

TEST(RealtimeMono, RejectsWideBracketAndBackwardMono) {
    RealtimeMonoMap map;
    EXPECT_TRUE(map.update(sample_at(10 * kS, 5 * kS)));
    EXPECT_FALSE(map.update({11 * kS, 16 * kS, 11 * kS + 2 * kMs}));  // preempted: 2 ms bracket
    EXPECT_FALSE(map.update(sample_at(9 * kS, 5 * kS)));              // mono went back
    EXPECT_EQ(map.rejected_samples(), 2);
    EXPECT_EQ(map.offset_ns(), 5 * kS + 0);
}

TEST(RealtimeMono, ConvertsAcrossStepsInBothDirections) {
    const int64_t off0 = 1000 * kS;
    const int64_t pkt_mono = 10 * kS;
    const int64_t pkt_rt = pkt_mono + off0;  // stamped before the step
    for (const int64_t step : {-2 * kS, +2 * kS}) {
        RealtimeMonoMap map;
        map.update(sample_at(9 * kS, off0));
        map.update(sample_at(pkt_mono + 2 * kMs, off0 + step));  // the step came in between
        ASSERT_EQ(map.steps(), 1);
        const auto r = map.to_mono(pkt_rt, pkt_mono - 10 * kMs, pkt_mono + 3 * kMs);
        EXPECT_EQ(r.source, ConvertSource::kPreviousOffset) << step;
        // 1 us: sample_at puts the realtime read 1 us before the bracket middle.
        EXPECT_NEAR(static_cast<double>(r.mono_ns), static_cast<double>(pkt_mono), 1000.0);
        // A packet stamped after the step converts with the current offset.
        const auto r2 = map.to_mono(pkt_mono + 1 * kMs + off0 + step, pkt_mono, pkt_mono + 3 * kMs);
        EXPECT_EQ(r2.source, ConvertSource::kCurrentOffset);
    }
    RealtimeMonoMap empty;
    const auto r = empty.to_mono(pkt_rt, 0, pkt_mono);
    EXPECT_EQ(r.source, ConvertSource::kFallback);
    EXPECT_EQ(r.mono_ns, pkt_mono);
    EXPECT_EQ(empty.fallbacks(), 1);
}

TEST(Unwrapper, XsensSampleTimeFineWrapsOnce) {
    constexpr uint64_t kModulus = 864'000'000;  // ticks of 100 us: one day
    Unwrapper u(kModulus);
    int64_t last = u.unwrap(kModulus - 250);
    for (uint64_t k = 1; k < 1000; ++k) {
        const int64_t v = u.unwrap((kModulus - 250 + 100 * k) % kModulus);
        EXPECT_EQ(v - last, 100);
        last = v;
    }
    EXPECT_EQ(u.wraps(), 1);
    // A device reset (counter back to near 0, far less than half the modulus) is no wrap.
    const int64_t after_reset = u.unwrap(100);
    EXPECT_LT(after_reset, last);
    EXPECT_EQ(u.wraps(), 1);
}

// A device whose clock runs at (1 + drift) against mono, reporting every 10 ms, received with
// a constant floor plus random jitter.
struct SyntheticDevice {
    double drift = 0.0;
    int64_t offset_ns = 0;  // mono = device * (1 + drift) + offset
    int64_t floor_ns = 0;
    bool exponential = true;  // exponential jitter of the mean, or uniform [0, 2 mean]
    double jitter_mean_ns = 2e6;
    std::mt19937_64 rng{12345};

    int64_t true_mono(int64_t device_ns) const {
        return static_cast<int64_t>(std::llround(static_cast<double>(device_ns) * (1.0 + drift))) +
               offset_ns;
    }
    int64_t recv(int64_t device_ns) {
        double j = 0.0;
        if (exponential) {
            j = std::exponential_distribution<double>(1.0 / jitter_mean_ns)(rng);
        } else {
            j = std::uniform_real_distribution<double>(0.0, 2.0 * jitter_mean_ns)(rng);
        }
        return true_mono(device_ns) + floor_ns + std::llround(j);
    }
};

struct ErrorStats {
    double max_abs_ns = 0.0;
    double std_ns = 0.0;
    double jitter_std_ns = 0.0;
};

// Runs the filter over `seconds` of 100 Hz samples; error statistics after `settle_s`.
ErrorStats run(
    SyntheticDevice& dev, PassiveSync& sync, int64_t device0_ns, double seconds, double settle_s) {
    std::vector<double> err;
    std::vector<double> jit;
    const auto n = static_cast<int64_t>(seconds * 100.0);
    for (int64_t k = 0; k < n; ++k) {
        const int64_t d = device0_ns + k * 10 * kMs;
        const int64_t r = dev.recv(d);
        sync.add(d, r);
        if (static_cast<double>(k) / 100.0 >= settle_s) {
            err.push_back(static_cast<double>(sync.to_mono(d) - dev.true_mono(d)));
            jit.push_back(static_cast<double>(r - dev.true_mono(d) - dev.floor_ns));
        }
    }
    auto stdev = [](const std::vector<double>& v) {
        double m = 0.0;
        for (double x : v) m += x;
        m /= static_cast<double>(v.size());
        double s = 0.0;
        for (double x : v) s += (x - m) * (x - m);
        return std::sqrt(s / static_cast<double>(v.size()));
    };
    ErrorStats st;
    for (double e : err) st.max_abs_ns = std::max(st.max_abs_ns, std::abs(e));
    st.std_ns = stdev(err);
    st.jitter_std_ns = stdev(jit);
    return st;
}

TEST(PassiveSync, ExactWithoutJitter) {
    SyntheticDevice dev;
    dev.drift = 30e-6;
    dev.offset_ns = 123 * kS;
    dev.jitter_mean_ns = 1e-9;  // no jitter at all
    PassiveSyncParams p;
    PassiveSync sync(p);
    const ErrorStats st = run(dev, sync, 5 * kS, 30.0, 3.0);
    // 2 ns: rounding of the synthetic clock and of the filter's doubles.
    EXPECT_LT(st.max_abs_ns, 2.0);
    EXPECT_NEAR(sync.drift_ppm(), 30.0, 0.01);
}

class DriftJitter : public ::testing::TestWithParam<std::tuple<double, bool>> {};

TEST_P(DriftJitter, ConvergesAndRemovesJitter) {
    SyntheticDevice dev;
    dev.drift = std::get<0>(GetParam()) * 1e-6;
    dev.exponential = std::get<1>(GetParam());
    dev.offset_ns = -42 * kS + 777'777;
    dev.floor_ns = 1'332'000;  // the RS-16's documented floor, as an example
    PassiveSyncParams p;
    p.latency_floor_ns = dev.floor_ns;
    PassiveSync sync(p);
    const ErrorStats st = run(dev, sync, 1000 * kS, 120.0, 20.0);
    // Bound: each 1 s segment holds 100 samples, so its minimum lies ~mean/100 = 20 us above
    // the floor (exponential; uniform: 2*mean/100 = 40 us); the line under 16 minima and its
    // extrapolation over one segment stay within a few of those: 100 us (measured 13-36 us).
    EXPECT_LT(st.max_abs_ns, 100e3) << "drift " << dev.drift * 1e6;
    // The jitter (std 2 ms exponential, 1.15 ms uniform) is gone: error std below 3 % of it.
    EXPECT_LT(st.std_ns, 0.03 * st.jitter_std_ns);
    // Drift from a 16 s baseline of minima good to ~40 us: better than 5 ppm.
    EXPECT_NEAR(sync.drift_ppm(), dev.drift * 1e6, 5.0);
    EXPECT_EQ(sync.resets(), 0);
    RecordProperty("max_abs_error_us", std::to_string(st.max_abs_ns / 1e3));
    RecordProperty("error_std_us", std::to_string(st.std_ns / 1e3));
}

INSTANTIATE_TEST_SUITE_P(Clocks,
                         DriftJitter,
                         ::testing::Combine(::testing::Values(-50.0, 0.0, 50.0),
                                            ::testing::Bool()));

TEST(PassiveSync, HandlesXsensWrap) {
    // SampleTimeFine counts 100 us ticks and wraps at 864 000 000 (one day); start 60 s
    // before the wrap and run 120 s through it.
    constexpr uint64_t kModulus = 864'000'000;
    Unwrapper unwrap(kModulus);
    SyntheticDevice dev;
    dev.drift = 20e-6;
    dev.offset_ns = 7 * kS;
    PassiveSyncParams p;
    PassiveSync sync(p);
    const uint64_t start_ticks = kModulus - 600'000;
    double max_err = 0.0;
    for (uint64_t k = 0; k < 12'000; ++k) {
        const uint64_t raw = (start_ticks + 100 * k) % kModulus;  // 10 ms = 100 ticks
        const int64_t device_ns = unwrap.unwrap(raw) * 100'000;
        sync.add(device_ns, dev.recv(device_ns));
        if (k > 2000) {
            max_err = std::max(
                max_err,
                std::abs(static_cast<double>(sync.to_mono(device_ns) - dev.true_mono(device_ns))));
        }
    }
    EXPECT_EQ(unwrap.wraps(), 1);
    EXPECT_EQ(sync.resets(), 0);
    EXPECT_LT(max_err, 150e3);  // the same bound as without a wrap
}

TEST(PassiveSync, ReinitialisesOnDeviceReset) {
    SyntheticDevice dev;
    dev.drift = -40e-6;
    dev.offset_ns = 100 * kS;
    PassiveSync sync;
    run(dev, sync, 50 * kS, 30.0, 30.0);
    EXPECT_EQ(sync.resets(), 0);
    // The device restarts: its clock is back near 0 while mono goes on. The new mapping has a
    // new offset (mono of device 0 is now 130 s later).
    SyntheticDevice after = dev;
    after.offset_ns = dev.true_mono(50 * kS + 30 * kS);
    // The first sample on the new clock is a suspect; two more that agree make it a step.
    EXPECT_EQ(sync.add(0, after.recv(0)), SyncUpdate::kSuspect);
    EXPECT_EQ(sync.add(10 * kMs, after.recv(10 * kMs)), SyncUpdate::kSuspect);
    EXPECT_EQ(sync.resets(), 0);
    EXPECT_EQ(sync.add(20 * kMs, after.recv(20 * kMs)), SyncUpdate::kReset);
    EXPECT_EQ(sync.resets(), 1);
    EXPECT_EQ(sync.outliers(), 0);
    const ErrorStats st = run(after, sync, 30 * kMs, 60.0, 20.0);
    EXPECT_EQ(sync.resets(), 1);
    EXPECT_LT(st.max_abs_ns, 150e3);
}

TEST(PassiveSync, ForwardJumpBeyondAnyLatencyResets) {
    SyntheticDevice dev;
    PassiveSync sync;
    run(dev, sync, 0, 10.0, 10.0);
    // Device clock leaps 10 s ahead while mono advances 10 ms: o drops by ~10 s; confirmed by
    // the two samples after it, a step.
    EXPECT_EQ(sync.add(20 * kS, dev.true_mono(10 * kS)), SyncUpdate::kSuspect);
    EXPECT_EQ(sync.add(20 * kS + 10 * kMs, dev.true_mono(10 * kS + 10 * kMs)),
              SyncUpdate::kSuspect);
    EXPECT_EQ(sync.add(20 * kS + 20 * kMs, dev.true_mono(10 * kS + 20 * kMs)), SyncUpdate::kReset);
    // A receive 2 s late (beyond reset_above_ns = 1 s) is no latency either.
    PassiveSync sync2;
    run(dev, sync2, 0, 10.0, 10.0);
    EXPECT_EQ(sync2.add(10 * kS, dev.true_mono(10 * kS) + 2 * kS), SyncUpdate::kSuspect);
}

TEST(PassiveSync, SpikesCostTheirSampleAndDoNotMoveTheEnvelope) {
    // One device time 40 681 s ahead (a damaged frame), one receive stamp 3 ms early (below the
    // envelope by more than any latency gain), each followed by the stream as it was: counted
    // as outliers, no reset, and the mapping of the samples after them is the undisturbed one.
    SyntheticDevice dev;
    dev.drift = 30e-6;
    SyntheticDevice twin = dev;  // the same jitter for the undisturbed filter
    PassiveSync sync, clean;
    run(dev, sync, 0, 30.0, 30.0);
    run(twin, clean, 0, 30.0, 30.0);
    const int64_t t1 = 30 * kS + 10 * kMs;
    EXPECT_EQ(sync.add(t1 + 40'681 * kS, dev.recv(t1)), SyncUpdate::kSuspect);
    const int64_t t2 = t1 + 10 * kMs;
    EXPECT_EQ(sync.add(t2, dev.true_mono(t2) - 3 * kMs), SyncUpdate::kSuspect);
    EXPECT_EQ(sync.outliers(), 1);  // the first spike, proved by the second not agreeing
    for (int64_t k = 3; k < 300; ++k) {
        const int64_t t = t1 + k * 10 * kMs;
        const int64_t r = dev.recv(t);
        ASSERT_EQ(sync.add(t, r), SyncUpdate::kOk) << k;
        clean.add(t, r);
        EXPECT_EQ(sync.to_mono(t), clean.to_mono(t)) << k;
    }
    EXPECT_EQ(sync.outliers(), 2);
    EXPECT_EQ(sync.resets(), 0);
}

}  // namespace

namespace {

TEST(PassiveSync, LatencyFloorFallingIsFollowedNotReset) {
    // The first 20 s on a loaded machine: every receipt 3 ms later than the floor allows. Then
    // the load goes: the envelope must come down to the true floor, without a reset.
    SyntheticDevice dev;
    dev.drift = -20e-6;
    PassiveSync sync;
    for (int64_t k = 0; k < 2000; ++k) sync.add(k * 10 * kMs, dev.recv(k * 10 * kMs) + 3 * kMs);
    const ErrorStats st = run(dev, sync, 20 * kS, 40.0, 20.0);
    EXPECT_EQ(sync.resets(), 0);
    EXPECT_LT(st.max_abs_ns, 150e3);  // the bound of a filter that never saw the load
}

}  // namespace
