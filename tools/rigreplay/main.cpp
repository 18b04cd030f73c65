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

#include "cli.hpp"
#include "emulate/fault_plan.hpp"
#include "emulate/replay_source.hpp"
#include "replay.hpp"

namespace {

using namespace tumble;
using rigreplay::Options;
using rigreplay::Rs16Options;
using rigreplay::SerialOptions;

constexpr const char* kAbout =
    "rigreplay: packet-replay fakes of the RS-16, MTi-30 and VN-100 (docs/rigreplay.md)\n"
    "  rigreplay RUNDIR [options]          play RUNDIR/rs16.pcap, mti30.cap, vn100.cap\n"
    "  rigreplay --mti30-raw FILE ... [options]   bench mode: raw device streams without stamps";

struct RawInput {
    std::string path;
    double hz = 0.0;
};

struct Args {
    Options opt;
    std::string run_dir;
    RawInput mti_raw, vn_raw;
    bool no_rs16 = false;
    std::vector<std::string> fault_texts;
};

void add_pace_options(CLI::App& app, Options& opt) {
    const char* g = "pace";
    app.add_option("--rate", opt.rate, "recorded pace times X; 0 = as fast as the readers take it")
        ->type_name("X")
        ->capture_default_str()
        ->check(tumble::cli::non_negative())
        ->group(g);
    app.add_flag_callback(
           "--fast", [&opt] { opt.rate = 0; }, "the same as --rate 0")
        ->group(g);
    app.add_option("--start-delay",
                   opt.start_delay_s,
                   "devices answer configuration S seconds "
                   "before the data starts")
        ->type_name("S")
        ->check(tumble::cli::non_negative())
        ->group(g);
    app.add_option("--linger", opt.linger_s, "keep the devices up S seconds after the data ends")
        ->type_name("S")
        ->check(tumble::cli::non_negative())
        ->group(g);
    app.add_flag("--bench",
                 opt.bench,
                 "count what arrives at in-process readers (UDP on loopback, the ptys) and print "
                 "the achieved rate and whether anything was lost")
        ->group(g);
}

void add_rs16_options(CLI::App& app, Args& a) {
    const char* g = "rs16 (UDP)";
    Rs16Options& o = a.opt.rs16;
    app.add_option("--rs16-dest", o.dest_address, "destination address")
        ->type_name("ADDR")
        ->capture_default_str()
        ->group(g);
    app.add_option("--msop-port", o.msop_port, "MSOP destination port")
        ->type_name("P")
        ->capture_default_str()
        ->group(g);
    app.add_option("--difop-port", o.difop_port, "DIFOP destination port")
        ->type_name("P")
        ->capture_default_str()
        ->group(g);
    app.add_option("--rs16-src",
                   o.source_address,
                   "send from this local address (e.g. "
                   "127.0.0.2); UCWP is received there")
        ->type_name("ADDR")
        ->group(g);
    app.add_option("--ucwp-port", o.ucwp_port, "listen for UCWP here (0 = do not listen)")
        ->type_name("P")
        ->capture_default_str()
        ->group(g);
    app.add_option("--rs16-rpm", o.rpm, "rpm before a recorded DIFOP / of synthesised DIFOPs")
        ->type_name("R")
        ->capture_default_str()
        ->group(g);
    app.add_flag("--no-rs16", a.no_rs16, "do not play the lidar")->group(g);
}

// The same options for each serial device, named --DEV-...
void add_serial_options(
    CLI::App& app, const std::string& dev, double default_hz, SerialOptions& o, RawInput& raw) {
    const std::string g = dev + " (serial)", f = "--" + dev + "-";
    app.add_option(f + "link", o.link, "a pseudo-terminal behind the symlink PATH")
        ->type_name("PATH")
        ->group(g);
    app.add_option(f + "port", o.port, "a real serial port instead (bench: e.g. /dev/ttyUSB0)")
        ->type_name("TTY")
        ->group(g);
    app.add_option(f + "baud", o.baud_bps, "the device's rate at power-up")
        ->type_name("BPS")
        ->capture_default_str()
        ->group(g);
    app.add_option(f + "raw",
                   raw.path,
                   "a raw byte stream without stamps instead of RUNDIR/" + dev + ".cap")
        ->type_name("FILE")
        ->group(g);
    app.add_option(f + "hz",
                   raw.hz,
                   "nominal sample rate of the raw stream (default " +
                       std::to_string(static_cast<int>(default_hz)) + ")")
        ->type_name("HZ")
        ->check(tumble::cli::positive())
        ->group(g);
}

void add_options(CLI::App& app, Args& a) {
    app.add_option("RUNDIR", a.run_dir, "run folder (rigsim's, or real captures)");
    add_pace_options(app, a.opt);
    add_rs16_options(app, a);
    add_serial_options(app, "mti30", 100.0, a.opt.mti30, a.mti_raw);
    add_serial_options(app, "vn100", 10.0, a.opt.vn100, a.vn_raw);
    app.add_option_function<std::string>(
           "--mti30-id",
           [&a](const std::string& hex) {
               const auto r =
                   std::from_chars(hex.data(), hex.data() + hex.size(), a.opt.mti30.device_id, 16);
               if (r.ec != std::errc() || r.ptr != hex.data() + hex.size())
                   throw CLI::ValidationError("--mti30-id", "not a hex number: " + hex);
           },
           "device id the fake MTi reports (default 03680042, an MTi-30)")
        ->type_name("HEX")
        ->group("mti30 (serial)");
    const char* g = "faults";
    app.add_option("--fault",
                   a.fault_texts,
                   "KIND:DEVICE[:rate=P][:at=T][:for=D][:count=N][:seed=S] (repeatable); KIND "
                   "drop | dup | reorder (rs16) | corrupt | stall | unplug (serial) | mute")
        ->type_name("SPEC")
        ->group(g);
    app.add_option("--fault-log",
                   a.opt.fault_log,
                   "fault events as JSON lines (default "
                   "OUT/faults.jsonl with --out)")
        ->type_name("FILE")
        ->group(g);
    app.add_option("--out", a.opt.out_dir, "write faults.jsonl and summary.json there")
        ->type_name("DIR")
        ->group(g);
    app.add_flag(
           "--quiet", a.opt.quiet, "no progress lines on stderr (fault events still go to the log)")
        ->group(g);
    app.footer(
        "The JSON summary is the last line on stderr. Exit 0 also when stopped by SIGINT or\n"
        "SIGTERM (the summary's recorded_left says what was not played); an input that cannot\n"
        "be read exits 2; ptys or sockets that cannot be opened, 1.");
}

bool read_file(const std::string& path, std::vector<uint8_t>* out) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return true;
}

// A usage or input error found after parsing, in the format of every parse error.
int usage_error(const std::string& msg) {
    std::fprintf(stderr, "rigreplay: %s (see rigreplay --help)\n", msg.c_str());
    return tumble::kUsage;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, "rigreplay"};
    Args args;
    args.opt.mti30.source_rate_hz = 100.0;
    args.opt.vn100.source_rate_hz = 100.0;
    add_options(app, args);
    if (const auto rc = tumble::cli::parse(app, argc, argv)) return *rc;
    Options& opt = args.opt;
    const std::string& run_dir = args.run_dir;
    const RawInput &mti_raw = args.mti_raw, &vn_raw = args.vn_raw;
    const bool no_rs16 = args.no_rs16;
    const std::vector<std::string>& fault_texts = args.fault_texts;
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
