#include "daemon/replay.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <lcm/lcm-cpp.hpp>

#include "capture/run_captures.hpp"

namespace tumble::rigd {

namespace {

bool read_file(const std::string& path, std::vector<uint8_t>& out) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return true;
}

// rs16.pcap: each MSOP and DIFOP datagram (told by its magic, capture/run_captures.hpp). The
// capture is of the lidar's link, so its source address is kept as it was (rigd's live filter
// on lidar_address is the socket's, not the stream's).
bool load_lidar(const std::string& path, ReplayInput& in, std::string& error) {
    std::vector<uint8_t> file;
    if (!read_file(path, file)) {
        error = path + ": cannot read";
        return false;
    }
    std::vector<capture::Rs16Datagram> dgs;
    capture::Rs16LoadCounters counts;
    std::string note;
    if (!capture::load_rs16_pcap(file, &dgs, &counts, &note)) {
        error = path + ": " + note;
        return false;
    }
    if (!note.empty()) in.warnings.push_back(path + ": " + note + ": the rest is replayed");
    in.other_datagrams += counts.skipped;
    for (const capture::Rs16Datagram& d : dgs) {
        ReplayEvent e;
        e.source = d.difop ? ReplayEvent::Source::kDifop : ReplayEvent::Source::kMsop;
        e.recv_ns = d.t_ns;
        e.src_ip = d.src_ip;
        e.src_port = d.src_port;
        e.bytes.assign(d.payload.begin(), d.payload.end());
        in.events.push_back(std::move(e));
    }
    return true;
}

bool load_serial(const std::string& path,
                 ReplayEvent::Source source,
                 ReplayInput& in,
                 std::string& error) {
    std::vector<uint8_t> file;
    if (!read_file(path, file)) {
        error = path + ": cannot read";
        return false;
    }
    std::vector<capture::TimedBytes> chunks;
    std::string note;
    if (!capture::load_serial_capture(file, &chunks, &note)) {
        error = path + ": " + note + " (docs/formats.md \"Serial capture\")";
        return false;
    }
    if (!note.empty()) in.warnings.push_back(path + ": " + note + ": the rest is replayed");
    for (const capture::TimedBytes& c : chunks) {
        ReplayEvent e;
        e.source = source;
        e.recv_ns = c.t_ns;
        e.bytes.assign(c.bytes.begin(), c.bytes.end());
        in.events.push_back(std::move(e));
    }
    return true;
}

}  // namespace

bool load_replay_input(const std::string& run_dir,
                       const RigdConfig& cfg,
                       ReplayInput& out,
                       std::string& error) {
    out = ReplayInput{};
    if (cfg.mti30.enabled &&
        !load_serial(run_dir + "/mti30.cap", ReplayEvent::Source::kMti30, out, error))
        return false;
    if (cfg.vn100.enabled &&
        !load_serial(run_dir + "/vn100.cap", ReplayEvent::Source::kVn100, out, error))
        return false;
    if (cfg.rs16.enabled && !load_lidar(run_dir + "/rs16.pcap", out, error)) return false;
    std::stable_sort(
        out.events.begin(), out.events.end(), [](const ReplayEvent& a, const ReplayEvent& b) {
            return a.recv_ns < b.recv_ns;
        });
    return true;
}

LcmFileSink::LcmFileSink(const std::string& path) {
    std::filesystem::remove(path);  // lcm::LogFile "w" appends to nothing, but start clean
    file_ = std::make_unique<lcm::LogFile>(path, "w");
    good_ = file_->good();
}

LcmFileSink::~LcmFileSink() = default;

bool LcmFileSink::submit(std::string_view channel,
                         int64_t timestamp_us,
                         std::span<const uint8_t> data) {
    if (!good_) return false;
    lcm::LogEvent e;
    e.eventnum = 0;  // LogFile numbers the events itself
    e.timestamp = timestamp_us;
    e.channel = std::string(channel);
    e.datalen = static_cast<int32_t>(data.size());
    e.data = const_cast<uint8_t*>(data.data());  // lcm's API: written, not changed
    if (file_->writeEvent(&e) != 0) {
        good_ = false;
        return false;
    }
    ++events_;
    return true;
}

bool replay_run_folder(const std::string& run_dir,
                       const std::string& config_path,
                       const std::string& out_lcm,
                       ReplayResult& result,
                       std::string& error) {
    RigdConfig cfg;
    std::vector<std::string> problems;
    load_config(config_path, cfg, problems);
    if (!problems.empty()) {
        error = problems.front();
        return false;
    }
    ReplayInput in;
    if (!load_replay_input(run_dir, cfg, in, error)) return false;
    LcmFileSink sink(out_lcm);
    if (!sink.good()) {
        error = out_lcm + ": cannot write";
        return false;
    }
    if (replay_daemon(cfg, in.events, sink, &result.stats) != 0) {
        error = run_dir + ": the captures' events are not in receive-stamp order";
        return false;
    }
    if (!sink.good()) {
        error = out_lcm + ": write failed";
        return false;
    }
    result.warnings = in.warnings;
    result.other_datagrams = in.other_datagrams;
    return true;
}

}  // namespace tumble::rigd
