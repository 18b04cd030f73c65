// SAAVE throughput on one core: the causal pipeline (detector + estimator + filter, what rigd
// runs per IMU sample), the fixed-lag smoother and the full RTS smoother (rigmap). Counters
// x_rt_100Hz / x_rt_400Hz are multiples of real time for an IMU at that rate; allocs_per_sample
// counts calls of the (replaced) global operator new inside the timed loop.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "../test/support/alloc_counter.hpp"
#include "saave/pipeline.hpp"

namespace {
using namespace tumble::saave;

const Eigen::Vector3d kLeverArm_m(-0.022, -0.085, 0.055);

PipelineParams rig_params() {
    PipelineParams p;
    p.imu.lever_arm_imu_m = {kLeverArm_m.x(), kLeverArm_m.y(), kLeverArm_m.z()};
    return p;
}

// 30 s at 100 Hz of tumbling about a slowly turning axis, |ω| oscillating 4-18 rad/s, so about
// half the samples have a clipped axis and go through the estimator.
std::vector<PipelineInput> tumble_inputs() {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> n01(0.0, 1.0);
    std::vector<PipelineInput> v;
    for (int k = 0; k < 3000; ++k) {
        const double t = 0.01 * k;
        const Eigen::Vector3d e =
            Eigen::Vector3d(std::cos(0.3 * t), 0.4 * std::sin(0.2 * t), 0.3).normalized();
        const Eigen::Vector3d w = (11.0 + 7.0 * std::sin(1.3 * t)) * e;
        const Eigen::Vector3d a = w.cross(w.cross(kLeverArm_m));
        PipelineInput in;
        in.t_s = t;
        for (std::size_t i = 0; i < 3; ++i) {
            const auto ii = static_cast<Eigen::Index>(i);
            const double g = w[ii] + 5e-3 * n01(rng);
            in.gyro_radps[i] = std::clamp(g, -10.5, 10.5);
            in.gyro_clip[i] = std::abs(g) >= 10.5;
            in.accel_mps2[i] = a[ii] + 6e-3 * n01(rng);
        }
        v.push_back(in);
    }
    return v;
}

void set_rate_counters(benchmark::State& state, double samples, std::uint64_t allocs) {
    state.SetItemsProcessed(static_cast<std::int64_t>(samples));
    state.counters["x_rt_100Hz"] = benchmark::Counter(samples / 100.0, benchmark::Counter::kIsRate);
    state.counters["x_rt_400Hz"] = benchmark::Counter(samples / 400.0, benchmark::Counter::kIsRate);
    state.counters["allocs_per_sample"] = static_cast<double>(allocs) / samples;
}

void BM_CausalPipeline(benchmark::State& state) {
    const std::vector<PipelineInput> inputs = tumble_inputs();
    PipelineParams p = rig_params();
    if (state.range(0) != 0) {
        p.estimator.options = {true, true, true, true};
        p.lower_bound_when_rejected = true;
    }
    Pipeline pipe(p);
    PipelineOutput out;
    std::size_t k = 0;
    double t_s = 0.0;
    const std::uint64_t before = tumble::test::allocations();
    for (auto _ : state) {
        PipelineInput in = inputs[k];
        in.t_s = t_s;
        pipe.step(in, out);
        benchmark::DoNotOptimize(out.omega_radps);
        k = (k + 1) % inputs.size();
        t_s += 0.01;
    }
    const std::uint64_t allocs = tumble::test::allocations() - before;
    set_rate_counters(state, static_cast<double>(state.iterations()), allocs);
    state.counters["estimated_frac"] = static_cast<double>(pipe.counters().estimates) /
                                       static_cast<double>(pipe.counters().samples);
}
BENCHMARK(BM_CausalPipeline)->Arg(0)->Arg(1)->ArgName("all_options");

// Smoother inputs as rigmap builds them: detector + estimator results mapped to measurements.
std::vector<SampleMeasurement> measurements(std::size_t n) {
    const std::vector<PipelineInput> inputs = tumble_inputs();
    const PipelineParams p = rig_params();
    const Detector det(p.imu, p.detector);
    Estimator est(p.imu, p.estimator);
    std::vector<SampleMeasurement> v;
    for (std::size_t k = 0; k < n; ++k) {
        const PipelineInput& in = inputs[k % inputs.size()];
        const Detection d = det.detect(in.gyro_radps, in.gyro_clip, in.accel_mps2, in.accel_clip);
        EstimatorInput ein{in.gyro_radps, in.accel_mps2, d.gyro_saturated, d.accel_clipped};
        v.push_back(
            make_measurement(0.01 * static_cast<double>(k), est.estimate(ein), in.gyro_radps, p));
    }
    return v;
}

void BM_FixedLag(benchmark::State& state) {
    const std::vector<SampleMeasurement> meas = measurements(3000);
    const auto lag = static_cast<std::size_t>(state.range(0));
    FixedLagSmoother fl(SmootherParams{}, lag);
    RateEstimate out;
    std::size_t k = 0;
    double t_s = 0.0;
    const std::uint64_t before = tumble::test::allocations();
    for (auto _ : state) {
        SampleMeasurement m = meas[k];
        m.t_s = t_s;
        benchmark::DoNotOptimize(fl.push(m, out));
        k = (k + 1) % meas.size();
        t_s += 0.01;
    }
    set_rate_counters(
        state, static_cast<double>(state.iterations()), tumble::test::allocations() - before);
}
BENCHMARK(BM_FixedLag)->Arg(10)->Arg(50)->ArgName("lag");

// A whole 100 s run at 100 Hz: forward pass, backward pass (vectors reserved once per run).
void BM_FullRts(benchmark::State& state) {
    const std::vector<SampleMeasurement> meas = measurements(10000);
    for (auto _ : state) {
        RtsSmoother rts(SmootherParams{});
        rts.reserve(meas.size());
        for (const SampleMeasurement& m : meas) rts.add(m);
        rts.smooth();
        benchmark::DoNotOptimize(rts.at(meas.size() / 2).omega_radps);
    }
    set_rate_counters(
        state, static_cast<double>(state.iterations()) * static_cast<double>(meas.size()), 0);
    state.counters.erase("allocs_per_sample");
}
BENCHMARK(BM_FullRts)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
