// SAAVE throughput on one core: the causal pipeline (detector + estimator + filter, what rigd
// runs per IMU sample), the same on a 400 Hz free-flight tumble with the lever-arm filter on
// (auto) and off (fixed), the fixed-lag smoother and the full RTS smoother (rigmap). Counters
// x_rt_100Hz / x_rt_400Hz are multiples of real time for an IMU at that rate; allocs_per_sample
// counts calls of the (replaced) global operator new inside the timed loop. After the table:
// the lever-arm filter's cost, auto against fixed per sample, of this run.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "../test/support/alloc_counter.hpp"
#include "../test/support/torque_free.hpp"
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

// Steps `pipe` over `inputs` (cycled, with the time running on at dt_s) for the benchmark's
// iterations; returns the heap allocations made meanwhile.
std::uint64_t step_through(benchmark::State& state,
                           Pipeline& pipe,
                           const std::vector<PipelineInput>& inputs,
                           double dt_s) {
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
        t_s += dt_s;
    }
    return tumble::test::allocations() - before;
}

void BM_CausalPipeline(benchmark::State& state) {
    const std::vector<PipelineInput> inputs = tumble_inputs();
    PipelineParams p = rig_params();
    if (state.range(0) != 0) {
        p.estimator.options = {true, true, true, true};
        p.lower_bound_when_rejected = true;
    }
    Pipeline pipe(p);
    const std::uint64_t allocs = step_through(state, pipe, inputs, 0.01);
    set_rate_counters(state, static_cast<double>(state.iterations()), allocs);
    state.counters["estimated_frac"] = static_cast<double>(pipe.counters().estimates) /
                                       static_cast<double>(pipe.counters().samples);
}
BENCHMARK(BM_CausalPipeline)->Arg(0)->Arg(1)->ArgName("all_options");

constexpr double kTumbleRate_hz = 400.0;

// 30 s at 400 Hz of a torque-free asymmetric rigid body (inertia diag(0.05, 0.07, 0.09) kg m²,
// ω0 = (7, 3.5, 10.5) rad/s; test/support/torque_free.hpp, RK4 at 4 kHz): it turns about its
// major axis with ω wobbling on all three, |ω| 11-13 rad/s, so about a quarter of the samples
// clip z at 10.5 rad/s (the estimator's path) and the rest go into the lever-arm filter's
// blocks. ã = ω̇×t + ω×(ω×t) with MTi-30 noise at 400 Hz: free flight.
std::vector<PipelineInput> free_tumble_inputs_400hz() {
    const double sa =
        std::sqrt(discrete_variance_from_density(kMti30AccelDensity_mps2_sqrthz, kTumbleRate_hz));
    const double sg =
        std::sqrt(discrete_variance_from_density(kMti30GyroDensity_radps_sqrthz, kTumbleRate_hz));
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01(0.0, 1.0);
    std::vector<PipelineInput> v;
    const auto n = static_cast<std::size_t>(30 * kTumbleRate_hz);
    for (const tumble::test::RigidBodyRate& r : tumble::test::torque_free_rates(
             {7.0, 3.5, 10.5}, {0.05, 0.07, 0.09}, n, kTumbleRate_hz, 10)) {
        const Eigen::Vector3d& w = r.omega_radps;
        const Eigen::Vector3d a =
            r.omega_dot_radps2.cross(kLeverArm_m) + w.cross(w.cross(kLeverArm_m));
        PipelineInput in;
        in.t_s = r.t_s;
        for (std::size_t i = 0; i < 3; ++i) {
            const auto ii = static_cast<Eigen::Index>(i);
            const double g = w[ii] + sg * n01(rng);
            in.gyro_radps[i] = std::clamp(g, -10.5, 10.5);
            in.gyro_clip[i] = std::abs(g) >= 10.5;
            in.accel_mps2[i] = a[ii] + sa * n01(rng);
        }
        v.push_back(in);
    }
    return v;
}

