// LCM log reading and writing for rigsaave (docs/lcm.md): the edge where files are touched.
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <stdexcept>

#include "io/lcm_log.hpp"
#include "lcm/channels.hpp"
#include "lcm/decode.hpp"
#include "lcm/schema.hpp"
#include "rig/saave_state_t.hpp"
#include "rigsaave.hpp"

namespace tumble::rigsaave {

namespace {

template <class T>
bool decode(const io::LogEvent& e, T& out) {
    return lcmmsg::decode_exact(std::span<const std::uint8_t>(e.data), out);
}

}  // namespace

LogData read_log(const std::string& path) {
    LogData d;
    io::LogReader log;
    if (!log.open(path)) throw std::runtime_error(path + ": cannot open");
    d.file_bytes = log.bytes();
    const std::string mti = channels::kImuMti30, vn = channels::kImuVn100,
                      cal = channels::kCalibration;
    io::LogEvent e;
    while (log.next(e)) {
        for (const std::string& w : log.warnings()) d.warnings.push_back(w);
        ++d.events;
        d.bytes_read = log.position();
        if (e.channel == mti || e.channel == vn) {
            rig::imu_sample_t s{};
            if (!decode(e, s)) {
                ++d.decode_errors;
                continue;
            }
            (e.channel == mti ? d.mti30 : d.vn100).push_back(std::move(s));
        } else if (e.channel == cal && !d.calibration) {
            rig::calibration_t c{};
            if (lcmmsg::decode_calibration(e.data, c) != 0)
                d.calibration = std::move(c);
            else
                ++d.decode_errors;
        }
    }
    for (const std::string& w : log.warnings()) d.warnings.push_back(w);
    if (d.events == 0) throw std::runtime_error(path + ": not an LCM log (no complete event)");
    d.truncated = log.truncated();
    return d;
}

WriteCounts write_lcm(const std::string& in_path,
                      const std::string& out_path,
                      const SmoothResult& result) {
    WriteCounts n;
    io::LogReader in;
    if (!in.open(in_path)) throw std::runtime_error(in_path + ": cannot open as an LCM log");
    std::remove(out_path.c_str());  // LogFile "w" refuses nothing, but start clean
    lcm::LogFile out(out_path, "w");
    if (!out.good()) throw std::runtime_error(out_path + ": cannot write");

    // MTi-30 event number (counting only those that decode, as read_log does) -> sample.
    std::map<std::size_t, const SmoothedSample*> by_input;
    for (const SmoothedSample& s : result.samples) by_input[s.input_index] = &s;

    const std::string mti = channels::kImuMti30, smoothed = channels::kSaaveSmoothed;
    std::size_t mti_index = 0;
    std::vector<std::uint8_t> buf;
    io::LogEvent ev;
    while (in.next(ev)) {
        if (ev.channel == smoothed) {
            ++n.replaced;
            continue;
        }
        lcm::LogEvent copy{};
        copy.eventnum = 0;  // renumbered by the writer
        copy.timestamp = ev.timestamp_us;
        copy.channel = ev.channel;
        copy.datalen = static_cast<std::int32_t>(ev.data.size());
        copy.data = ev.data.data();
        if (out.writeEvent(&copy) != 0) throw std::runtime_error(out_path + ": write error");
        ++n.copied;
        if (ev.channel != mti) continue;
        rig::imu_sample_t probe{};
        if (!decode(ev, probe)) continue;
        const auto it = by_input.find(mti_index++);
        if (it == by_input.end()) continue;
        const SmoothedSample& s = *it->second;
        rig::saave_state_t m{};
        m.t_ns = s.t_ns;
        m.recv_ns = s.recv_ns;
        m.packet_counter = s.packet_counter;
        for (std::size_t i = 0; i < 3; ++i) {
            m.omega_radps[i] = s.omega_radps[i];
            m.raw_estimate_radps[i] = s.raw_radps[i];
            m.saturated[i] = s.saturated[i];
            m.source[i] = static_cast<std::int8_t>(s.source[i]);
        }
        for (std::size_t i = 0; i < 9; ++i) m.cov_rad2ps2[i] = s.cov_rad2ps2[i];
        m.reject_reason = static_cast<std::int8_t>(s.reason);
        buf.resize(static_cast<std::size_t>(m.getEncodedSize()));
        m.encode(buf.data(), 0, static_cast<int>(buf.size()));
        lcm::LogEvent se;
        se.eventnum = 0;
        se.timestamp = ev.timestamp_us;
        se.channel = smoothed;
        se.datalen = static_cast<std::int32_t>(buf.size());
        se.data = buf.data();
        if (out.writeEvent(&se) != 0) throw std::runtime_error(out_path + ": write error");
        ++n.smoothed;
    }
    return n;
}

}  // namespace tumble::rigsaave
