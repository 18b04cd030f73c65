// RS-16 MSOP decode to points (XYZ + time) and pcap reading, on one core. Reports points/s,
// MB/s, the ratio to the sensor's 288 k points/s (docs/protocols/rs16.md §2.3) and heap allocations
// per packet (test/support/alloc_counter.hpp counts operator new).
//   build/bench/rs16_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <array>
#include <cstdlib>
#include <new>
#include <vector>

#include "../test/support/alloc_counter.hpp"
#include "pcap/net.hpp"
#include "pcap/pcap.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"

namespace {

using namespace tumble;
using namespace tumble::rs16;

constexpr double kSensorPointsPerS = 16.0 * 18018.0;  // §2.3, single return

std::vector<std::array<uint8_t, kPacketBytes>> packets(size_t n) {
    std::vector<std::array<uint8_t, kPacketBytes>> v(n);
    for (size_t k = 0; k < n; ++k) {
        MsopBuildInput in;
        in.header_utc_ns = int64_t{1709294400} * 1000000000 + static_cast<int64_t>(k) * 1332000;
        in.start_azimuth_cdeg = static_cast<double>((k * 480) % 36000);
        for (size_t f = 0; f < 24; ++f)
            for (size_t l = 0; l < 16; ++l)
                in.range_m[f][l] =
                    1.0 + static_cast<double>((k * 7 + f * 13 + l * 31) % 1500) * 0.1;
        encode_msop(build_msop(in), v[k]);
    }
    return v;
}

void BM_MsopDecodeToPoints(benchmark::State& state) {
    const auto pkts = packets(256);
    const SensorModel model;
    MsopRaw raw;
    static MsopPoints pts;
    size_t i = 0;
    uint64_t points = 0;
    const uint64_t allocs0 = tumble::test::allocations();
    for (auto _ : state) {
        const auto& p = pkts[i++ & 255];
        if (decode_msop(p, raw) != DecodeStatus::kOk) state.SkipWithError("decode");
        convert_msop(raw, model, pts);
        points += kPointsPerPacket;
        benchmark::DoNotOptimize(pts.points[100].x_m);
    }
    const auto n = static_cast<double>(state.iterations());
    state.SetItemsProcessed(static_cast<int64_t>(points));
    state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(kPacketBytes));
    state.counters["points_per_s"] =
        benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
    state.counters["x_sensor_rate"] = benchmark::Counter(
        static_cast<double>(points) / kSensorPointsPerS, benchmark::Counter::kIsRate);
    state.counters["allocs_per_packet"] =
        static_cast<double>(tumble::test::allocations() - allocs0) / n;
}
BENCHMARK(BM_MsopDecodeToPoints);

void BM_PcapReadUdp(benchmark::State& state) {
    const auto pkts = packets(1000);
    pcap::Writer w(pcap::TimeResolution::kNano);
    for (size_t k = 0; k < pkts.size(); ++k)
        w.append_udp(static_cast<int64_t>(k) * 1332000, pcap::UdpFrameSpec{}, pkts[k]);
    const std::vector<uint8_t>& file = w.bytes();
    uint64_t records = 0;
    const uint64_t allocs0 = tumble::test::allocations();
    for (auto _ : state) {
        pcap::Reader r;
        if (!r.open(file)) state.SkipWithError("open");
        pcap::Packet p;
        pcap::UdpDatagram d;
        while (r.next(p) == pcap::ReadStatus::kOk) {
            if (pcap::parse_udp(p.link_type, p.data, d) == pcap::NetStatus::kOk) ++records;
            benchmark::DoNotOptimize(d.payload.data());
        }
    }
    state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(file.size()));
    state.SetItemsProcessed(static_cast<int64_t>(records));
    state.counters["allocs_per_packet"] =
        static_cast<double>(tumble::test::allocations() - allocs0) /
        static_cast<double>(records ? records : 1);
}
BENCHMARK(BM_PcapReadUdp);

}  // namespace

BENCHMARK_MAIN();
