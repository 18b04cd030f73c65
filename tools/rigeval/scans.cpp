// rigeval_scans: the RS-16 scans of an LCM log as point clouds with per-point times, for
// feeding another odometry (KISS-ICP) the same scans rigmap sees (docs/slam-evaluation.md
// "KISS-ICP"). Scans are cut and timed by rigmap's own ScanAssembler (docs/protocols/rs16.md §2.2,
// the firing schedule of §2), so both methods get identical points and stamps.
//
//   rigeval_scans LOG OUT.bin
// OUT.bin: "RGSCANS1", then per scan: uint64 index, uint64 point count n, n × float64
// (x, y, z [m] in the lidar frame, t [s] CLOCK_MONOTONIC); little-endian. Exit status
// (util/exit_codes.hpp): 0 done, 1 OUT.bin not writable, 2 usage, or a log that cannot be read
// or holds no scan.
#include <cstdio>
#include <string>
#include <vector>

#include "cli.hpp"
#include "io/lcm_log.hpp"
#include "lcm/channels.hpp"
#include "lcm/decode.hpp"
#include "lcm/schema.hpp"
#include "pipeline/scan_assembler.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rs16/difop.hpp"

namespace {

using namespace tumble;

bool decode(const std::vector<uint8_t>& data, rig::lidar_packet_t& m) {
    return lcmmsg::decode_lidar_packet(data, m) != 0;
}

// The first DIFOP of the log gives the sensor model (vertical angles, resolution), as rigmap
// waits for one before cutting scans.
bool first_difop(const std::string& path, rs16::Difop& d) {
    io::LogReader r;
    if (!r.open(path)) return false;
    io::LogEvent ev;
    rig::lidar_packet_t m{};
    while (r.next(ev)) {
        if (ev.channel != channels::kRs16Difop || !decode(ev.data, m)) continue;
        if (rs16::decode_difop(std::span<const uint8_t>(m.data.data(), m.data.size()), d) ==
            rs16::DecodeStatus::kOk)
            return true;
    }
    return false;
}

bool write_scan(std::FILE* f, const pipeline::RawScan& s) {
    const uint64_t head[2] = {s.index, static_cast<uint64_t>(s.points.size())};
    if (std::fwrite(head, sizeof head, 1, f) != 1) return false;
    std::vector<double> rows;
    rows.reserve(4 * s.points.size());
    for (const pipeline::TimedPoint& p : s.points) {
        rows.insert(rows.end(),
                    {p.p_lidar_m.x(),
                     p.p_lidar_m.y(),
                     p.p_lidar_m.z(),
                     static_cast<double>(p.t_ns) * 1e-9});
    }
    return rows.empty() || std::fwrite(rows.data(), sizeof(double), rows.size(), f) == rows.size();
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "rigeval_scans: the RS-16 scans of an LCM log, cut and timed by rigmap's ScanAssembler,\n"
        "as OUT.bin for KISS-ICP in `rigeval slam` (docs/slam-evaluation.md)",
        "rigeval_scans"};
    std::string log, out_path;
    app.add_option("LOG", log, "LCM log")->required();
    app.add_option("OUT", out_path, "scans file (RGSCANS1)")->required()->type_name("OUT.bin");
    app.footer("A log that cannot be read or holds no scan exits 2; OUT not writable, 1.");
    if (const auto rc = cli::parse(app, argc, argv)) return *rc;
    pipeline::ScanAssembler assembler;
    rs16::Difop difop;
    if (first_difop(log, difop)) {
        assembler.set_difop(difop);
    } else {
        std::fprintf(stderr, "rigeval_scans: %s: no DIFOP, nominal sensor model\n", log.c_str());
    }
    io::LogReader reader;
    if (!reader.open(log)) {
        std::fprintf(stderr, "rigeval_scans: %s\n", reader.error().c_str());
        return kUsage;
    }
    std::FILE* out = std::fopen(out_path.c_str(), "wb");
    if (!out || std::fwrite("RGSCANS1", 8, 1, out) != 1) {
        std::fprintf(stderr, "rigeval_scans: cannot write %s\n", out_path.c_str());
        return kFailure;
    }
    io::LogEvent ev;
    rig::lidar_packet_t m{};
    pipeline::RawScan done;
    uint64_t scans = 0;
    bool ok = true;
    while (ok && reader.next(ev)) {
        if (ev.channel != channels::kRs16Msop || !decode(ev.data, m)) continue;
        bool completed = false;
        assembler.add({m.data, m.t_ns, m.recv_ns, lcmmsg::judged_continuity(m)}, done, completed);
        if (completed) {
            ok = write_scan(out, done);
            ++scans;
        }
    }
    if (std::fclose(out) != 0 || !ok) {
        std::fprintf(stderr, "rigeval_scans: write error in %s\n", out_path.c_str());
        return kFailure;
    }
    std::fprintf(stderr, "rigeval_scans: %llu scans\n", static_cast<unsigned long long>(scans));
    return scans > 0 ? kOk : kUsage;  // a log without a whole scan is bad input
}