// rigd's pipeline on the 400 Hz tumble, its noise parameters at 400 Hz; lever_arm 1: the
// filter on (LeverArmMode::kAuto, the default), 0: off (kFixed).
void BM_Tumble400Hz(benchmark::State& state) {
    const std::vector<PipelineInput> inputs = free_tumble_inputs_400hz();
    PipelineParams p = rig_params();
    p.lever_arm_mode = state.range(0) != 0 ? LeverArmMode::kAuto : LeverArmMode::kFixed;
    const double sa =
        std::sqrt(discrete_variance_from_density(kMti30AccelDensity_mps2_sqrthz, kTumbleRate_hz));
    const double sg =
        std::sqrt(discrete_variance_from_density(kMti30GyroDensity_radps_sqrthz, kTumbleRate_hz));
    p.smoother.gyro_var_rad2ps2 = sg * sg;
    p.estimator.accel_sigma_mps2 = p.lever_arm.accel_sigma_mps2 = sa;
    p.estimator.gyro_sigma_radps = p.lever_arm.gyro_sigma_radps = sg;
    Pipeline pipe(p);
    const std::uint64_t allocs = step_through(state, pipe, inputs, 1.0 / kTumbleRate_hz);
    const auto n = static_cast<double>(state.iterations());
    set_rate_counters(state, n, allocs);
    state.counters["estimated_frac"] = static_cast<double>(pipe.counters().estimates) / n;
    // Samples in the blocks the lever-arm filter fused, per sample stepped.
    state.counters["lever_arm_fused_frac"] =
        static_cast<double>(pipe.lever_arm_filter().counters().samples_fused) / n;
}
BENCHMARK(BM_Tumble400Hz)->Arg(0)->Arg(1)->ArgName("lever_arm");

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

// The console table, then the lever-arm filter's cost from this same run: CPU time per sample
// of BM_Tumble400Hz with the filter on over off (summed over repetitions, when there are
// several: --benchmark_repetitions with --benchmark_enable_random_interleaving interleaves the
// two on a loaded machine).
class LeverArmCostReporter : public benchmark::ConsoleReporter {
  public:
    // A display reporter of one's own does not get --benchmark_color: colour on a terminal only.
    LeverArmCostReporter()
        : ConsoleReporter(::isatty(STDOUT_FILENO) != 0 ? OO_ColorTabular : OO_Tabular) {}
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
            Sum& s = sums_[r.benchmark_name()];
            s.cpu_s += r.cpu_accumulated_time;
            s.iterations += static_cast<double>(r.iterations);
        }
    }
    void Finalize() override {
        ConsoleReporter::Finalize();
        const auto on = sums_.find("BM_Tumble400Hz/lever_arm:1");
        const auto off = sums_.find("BM_Tumble400Hz/lever_arm:0");
        if (on == sums_.end() || off == sums_.end()) return;
        const double ns_on = on->second.ns_per_sample(), ns_off = off->second.ns_per_sample();
        const auto line = [](const char* what, double ns) {
            std::printf("  %s: %.0f ns/sample, %.2f M samples/s, %.0fx real time at %.0f Hz\n",
                        what,
                        ns,
                        1e3 / ns,
                        1e9 / ns / kTumbleRate_hz,
                        kTumbleRate_hz);
        };
        std::printf("\nlever-arm filter on a %.0f Hz tumble (same run, CPU time):\n",
                    kTumbleRate_hz);
        line("auto (filter on) ", ns_on);
        line("fixed (filter off)", ns_off);
        std::printf("  ratio auto/fixed: %.2f\n", ns_on / ns_off);
    }

  private:
    struct Sum {
        double cpu_s = 0.0, iterations = 0.0;
        double ns_per_sample() const { return iterations > 0.0 ? 1e9 * cpu_s / iterations : 0.0; }
    };
    std::map<std::string, Sum> sums_;
};

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    LeverArmCostReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
