// rigreplay: plays a run folder (rigsim's, or real captures) into the transports the hardware
// uses and acts as the three sensors (docs/rigreplay.md). Arguments, files and exit codes
// here; the event loop in replay.cpp, the devices in common/emulate.
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "emulate/fault_plan.hpp"
#include "emulate/replay_source.hpp"
#include "replay.hpp"

namespace {

using namespace tumble;
using rigreplay::Options;

constexpr const char* kUsage =
    R"(rigreplay: packet-replay fakes of the RS-16, MTi-30 and VN-100 (docs/rigreplay.md)

usage:
  rigreplay RUNDIR [options]          play RUNDIR/rs16.pcap, mti30.cap, vn100.cap
  rigreplay --mti30-raw FILE ... [options]   bench mode: raw device streams without stamps

pace:
  --rate X             recorded pace times X (default 1); 0 = as fast as the readers take it
  --fast               the same as --rate 0
  --start-delay S      devices answer configuration S seconds before the data starts
  --linger S           keep the devices up S seconds after the data ends
  --bench              count what arrives at in-process readers (UDP on loopback, the ptys)
                       and print the achieved rate and whether anything was lost
rs16 (UDP):
  --rs16-dest ADDR     destination address (default 127.0.0.1)
  --msop-port P        (default 6699)      --difop-port P   (default 7788)
  --rs16-src ADDR      send from this local address (e.g. 127.0.0.2); UCWP is received there
  --ucwp-port P        listen for UCWP here (default 7789; 0 = do not listen)
  --rs16-rpm R         rpm before a recorded DIFOP / of synthesised DIFOPs (default 600)
  --no-rs16            do not play the lidar
mti30 / vn100 (serial; DEV is mti30 or vn100):
  --DEV-link PATH      a pseudo-terminal behind the symlink PATH
  --DEV-port TTY       a real serial port instead (bench: e.g. /dev/ttyUSB0)
  --DEV-baud BPS       the device's rate at power-up (default 115200)
  --DEV-raw FILE       a raw byte stream without stamps instead of RUNDIR/DEV.cap
  --DEV-hz HZ          nominal sample rate of the raw stream (default 100 mti30, 10 vn100)
  --mti30-id HEX       device id the fake MTi reports (default 03680042, an MTi-30)
faults:
  --fault KIND:DEVICE[:rate=P][:at=T][:for=D][:count=N][:seed=S]   (repeatable)
      KIND drop | dup | reorder (rs16) | corrupt | stall | unplug (serial) | mute
  --fault-log FILE     fault events as JSON lines (default OUT/faults.jsonl with --out)
  --out DIR            write faults.jsonl and summary.json there
  --quiet              no progress lines on stderr (fault events still go to the log)
The JSON summary is the last line on stderr.
)";

bool read_file(const std::string& path, std::vector<uint8_t>* out) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return true;
}

template <typename T>
bool parse_num(std::string_view s, T* v, int base = 10) {
    if constexpr (std::is_floating_point_v<T>) {
        const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
        return r.ec == std::errc() && r.ptr == s.data() + s.size();
    } else {
        const auto r = std::from_chars(s.data(), s.data() + s.size(), *v, base);
        return r.ec == std::errc() && r.ptr == s.data() + s.size();
    }
}

struct RawInput {
    std::string path;
    double hz = 0.0;
};

