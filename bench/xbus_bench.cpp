// Xbus framer + MTData2 decoder throughput on the real MTi-G-710 capture, looped, and
// allocations per frame (operator new is counted). Figures are compared with what the rig
// needs: a 400 Hz MTi-30 stream of 54-byte frames (docs/design.md "Rates").
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <new>
#include <string>
#include <vector>

#include "../test/support/alloc_counter.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace {

using namespace tumble::xbus;

constexpr double kMti30FrameBytes = 54.0;
constexpr double kMti30RateHz = 400.0;

std::vector<uint8_t> load_capture() {
    std::ifstream f(std::string(TUMBLE_TEST_DATA) + "/imu/xsens-mtig710-float32/output.bin",
                    std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// chunk_bytes = 0: the whole capture per feed; otherwise reads of that size, as a serial
// port delivers them.
void BM_XbusFramerDecoder(benchmark::State& state) {
    const std::vector<uint8_t> cap = load_capture();
    if (cap.empty()) {
        state.SkipWithError("capture not found");
        return;
    }
    const size_t chunk = state.range(0) ? static_cast<size_t>(state.range(0)) : cap.size();
    Framer framer;
    FrameView v;
    MtData2 m;
    uint64_t frames = 0, bytes = 0;
    double sink = 0;
    const uint64_t allocs_before = tumble::test::allocations();
    if (allocs_before == 0) {  // loading the capture allocated: the counter must have seen it
        state.SkipWithError("allocation counter not wired");
        return;
    }
    for (auto _ : state) {
        for (size_t i = 0; i < cap.size(); i += chunk) {
            framer.feed(std::span(cap).subspan(i, std::min(chunk, cap.size() - i)));
            while (framer.next(v)) {
                if (v.mid == mid::kMtData2 && decode_mtdata2(v.payload, m) == Mtdata2Status::kOk) {
                    const ImuSample s = to_imu_sample(m);
                    sink += s.rate_of_turn_radps[0];
                }
                ++frames;
            }
        }
        bytes += cap.size();
    }
    benchmark::DoNotOptimize(sink);
    const uint64_t allocs = tumble::test::allocations() - allocs_before;
    state.SetBytesProcessed(static_cast<int64_t>(bytes));
    state.counters["frames_per_s"] =
        benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
    // How many 400 Hz MTi-30 streams one core could lex and decode (bytes/s over 21.6 kB/s).
    state.counters["x_mti30_400hz"] =
        benchmark::Counter(static_cast<double>(bytes) / (kMti30FrameBytes * kMti30RateHz),
                           benchmark::Counter::kIsRate);
    state.counters["allocs_per_frame"] =
        frames ? static_cast<double>(allocs) / static_cast<double>(frames) : 0.0;
    if (framer.counters().checksum_errors || framer.counters().resync_bytes)
        state.SkipWithError("capture did not lex cleanly");
}
BENCHMARK(BM_XbusFramerDecoder)->Arg(0)->Arg(64)->Arg(7);

// The rig's own 54-byte frame (PC, STF, StatusWord, RoT, Acc in float32), encoded here.
void BM_XbusMti30Frame(benchmark::State& state) {
    MtData2 m;
    m.set(Field::kPacketCounter);
    m.set(Field::kSampleTimeFine);
    m.set(Field::kStatusWord);
    m.set(Field::kRateOfTurn);
    m.set(Field::kAcceleration);
    m.r(Field::kRateOfTurn).v = {0.1, -0.2, 10.4};
    m.r(Field::kAcceleration).v = {0.3, 9.8, -1.0};
    std::array<uint8_t, 128> payload{};
    const size_t n = encode_mtdata2(m, payload);
    std::vector<uint8_t> stream;
    for (int k = 0; k < 256; ++k) {
        std::array<uint8_t, 160> f{};
        const size_t len = encode_frame(mid::kMtData2, std::span(payload.data(), n), f);
        stream.insert(stream.end(), f.begin(), f.begin() + static_cast<long>(len));
    }
    if (stream.size() != 256 * 54) {
        state.SkipWithError("not a 54-byte frame");
        return;
    }
    Framer framer;
    FrameView v;
    MtData2 d;
    uint64_t frames = 0;
    double sink = 0;
    const uint64_t allocs_before = tumble::test::allocations();
    for (auto _ : state) {
        for (size_t i = 0; i < stream.size(); i += 64) {
            framer.feed(std::span(stream).subspan(i, std::min<size_t>(64, stream.size() - i)));
            while (framer.next(v)) {
                (void)decode_mtdata2(v.payload, d);
                sink += to_imu_sample(d).acceleration_mps2[1];
                ++frames;
            }
        }
    }
    benchmark::DoNotOptimize(sink);
    const uint64_t allocs = tumble::test::allocations() - allocs_before;
    state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                            static_cast<int64_t>(stream.size()));
    state.counters["frames_per_s"] =
        benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
    state.counters["x_mti30_400hz"] =
        benchmark::Counter(static_cast<double>(frames) / kMti30RateHz, benchmark::Counter::kIsRate);
    state.counters["allocs_per_frame"] =
        frames ? static_cast<double>(allocs) / static_cast<double>(frames) : 0.0;
}
BENCHMARK(BM_XbusMti30Frame);

}  // namespace

BENCHMARK_MAIN();
