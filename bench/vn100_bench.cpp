// VN-100 framer + decoder throughput (docs/protocols/vn100.md §2.3): the real SD-card log looped,
// and a stream of the rig's own packet, against the need of a 400 Hz VN-100. Allocations per frame
// are counted with a replaced operator new (the real-time path must make none).
//
//   build/bench/vn100_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <new>
#include <string>
#include <vector>

#include "../test/support/alloc_counter.hpp"
#include "vn100/vn_binary.hpp"
#include "vn100/vn_framer.hpp"

namespace {

using namespace tumble::vn100;

// The rig's packet: Common TimeStartup + AngularRate + Accel, IMU SensSat: 42 bytes.
Selection rig_selection() {
    Selection s;
    s.add(kCommon, common::kTimeStartup | common::kAngularRate | common::kAccel);
    s.add(kImu, imu::kSensSat);
    return s;
}
constexpr double kRigRateHz = 400.0;

std::vector<uint8_t> field_log() {
    std::ifstream f(std::string(TUMBLE_TEST_DATA) + "/imu/vn100-field-log/F00294",
                    std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<uint8_t> rig_stream(size_t packets) {
    std::vector<uint8_t> out;
    Packet p;
    p.sel = rig_selection();
    uint8_t buf[64];
    for (size_t i = 0; i < packets; ++i) {
        p.common.time_startup_ns = 2'500'000ull * i;
        p.common.angular_rate_radps[0] = 0.001f * static_cast<float>(i);
        p.common.accel_mps2[2] = -9.81f;
        p.imu.sens_sat = static_cast<uint16_t>(i % 7 == 0 ? 0x0100 : 0);
        const size_t n = encode_packet(p, buf);
        out.insert(out.end(), buf, buf + n);
    }
    return out;
}

// Frames and decodes `data` in serial-sized reads; returns binary packets decoded.
uint64_t run_once(Framer& f, const std::vector<uint8_t>& data, size_t read_bytes, float& sink) {
    uint64_t packets = 0;
    const auto on = [&](const Frame& fr) {
        if (fr.kind != FrameKind::kBinary) return;
        Packet p;
        if (decode_packet(fr.bytes, p) != DecodeStatus::kOk) return;
        const ImuSample s = to_sample(p);
        sink += s.angular_rate_radps[0] + p.imu.temp_degc;
        ++packets;
    };
    for (size_t at = 0; at < data.size(); at += read_bytes) {
        const size_t n = std::min(read_bytes, data.size() - at);
        tumble::feed_all(f, std::span<const uint8_t>(data).subspan(at, n), on);
    }
    return packets;
}

// wall_s: wall-clock time of the timed loop (the machine is shared, so CPU time is the
// benchmark's own figure and wall time the honest one for a real-time budget).
void report(benchmark::State& state,
            uint64_t bytes,
            uint64_t packets,
            uint64_t frames,
            uint64_t allocs,
            double wall_s) {
    state.SetBytesProcessed(static_cast<int64_t>(bytes));
    state.counters["packets_per_s"] =
        benchmark::Counter(static_cast<double>(packets), benchmark::Counter::kIsRate);
    // Real-time factor (wall clock) against a 400 Hz stream of the rig's 42-byte packet.
    const double rig_bps = static_cast<double>(packet_size(rig_selection())) * kRigRateHz;
    state.counters["rt_factor_bytes_400Hz"] = static_cast<double>(bytes) / wall_s / rig_bps;
    state.counters["rt_factor_packets_400Hz"] = static_cast<double>(packets) / wall_s / kRigRateHz;
    state.counters["allocs_per_frame"] =
        frames ? static_cast<double>(allocs) / static_cast<double>(frames) : 0.0;
}

// Frames `data` over and over in reads of `read_bytes` and reports the figures.
void bench_stream(benchmark::State& state, const std::vector<uint8_t>& data, size_t read_bytes) {
    Framer f;
    float sink = 0;
    uint64_t bytes = 0, packets = 0;
    const uint64_t allocs0 = tumble::test::allocations();
    const auto t0 = std::chrono::steady_clock::now();
    for (auto _ : state) {
        packets += run_once(f, data, read_bytes, sink);
        bytes += data.size();
    }
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const uint64_t allocs = tumble::test::allocations() - allocs0;
    benchmark::DoNotOptimize(sink);
    report(state, bytes, packets, f.counters().frames, allocs, wall_s);
}

void BM_Vn100FieldLog(benchmark::State& state) {
    bench_stream(state, field_log(), static_cast<size_t>(state.range(0)));
}
BENCHMARK(BM_Vn100FieldLog)->Arg(64)->Arg(4096);

void BM_Vn100RigStream(benchmark::State& state) {
    bench_stream(state, rig_stream(4000), 64);  // 10 s at 400 Hz
}
BENCHMARK(BM_Vn100RigStream);

}  // namespace

BENCHMARK_MAIN();