int usage_error(const std::string& msg) {
    std::fprintf(stderr, "rigreplay: %s (see --help)\n", msg.c_str());
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    Options opt;
    std::string run_dir;
    RawInput mti_raw, vn_raw;
    bool no_rs16 = false;
    std::vector<std::string> fault_texts;
    opt.mti30.source_rate_hz = 100.0;
    opt.vn100.source_rate_hz = 100.0;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&](std::string_view name) -> const char* {
            if (i + 1 >= argc) return nullptr;
            (void)name;
            return argv[++i];
        };
        const auto need = [&](const char* v) { return v != nullptr; };
        if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        }
        const char* v = nullptr;
        bool ok = true;
        if (a == "--fast")
            opt.rate = 0;
        else if (a == "--bench")
            opt.bench = true;
        else if (a == "--quiet")
            opt.quiet = true;
        else if (a == "--no-rs16")
            no_rs16 = true;
        else if (a == "--rate")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.rate) && opt.rate >= 0;
        else if (a == "--start-delay")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.start_delay_s) &&
                 opt.start_delay_s >= 0;
        else if (a == "--linger")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.linger_s) &&
                 opt.linger_s >= 0;
        else if (a == "--rs16-dest")
            ok = need(v = value(a)) && (opt.rs16.dest_address = v, true);
        else if (a == "--rs16-src")
            ok = need(v = value(a)) && (opt.rs16.source_address = v, true);
        else if (a == "--msop-port")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.rs16.msop_port);
        else if (a == "--difop-port")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.rs16.difop_port);
        else if (a == "--ucwp-port")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.rs16.ucwp_port);
        else if (a == "--rs16-rpm")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.rs16.rpm);
        else if (a == "--mti30-link")
            ok = need(v = value(a)) && (opt.mti30.link = v, true);
        else if (a == "--vn100-link")
            ok = need(v = value(a)) && (opt.vn100.link = v, true);
        else if (a == "--mti30-port")
            ok = need(v = value(a)) && (opt.mti30.port = v, true);
        else if (a == "--vn100-port")
            ok = need(v = value(a)) && (opt.vn100.port = v, true);
        else if (a == "--mti30-baud")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.mti30.baud_bps);
        else if (a == "--vn100-baud")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.vn100.baud_bps);
        else if (a == "--mti30-raw")
            ok = need(v = value(a)) && (mti_raw.path = v, true);
        else if (a == "--vn100-raw")
            ok = need(v = value(a)) && (vn_raw.path = v, true);
        else if (a == "--mti30-hz")
            ok =
                need(v = value(a)) && parse_num(std::string_view(v), &mti_raw.hz) && mti_raw.hz > 0;
        else if (a == "--vn100-hz")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &vn_raw.hz) && vn_raw.hz > 0;
        else if (a == "--mti30-id")
            ok = need(v = value(a)) && parse_num(std::string_view(v), &opt.mti30.device_id, 16);
        else if (a == "--fault")
            ok = need(v = value(a)) && (fault_texts.emplace_back(v), true);
        else if (a == "--fault-log")
            ok = need(v = value(a)) && (opt.fault_log = v, true);
        else if (a == "--out")
            ok = need(v = value(a)) && (opt.out_dir = v, true);
        else if (!a.empty() && a[0] == '-')
            return usage_error("unknown option " + a);
        else if (run_dir.empty())
            run_dir = a;
        else
            return usage_error("more than one RUNDIR: " + a);
        if (!ok) return usage_error(v ? "bad value for " + a + ": " + v : a + " needs a value");
    }
    for (size_t k = 0; k < fault_texts.size(); ++k) {
        std::string err;
        auto f = emulate::parse_fault(fault_texts[k], k, &err);
        if (!f) return usage_error(err);
        opt.faults.push_back(*f);
    }
    if (run_dir.empty() && mti_raw.path.empty() && vn_raw.path.empty())
        return usage_error("give RUNDIR or --mti30-raw / --vn100-raw");
    if (!opt.out_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(opt.out_dir, ec);
    }

    rigreplay::Inputs in;
    const auto load = [&](const std::string& path) -> std::shared_ptr<std::vector<uint8_t>> {
        auto buf = std::make_shared<std::vector<uint8_t>>();
        if (!read_file(path, buf.get())) return nullptr;
        in.files.push_back(buf);
        return buf;
    };
    const auto load_serial = [&](const char* name,
                                 const RawInput& raw,
                                 emulate::RawStream kind,
                                 double default_hz,
                                 rigreplay::SerialOptions* so,
                                 std::vector<emulate::TimedBytes>* out) -> int {
        std::string path = raw.path;
        if (path.empty()) {
            if (run_dir.empty()) return 0;
            path = run_dir + "/" + name + ".cap";
            if (!std::filesystem::exists(path)) return 0;  // a run without this device
        }
        auto buf = load(path);
        if (!buf)
            return usage_error(std::string("cannot read ") + path + ": " + std::strerror(errno));
        if (!raw.path.empty()) {
            const double hz = raw.hz > 0 ? raw.hz : default_hz;
            so->source_rate_hz = hz;
            *out = emulate::split_raw_stream(*buf, kind, hz);
        } else {
            std::string err;
            if (!emulate::load_serial_capture(*buf, out, &err))
                return usage_error(path + ": " + err);
            if (!err.empty())
                std::fprintf(stderr, "rigreplay: warning: %s: %s\n", path.c_str(), err.c_str());
        }
        if (!so->enabled() && !opt.bench)
            std::fprintf(stderr,
                         "rigreplay: %s: no --%s-link or --%s-port: not played\n",
                         path.c_str(),
                         name,
                         name);
        return 0;
    };
    if (int rc =
            load_serial("mti30", mti_raw, emulate::RawStream::kXbus, 100.0, &opt.mti30, &in.mti30))
        return rc;
    if (int rc =
            load_serial("vn100", vn_raw, emulate::RawStream::kVn100, 10.0, &opt.vn100, &in.vn100))
        return rc;
    if (!run_dir.empty() && !no_rs16) {
        const std::string path = run_dir + "/rs16.pcap";
        if (std::filesystem::exists(path)) {
            auto buf = load(path);
            if (!buf) return usage_error("cannot read " + path);
            std::string err;
            emulate::Rs16LoadCounters c;
            if (!emulate::load_rs16_pcap(*buf, &in.rs16, &c, &err))
                return usage_error(path + ": " + err);
            if (!err.empty())
                std::fprintf(stderr, "rigreplay: warning: %s: %s\n", path.c_str(), err.c_str());
            if (!opt.quiet)
                std::fprintf(stderr,
                             "rigreplay: %s: %llu MSOP, %llu DIFOP, %llu other skipped\n",
                             path.c_str(),
                             static_cast<unsigned long long>(c.msop),
                             static_cast<unsigned long long>(c.difop),
                             static_cast<unsigned long long>(c.skipped));
        }
    }
    if (in.rs16.empty() && in.mti30.empty() && in.vn100.empty())
        return usage_error("nothing to play");
    return rigreplay::run_replay(opt, in);
}
