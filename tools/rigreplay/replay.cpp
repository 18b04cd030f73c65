#include "replay.hpp"

#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>

#include "drivers/mono_clock.hpp"
#include "drivers/serial_port.hpp"
#include "drivers/udp_socket.hpp"
#include "emulate/rs16_emulator.hpp"
#include "emulate/vn100_emulator.hpp"
#include "emulate/xsens_emulator.hpp"
#include "lines.hpp"
#include "util/exit_codes.hpp"
#include "util/json.hpp"

namespace tumble::rigreplay {
namespace {

using drivers::IoStatus;
using emulate::FaultDevice;
using emulate::FaultInjector;
using emulate::WindowFaults;

constexpr int64_t kNoTime = std::numeric_limits<int64_t>::max();
// Fast mode: a reader that takes nothing for this long is not coming back for these bytes.
constexpr int kFastWriteWaitMs = 200;
// Fast mode: events per device per loop turn, so input and the bench's receivers keep up.
constexpr int kFastBatch = 32;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Fault events: one JSON line each, on stderr and in the fault log.
class FaultLog {
  public:
    explicit FaultLog(const std::string& path, bool quiet) : quiet_(quiet) {
        if (!path.empty()) file_ = std::fopen(path.c_str(), "w");
        if (!path.empty() && !file_)
            std::fprintf(stderr, "rigreplay: cannot write %s\n", path.c_str());
    }
    ~FaultLog() {
        if (file_) std::fclose(file_);
    }
    FaultLog(const FaultLog&) = delete;
    FaultLog& operator=(const FaultLog&) = delete;
    void event(int64_t r_ns,
               const char* fault,
               const char* device,
               const char* what,
               int64_t detail = -1) {
        Json j;
        j["t_s"] = static_cast<double>(r_ns) * 1e-9;
        j["fault"] = fault;
        j["device"] = device;
        j["event"] = what;
        if (detail >= 0) j["detail"] = detail;
        const std::string s = json_line(j);
        if (!quiet_) std::fprintf(stderr, "rigreplay: fault %s\n", s.c_str());
        if (file_) std::fprintf(file_, "%s\n", s.c_str());
        ++events_;
    }
    uint64_t events() const { return events_; }

  private:
    std::FILE* file_ = nullptr;
    bool quiet_;
    uint64_t events_ = 0;
};

// The two IMU emulators behind one face.
class SerialEmu {
  public:
    virtual ~SerialEmu() = default;
    virtual void host(std::span<const uint8_t> b) = 0;
    virtual void recorded(std::span<const uint8_t> b, int64_t t_ns) = 0;
    virtual std::span<const uint8_t> output() const = 0;
    virtual void consume(size_t n) = 0;
    virtual uint32_t line_baud() const = 0;
    virtual void set_mute(bool m) = 0;
    virtual uint64_t answered() const = 0;
    virtual uint64_t ignored() const = 0;
    virtual uint64_t frames() const = 0;
};

class XsensAdapter final : public SerialEmu {
  public:
    explicit XsensAdapter(const emulate::XsensEmulatorParams& p) : e_(p) {}
    void host(std::span<const uint8_t> b) override { e_.on_host_bytes(b); }
    void recorded(std::span<const uint8_t> b, int64_t) override { e_.on_recorded_bytes(b); }
    std::span<const uint8_t> output() const override { return e_.output(); }
    void consume(size_t n) override { e_.consume(n); }
    uint32_t line_baud() const override { return e_.line_baud_bps(); }
    void set_mute(bool m) override { e_.set_mute(m); }
    uint64_t answered() const override { return e_.counters().commands; }
    uint64_t ignored() const override { return e_.counters().ignored; }
    uint64_t frames() const override { return e_.counters().sent_frames; }

  private:
    emulate::XsensEmulator e_;
};

class VnAdapter final : public SerialEmu {
  public:
    explicit VnAdapter(const emulate::Vn100EmulatorParams& p) : e_(p) {}
    void host(std::span<const uint8_t> b) override { e_.on_host_bytes(b); }
    void recorded(std::span<const uint8_t> b, int64_t t) override { e_.on_recorded_bytes(b, t); }
    std::span<const uint8_t> output() const override { return e_.output(); }
    void consume(size_t n) override { e_.consume(n); }
    uint32_t line_baud() const override { return e_.line_baud_bps(); }
    void set_mute(bool m) override { e_.set_mute(m); }
    uint64_t answered() const override { return e_.counters().commands; }
    uint64_t ignored() const override { return e_.counters().ignored; }
    uint64_t frames() const override { return e_.counters().sent_packets; }

  private:
    emulate::Vn100Emulator e_;
};

struct SerialStats {
    uint64_t writes = 0, bytes = 0, dropped = 0, duplicated = 0, corrupted = 0;
    uint64_t stalled = 0;                      // recorded pieces not played in a stall
    uint64_t stalled_bytes = 0;                // host bytes ignored in a stall
    uint64_t unplugged_lost = 0;               // recorded pieces while unplugged
    uint64_t garbled_in = 0, garbled_out = 0;  // bytes across a baud mismatch
    uint64_t overflow_bytes = 0;               // not taken by the line (nobody reading)
    uint64_t unplugs = 0, replugs = 0, baud_switches = 0;
    // Totals of emulators that were power-cycled away by an unplug.
    uint64_t answered = 0, ignored = 0, frames = 0;
};

struct SerialDevice {
    FaultDevice id{};
    const char* name = "";
    SerialOptions opt;
    std::unique_ptr<Line> line;
    std::unique_ptr<SerialEmu> emu;
    const std::vector<emulate::TimedBytes>* stream = nullptr;
    size_t next = 0;
    FaultInjector faults;
    WindowFaults win{};
    SerialStats st;
    uint32_t line_baud = 0;
    std::vector<uint8_t> unit;
    bool done() const { return next >= stream->size(); }
};

struct Rs16Stats {
    uint64_t msop = 0, difop = 0, bytes = 0, dropped = 0, duplicated = 0, reordered = 0;
    uint64_t corrupted = 0, stalled = 0, send_errors = 0;
};

struct Rs16Device {
    Rs16Options opt;
    std::unique_ptr<drivers::UdpSender> msop, difop;
    std::unique_ptr<drivers::UdpReceiver> ucwp;
    emulate::Rs16Emulator emu;
    const std::vector<emulate::Rs16Datagram>* stream = nullptr;
    size_t next = 0;
    bool synth_difop = false;
    int64_t next_synth_ns = 0;
    FaultInjector faults;
    WindowFaults win{};
    Rs16Stats st;
    std::array<uint8_t, rs16::kPacketBytes> buf{}, held{};
    bool held_valid = false, held_is_difop = false;
    uint64_t pending_reorders = 0;  // reorders decided while one was held: the next units'
    bool done() const { return next >= stream->size() && !held_valid; }
    explicit Rs16Device(const emulate::Rs16EmulatorParams& p) : emu(p) {}
};

// In-process readers of the bench mode: count what arrives.
struct BenchReaders {
    std::unique_ptr<drivers::UdpReceiver> msop, difop;
    std::array<std::unique_ptr<drivers::SerialPort>, 2> serial;
    uint64_t udp_datagrams = 0, udp_bytes = 0;
    std::array<uint64_t, 2> serial_bytes{};
    std::string dir;
};

// The play loop's clocks: r is the replay time [ns of recorded time since the origin].
struct PlayClock {
    int64_t wall0 = 0;     // CLOCK_MONOTONIC [ns] of r = 0, after the start delay
    int64_t r_fast = 0;    // fast mode: r never goes back
    int64_t r = -1;        // -1 before wall0
    int64_t end_wall = 0;  // CLOCK_MONOTONIC [ns] when everything had been played; 0: not yet
};

class Replay {
  public:
    Replay(const Options& opt, const Inputs& in)
        : opt_(opt), in_(in), log_(fault_log_path(opt), opt.quiet) {}
    int run();

  private:
    static std::string fault_log_path(const Options& o) {
        if (!o.fault_log.empty()) return o.fault_log;
        if (!o.out_dir.empty()) return o.out_dir + "/faults.jsonl";
        return {};
    }
    // false: a pty, port or socket could not be opened.
    bool setup(std::string* error);
    void set_recorded_span();
    bool make_bench_dir(std::string* error);
    bool add_serial(FaultDevice id,
                    const char* name,
                    const SerialOptions& so,
                    const std::vector<emulate::TimedBytes>& stream,
                    std::string* error);
    bool open_bench_serial(FaultDevice id, const SerialOptions& o, std::string* error);
    bool add_rs16(std::string* error);
    bool open_bench_udp(Rs16Options* ro, std::string* error);
    bool open_rs16_senders(const Rs16Options& ro, std::string* error);
    bool open_ucwp(const Rs16Options& ro, std::string* error);
    // false: a --fault names a device that is not played.
    bool faults_have_devices(std::string* error) const;
    std::unique_ptr<SerialEmu> make_emu(const SerialDevice& d) const;
    void update_windows(SerialDevice& d, int64_t r);
    void update_windows(Rs16Device& d, int64_t r);
    void serial_input(SerialDevice& d, int64_t r);
    void flush(SerialDevice& d, int64_t r);
    void write_unit(SerialDevice& d, uint32_t unit_baud, int64_t r);
    bool write_all(SerialDevice& d, std::span<const uint8_t> b);
    int play_serial(SerialDevice& d, int64_t r, int budget);
    void ucwp_input(int64_t r);
    int play_rs16(int64_t r, int budget);
    void send_rs16(bool is_difop, std::span<const uint8_t> b, int64_t r);
    void udp_send(bool is_difop, std::span<const uint8_t> b);
    void bench_drain();
    int64_t next_event_r() const;
    int64_t replay_time(int64_t now, PlayClock* clock) const;
    void play_turn(int64_t r);
    bool all_played() const;
    int64_t sleep_ns(int64_t now, const PlayClock& clock) const;
    void wait_for_input(int64_t wait_ns) const;
    void play(PlayClock* clock);
    std::string summary(int64_t wall_ns, int64_t r_ns) const;
    void write_summary(const PlayClock& clock);
    void close_lines();

    const Options& opt_;
    const Inputs& in_;
    FaultLog log_;
    std::vector<std::unique_ptr<SerialDevice>> serial_;
    std::unique_ptr<Rs16Device> rs16_;
    BenchReaders bench_;
    int64_t rec_t0_ = 0, rec_t1_ = 0;
    bool fast_ = false;
};

std::unique_ptr<SerialEmu> Replay::make_emu(const SerialDevice& d) const {
    if (d.id == FaultDevice::kMti30) {
        emulate::XsensEmulatorParams p;
        p.device_id = d.opt.device_id;
        p.baud_bps = d.opt.baud_bps;
        p.source_rate_hz = d.opt.source_rate_hz;
        return std::make_unique<XsensAdapter>(p);
    }
    emulate::Vn100EmulatorParams p;
    p.baud_bps = d.opt.baud_bps;
    p.source_rate_hz = d.opt.source_rate_hz;
    return std::make_unique<VnAdapter>(p);
}

// The recorded clock's origin: the earliest piece of any stream played.
void Replay::set_recorded_span() {
    rec_t0_ = kNoTime;
    rec_t1_ = std::numeric_limits<int64_t>::min();
    const auto span_of = [&](int64_t first, int64_t last) {
        rec_t0_ = std::min(rec_t0_, first);
        rec_t1_ = std::max(rec_t1_, last);
    };
    if (!in_.rs16.empty()) span_of(in_.rs16.front().t_ns, in_.rs16.back().t_ns);
    if (opt_.mti30.enabled() && !in_.mti30.empty())
        span_of(in_.mti30.front().t_ns, in_.mti30.back().t_ns);
    if (opt_.vn100.enabled() && !in_.vn100.empty())
        span_of(in_.vn100.front().t_ns, in_.vn100.back().t_ns);
    if (rec_t0_ == kNoTime) rec_t0_ = rec_t1_ = 0;
}

bool Replay::make_bench_dir(std::string* error) {
    char tmpl[] = "/tmp/rigreplay-bench-XXXXXX";
    if (!::mkdtemp(tmpl)) {
        *error = "mkdtemp failed";
        return false;
    }
    bench_.dir = tmpl;
    return true;
}

// The bench reads the device's pty itself and counts what arrives.
bool Replay::open_bench_serial(FaultDevice id, const SerialOptions& o, std::string* error) {
    drivers::SerialConfig sc;
    sc.path = o.link;
    sc.baud_bps = o.baud_bps;
    auto port = std::make_unique<drivers::SerialPort>(sc);
    if (port->open() != IoStatus::kOk) {
        *error = "bench: cannot open " + o.link;
        return false;
    }
    bench_.serial[id == FaultDevice::kMti30 ? 0 : 1] = std::move(port);
    return true;
}

// A device that is not enabled or has nothing recorded is not played (true, nothing added).
bool Replay::add_serial(FaultDevice id,
                        const char* name,
                        const SerialOptions& so,
                        const std::vector<emulate::TimedBytes>& stream,
                        std::string* error) {
    SerialOptions o = so;
    if (opt_.bench && !o.enabled()) o.link = bench_.dir + "/" + name;
    if (!o.enabled() || stream.empty()) return true;
    auto d = std::make_unique<SerialDevice>();
    d->id = id;
    d->name = name;
    d->opt = o;
    d->stream = &stream;
    if (!o.port.empty())
        d->line = std::make_unique<PortLine>(o.port, o.baud_bps);
    else
        d->line = std::make_unique<PtyLine>(o.link, o.baud_bps);
    if (!d->line->plug(error)) return false;
    d->emu = make_emu(*d);
    d->line_baud = o.baud_bps;
    for (const auto& f : opt_.faults)
        if (f.device == id) d->faults.add(f);
    if (!opt_.quiet)
        std::fprintf(stderr, "rigreplay: %s on %s\n", name, d->line->describe().c_str());
    if (opt_.bench && !open_bench_serial(id, o, error)) return false;
    serial_.push_back(std::move(d));
    return true;
}

// Counting receivers on ephemeral loopback ports; the RS-16 is sent to them.
bool Replay::open_bench_udp(Rs16Options* ro, std::string* error) {
    for (auto* r : {&bench_.msop, &bench_.difop}) {
        drivers::UdpReceiverConfig rc;
        rc.bind_address = "127.0.0.1";
        rc.port = 0;
        rc.source_address = "";
        rc.datagram_bytes = 0;
        *r = std::make_unique<drivers::UdpReceiver>(rc);
        if ((*r)->open() != IoStatus::kOk) {
            *error = "bench: cannot open a UDP receiver";
            return false;
        }
    }
    ro->dest_address = "127.0.0.1";
    ro->msop_port = bench_.msop->bound_port();
    ro->difop_port = bench_.difop->bound_port();
    ro->ucwp_port = 0;  // no host to send one; and parallel benches must not collide
    return true;
}

bool Replay::open_rs16_senders(const Rs16Options& ro, std::string* error) {
    const auto sender_to = [&](uint16_t port) {
        return std::make_unique<drivers::UdpSender>(
            drivers::UdpSenderConfig{.bind_address = ro.source_address,
                                     .bind_port = 0,
                                     .dest_address = ro.dest_address,
                                     .dest_port = port});
    };
    rs16_->msop = sender_to(ro.msop_port);
    rs16_->difop = sender_to(ro.difop_port);
    if (rs16_->msop->open() != IoStatus::kOk || rs16_->difop->open() != IoStatus::kOk) {
        *error = "rs16: cannot open the UDP senders (source " +
                 (ro.source_address.empty() ? std::string("any") : ro.source_address) +
                 ", destination " + ro.dest_address + ")";
        return false;
    }
    return true;
}

bool Replay::open_ucwp(const Rs16Options& ro, std::string* error) {
    drivers::UdpReceiverConfig rc;
    rc.bind_address = ro.source_address.empty() ? "0.0.0.0" : ro.source_address;
    rc.port = ro.ucwp_port;
    rc.source_address = "";
    rc.datagram_bytes = rs16::kPacketBytes;
    rc.rcvbuf_bytes = 1 << 16;
    rs16_->ucwp = std::make_unique<drivers::UdpReceiver>(rc);
    const IoStatus st = rs16_->ucwp->open();
    if (st != IoStatus::kOk) {
        *error = "rs16: cannot listen for UCWP on " + rc.bind_address + ":" +
                 std::to_string(ro.ucwp_port) + " (" + drivers::to_string(st) +
                 "; on one host it must differ from the DIFOP port: --ucwp-port)";
        return false;
    }
    return true;
}

bool Replay::add_rs16(std::string* error) {
    Rs16Options ro = opt_.rs16;
    if (opt_.bench && !open_bench_udp(&ro, error)) return false;
    emulate::Rs16EmulatorParams ep;
    ep.rpm = ro.rpm;
    ep.return_mode = ro.return_mode;
    rs16_ = std::make_unique<Rs16Device>(ep);
    rs16_->opt = ro;
    rs16_->stream = &in_.rs16;
    rs16_->synth_difop = std::none_of(
        in_.rs16.begin(), in_.rs16.end(), [](const emulate::Rs16Datagram& d) { return d.difop; });
    if (!open_rs16_senders(ro, error)) return false;
    if (ro.ucwp_port != 0 && !open_ucwp(ro, error)) return false;
    for (const auto& f : opt_.faults)
        if (f.device == FaultDevice::kRs16) rs16_->faults.add(f);
    if (!opt_.quiet)
        std::fprintf(stderr,
                     "rigreplay: rs16 to %s:%u/%u, UCWP on port %u%s\n",
                     ro.dest_address.c_str(),
                     ro.msop_port,
                     ro.difop_port,
                     ro.ucwp_port,
                     rs16_->synth_difop ? " (no recorded DIFOP: synthesised at 1 Hz)" : "");
    return true;
}

bool Replay::setup(std::string* error) {
    fast_ = opt_.rate <= 0;
    set_recorded_span();
    if (opt_.bench && !make_bench_dir(error)) return false;
    if (!add_serial(FaultDevice::kMti30, "mti30", opt_.mti30, in_.mti30, error)) return false;
    if (!add_serial(FaultDevice::kVn100, "vn100", opt_.vn100, in_.vn100, error)) return false;
    return in_.rs16.empty() || add_rs16(error);
}

bool Replay::faults_have_devices(std::string* error) const {
    for (const auto& f : opt_.faults) {
        const bool present = f.device == FaultDevice::kRs16
                                 ? rs16_ != nullptr
                                 : std::any_of(serial_.begin(), serial_.end(), [&](const auto& d) {
                                       return d->id == f.device;
                                   });
        if (!present) {
            *error = "--fault " + f.text + ": device " + emulate::fault_device_name(f.device) +
                     " is not being replayed";
            return false;
        }
    }
    return true;
}

void Replay::update_windows(SerialDevice& d, int64_t r) {
    const WindowFaults w = d.faults.window(std::max<int64_t>(r, 0));
    const int64_t t = std::max<int64_t>(r, 0);
    if (w.unplugged && !d.win.unplugged) {
        log_.event(t, "unplug", d.name, "start");
        d.st.answered += d.emu->answered();
        d.st.ignored += d.emu->ignored();
        d.st.frames += d.emu->frames();
        d.line->unplug();
        ++d.st.unplugs;
    } else if (!w.unplugged && d.win.unplugged) {
        std::string err;
        if (d.line->plug(&err)) {
            d.emu = make_emu(d);  // power-up state: the device was off
            d.line_baud = d.opt.baud_bps;
            d.line->set_device_baud(d.line_baud);
            d.emu->set_mute(w.muted);
            ++d.st.replugs;
            log_.event(t, "unplug", d.name, "end");
        } else {
            std::fprintf(stderr, "rigreplay: %s: cannot plug back in: %s\n", d.name, err.c_str());
        }
    }
    if (w.stalled != d.win.stalled) log_.event(t, "stall", d.name, w.stalled ? "start" : "end");
    if (w.muted != d.win.muted) {
        d.emu->set_mute(w.muted);
        log_.event(t, "mute", d.name, w.muted ? "start" : "end");
    }
    d.win = w;
}

void Replay::update_windows(Rs16Device& d, int64_t r) {
    const int64_t t = std::max<int64_t>(r, 0);
    const WindowFaults w = d.faults.window(t);
    if (w.stalled != d.win.stalled) log_.event(t, "stall", "rs16", w.stalled ? "start" : "end");
    if (w.muted != d.win.muted) {
        d.emu.set_mute(w.muted);
        log_.event(t, "mute", "rs16", w.muted ? "start" : "end");
    }
    d.win = w;
}

bool Replay::write_all(SerialDevice& d, std::span<const uint8_t> b) {
    while (!b.empty()) {
        const drivers::IoResult res = d.line->write(b);
        b = b.subspan(res.bytes);
        if (b.empty()) return true;
        if (res.status != IoStatus::kWouldBlock && res.status != IoStatus::kOk) break;
        // A paced device transmits whether or not anyone listens: what the line does not
        // take is lost. As fast as possible means as fast as the reader takes it.
        if (!fast_) break;
        if (opt_.bench) bench_drain();  // the bench's reader is this thread: make room
        short revents = 0;
        if (drivers::poll_fd(d.line->fd(), POLLOUT, kFastWriteWaitMs, &revents) != IoStatus::kOk)
            break;
    }
    d.st.overflow_bytes += b.size();
    return false;
}

void Replay::write_unit(SerialDevice& d, uint32_t unit_baud, int64_t r) {
    std::vector<uint8_t>& u = d.unit;
    const int64_t t = std::max<int64_t>(r, 0);
    const emulate::UnitFaults f = d.faults.on_unit(t);
    if (f.drop) {
        ++d.st.dropped;
        log_.event(t, "drop", d.name, "unit", static_cast<int64_t>(u.size()));
        return;
    }
    if (f.corrupt) {
        const size_t pos = d.faults.corrupt(u.data(), u.size());
        ++d.st.corrupted;
        log_.event(t, "corrupt", d.name, "byte", static_cast<int64_t>(pos));
    }
    // Sender and receiver at different rates: the receiver's UART makes noise of it.
    const uint32_t host = d.line->host_baud_bps();
    if (host != unit_baud) {
        for (uint8_t& b : u) b = static_cast<uint8_t>(b ^ 0x5A);
        d.st.garbled_out += u.size();
    }
    ++d.st.writes;
    d.st.bytes += u.size();
    write_all(d, u);
    if (f.duplicate) {
        ++d.st.duplicated;
        ++d.st.writes;
        d.st.bytes += u.size();
        log_.event(t, "dup", d.name, "unit", static_cast<int64_t>(u.size()));
        write_all(d, u);
    }
}

void Replay::flush(SerialDevice& d, int64_t r) {
    // output() stops at a pending baud switch: each pass sends at one rate.
    for (int pass = 0; pass < 4; ++pass) {
        const std::span<const uint8_t> out = d.emu->output();
        if (out.empty()) return;
        const uint32_t unit_baud = d.emu->line_baud();
        d.unit.assign(out.begin(), out.end());
        d.emu->consume(out.size());
        if (d.win.stalled) {
            d.st.stalled_bytes += d.unit.size();
        } else {
            write_unit(d, unit_baud, r);
        }
        if (d.emu->line_baud() != d.line_baud) {
            d.line_baud = d.emu->line_baud();
            d.line->set_device_baud(d.line_baud);
            ++d.st.baud_switches;
        }
    }
}

void Replay::serial_input(SerialDevice& d, int64_t r) {
    if (!d.line->plugged()) return;
    std::array<uint8_t, 1024> buf{};
    for (int k = 0; k < 64; ++k) {
        const drivers::IoResult res = d.line->read(buf);
        if (res.status != IoStatus::kOk || res.bytes == 0) return;
        const auto got = std::span<const uint8_t>(buf.data(), res.bytes);
        if (d.win.stalled) {
            d.st.stalled_bytes += got.size();
            continue;
        }
        if (d.line->host_baud_bps() != d.emu->line_baud()) {
            d.st.garbled_in += got.size();
            continue;
        }
        d.emu->host(got);
        flush(d, r);
    }
}

int Replay::play_serial(SerialDevice& d, int64_t r, int budget) {
    int n = 0;
    while (!d.done() && (*d.stream)[d.next].t_ns - rec_t0_ <= r && n < budget) {
        const emulate::TimedBytes& piece = (*d.stream)[d.next++];
        ++n;
        if (!d.line->plugged()) {
            ++d.st.unplugged_lost;
            continue;
        }
        if (d.win.stalled) {
            ++d.st.stalled;
            continue;
        }
        d.emu->recorded(piece.bytes, piece.t_ns);
        flush(d, r);
    }
    return n;
}

void Replay::ucwp_input(int64_t r) {
    if (!rs16_ || !rs16_->ucwp) return;
    std::array<drivers::UdpDatagram, 8> got{};
    size_t count = 0;
    while (rs16_->ucwp->receive(got, 0, &count) == IoStatus::kOk && count > 0) {
        for (size_t i = 0; i < count; ++i) {
            const auto res = rs16_->emu.on_ucwp({got[i].data, got[i].size});
            if (!opt_.quiet) {
                static constexpr const char* kNames[] = {
                    "applied", "bad packet", "illegal rpm", "ignored (mute)"};
                std::fprintf(stderr,
                             "rigreplay: rs16 UCWP at %.3f s: %s, rpm now %u\n",
                             static_cast<double>(std::max<int64_t>(r, 0)) * 1e-9,
                             kNames[static_cast<int>(res)],
                             rs16_->emu.rpm());
            }
        }
    }
}

void Replay::udp_send(bool is_difop, std::span<const uint8_t> b) {
    drivers::UdpSender& s = is_difop ? *rs16_->difop : *rs16_->msop;
    for (int tries = 0; tries < 2; ++tries) {
        const drivers::IoResult res = s.send(b);
        if (res.status == IoStatus::kOk) {
            ++(is_difop ? rs16_->st.difop : rs16_->st.msop);
            rs16_->st.bytes += b.size();
            return;
        }
        short revents = 0;
        if (res.status != IoStatus::kWouldBlock ||
            drivers::poll_fd(s.fd(), POLLOUT, kFastWriteWaitMs, &revents) != IoStatus::kOk)
            break;
    }
    ++rs16_->st.send_errors;
}

void Replay::send_rs16(bool is_difop, std::span<const uint8_t> b, int64_t r) {
    Rs16Device& d = *rs16_;
    const int64_t t = std::max<int64_t>(r, 0);
    if (d.win.stalled) {
        ++d.st.stalled;
        return;
    }
    std::copy(b.begin(), b.end(), d.buf.begin());
    const emulate::UnitFaults f = d.faults.on_unit(t);
    if (f.drop) {
        ++d.st.dropped;
        log_.event(t, "drop", "rs16", is_difop ? "difop" : "msop");
        return;
    }
    if (f.corrupt) {
        const size_t pos = d.faults.corrupt(d.buf.data(), d.buf.size());
        ++d.st.corrupted;
        log_.event(t, "corrupt", "rs16", is_difop ? "difop" : "msop", static_cast<int64_t>(pos));
    }
    const bool reorder = (f.reorder || d.pending_reorders > 0) && !d.held_valid;
    if (f.reorder && !reorder) ++d.pending_reorders;  // one is held: this one goes later
    if (reorder) {
        if (!f.reorder) --d.pending_reorders;
        // Held back and sent after the next datagram: the two arrive swapped.
        d.held = d.buf;
        d.held_valid = true;
        d.held_is_difop = is_difop;
        ++d.st.reordered;
        log_.event(t, "reorder", "rs16", is_difop ? "difop" : "msop");
        return;
    }
    udp_send(is_difop, d.buf);
    if (f.duplicate) {
        ++d.st.duplicated;
        log_.event(t, "dup", "rs16", is_difop ? "difop" : "msop");
        udp_send(is_difop, d.buf);
    }
    if (d.held_valid) {
        d.held_valid = false;
        udp_send(d.held_is_difop, d.held);
    }
}

int Replay::play_rs16(int64_t r, int budget) {
    if (!rs16_) return 0;
    Rs16Device& d = *rs16_;
    int n = 0;
    std::array<uint8_t, rs16::kPacketBytes> difop{};
    while (d.next < d.stream->size() && n < budget) {
        const emulate::Rs16Datagram& dg = (*d.stream)[d.next];
        const int64_t t = dg.t_ns - rec_t0_;
        // A lidar without recorded DIFOPs still reports its state once a second
        // (docs/protocols/rs16.md §4).
        if (d.synth_difop && d.next_synth_ns <= t && d.next_synth_ns <= r) {
            d.emu.make_difop(difop);
            send_rs16(true, difop, r);
            d.next_synth_ns += 1'000'000'000;
            ++n;
            continue;
        }
        if (t > r) break;
        ++d.next;
        ++n;
        if (dg.difop) {
            d.emu.on_recorded_difop(dg.payload, difop);
            send_rs16(true, difop, r);
        } else {
            send_rs16(false, dg.payload, r);
        }
    }
    if (d.next >= d.stream->size() && d.held_valid) {
        d.held_valid = false;  // nothing came after it: it goes last
        udp_send(d.held_is_difop, d.held);
    }
    return n;
}

void Replay::bench_drain() {
    std::array<drivers::UdpDatagram, 64> got{};
    for (auto* r : {bench_.msop.get(), bench_.difop.get()}) {
        if (!r) continue;
        size_t count = 0;
        while (r->receive(got, 0, &count) == IoStatus::kOk && count > 0) {
            bench_.udp_datagrams += count;
            for (size_t i = 0; i < count; ++i) bench_.udp_bytes += got[i].size;
        }
    }
    std::array<uint8_t, 4096> buf{};
    for (size_t i = 0; i < 2; ++i) {
        if (!bench_.serial[i]) continue;
        for (;;) {
            const drivers::IoResult res = bench_.serial[i]->read(buf);
            if (res.status != IoStatus::kOk) break;
            bench_.serial_bytes[i] += res.bytes;
        }
    }
}

int64_t Replay::next_event_r() const {
    int64_t best = kNoTime;
    for (const auto& d : serial_) {
        if (!d->done()) best = std::min(best, (*d->stream)[d->next].t_ns - rec_t0_);
    }
    if (rs16_ && rs16_->next < rs16_->stream->size()) {
        best = std::min(best, (*rs16_->stream)[rs16_->next].t_ns - rec_t0_);
        if (rs16_->synth_difop) best = std::min(best, rs16_->next_synth_ns);
    }
    return best;
}

std::string Replay::summary(int64_t wall_ns, int64_t r_ns) const {
    Json j;
    const double wall_s = static_cast<double>(wall_ns) * 1e-9;
    const double replay_s = static_cast<double>(std::max<int64_t>(r_ns, 0)) * 1e-9;
    j["summary"] = "rigreplay";
    j["rate_requested"] = opt_.rate;
    j["wall_s"] = wall_s;
    j["replay_s"] = replay_s;
    j["achieved_rate"] = wall_s > 0 ? replay_s / wall_s : 0.0;
    j["interrupted"] = g_stop != 0;
    j["fault_events"] = log_.events();
    if (rs16_) {
        const Rs16Stats& s = rs16_->st;
        const auto& c = rs16_->emu.counters();
        Json r;
        r["datagrams"] = s.msop + s.difop;
        r["msop"] = s.msop;
        r["difop"] = s.difop;
        r["bytes"] = s.bytes;
        r["dropped"] = s.dropped;
        r["duplicated"] = s.duplicated;
        r["reordered"] = s.reordered;
        r["corrupted"] = s.corrupted;
        r["stalled"] = s.stalled;
        r["send_errors"] = s.send_errors;
        r["ucwp_received"] = c.ucwp_received;
        r["ucwp_applied"] = c.ucwp_applied;
        r["ucwp_rejected"] = c.ucwp_rejected;
        r["ucwp_ignored"] = c.ucwp_ignored;
        r["config_answered"] = c.ucwp_applied;
        r["rpm"] = uint64_t{rs16_->emu.rpm()};
        r["recorded_left"] = static_cast<uint64_t>(rs16_->stream->size() - rs16_->next);
        j["rs16"] = r;
    }
    for (const auto& d : serial_) {
        const SerialStats& s = d->st;
        Json r;
        r["frames"] = s.frames + d->emu->frames();
        r["writes"] = s.writes;
        r["bytes"] = s.bytes;
        r["dropped"] = s.dropped;
        r["duplicated"] = s.duplicated;
        r["corrupted"] = s.corrupted;
        r["stalled"] = s.stalled;
        r["stalled_bytes"] = s.stalled_bytes;
        r["unplugged_lost"] = s.unplugged_lost;
        r["unplugs"] = s.unplugs;
        r["replugs"] = s.replugs;
        r["garbled_in_bytes"] = s.garbled_in;
        r["garbled_out_bytes"] = s.garbled_out;
        r["overflow_bytes"] = s.overflow_bytes;
        r["config_answered"] = s.answered + d->emu->answered();
        r["config_ignored"] = s.ignored + d->emu->ignored();
        r["baud_switches"] = s.baud_switches;
        r["line_baud"] = d->line_baud;
        r["recorded_left"] = static_cast<uint64_t>(d->stream->size() - d->next);
        j[d->name] = r;
    }
    if (opt_.bench) {
        Json b;
        uint64_t serial_sent = 0, serial_got = 0;
        for (const auto& d : serial_) {
            serial_sent += d->st.bytes;
            serial_got += bench_.serial_bytes[d->id == FaultDevice::kMti30 ? 0 : 1];
        }
        const uint64_t udp_sent = rs16_ ? rs16_->st.msop + rs16_->st.difop : 0;
        b["udp_sent"] = udp_sent;
        b["udp_received"] = bench_.udp_datagrams;
        b["serial_bytes_sent"] = serial_sent;
        b["serial_bytes_received"] = serial_got;
        b["lossless"] = udp_sent == bench_.udp_datagrams && serial_sent == serial_got;
        j["bench"] = b;
    }
    return json_line(j);
}

void install_stop_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
}

// Fast mode: the next event's time as soon as the start is reached, never going back;
// otherwise the wall clock since the start times the rate. -1 before the start.
int64_t Replay::replay_time(int64_t now, PlayClock* clock) const {
    if (fast_) {
        const int64_t nxt = next_event_r();
        if (now >= clock->wall0 && nxt != kNoTime) clock->r_fast = std::max(clock->r_fast, nxt);
        return now >= clock->wall0 ? clock->r_fast : -1;
    }
    return now >= clock->wall0
               ? static_cast<int64_t>(static_cast<double>(now - clock->wall0) * opt_.rate)
               : -1;
}

void Replay::play_turn(int64_t r) {
    for (auto& d : serial_) update_windows(*d, r);
    if (rs16_) update_windows(*rs16_, r);
    for (auto& d : serial_) serial_input(*d, r);
    ucwp_input(r);
    const int budget = fast_ ? kFastBatch : std::numeric_limits<int>::max();
    for (auto& d : serial_) play_serial(*d, r, budget);
    play_rs16(r, budget);
    if (opt_.bench) bench_drain();
}

bool Replay::all_played() const {
    return std::all_of(serial_.begin(), serial_.end(), [](const auto& d) { return d->done(); }) &&
           (!rs16_ || rs16_->done());
}

// Until the next piece is due or a fault window opens or closes (at most 20 ms).
int64_t Replay::sleep_ns(int64_t now, const PlayClock& clock) const {
    int64_t wait_ns = 20'000'000;
    const int64_t nxt = next_event_r();
    if (fast_ && now >= clock.wall0 && nxt != kNoTime) {
        wait_ns = 0;
    } else if (nxt != kNoTime && !fast_) {
        const int64_t r0 = std::max<int64_t>(clock.r, 0);
        int64_t edge = nxt;
        for (const auto& d : serial_) edge = std::min(edge, d->faults.next_edge_ns(r0));
        if (rs16_) edge = std::min(edge, rs16_->faults.next_edge_ns(r0));
        const int64_t due_wall =
            clock.wall0 + static_cast<int64_t>(static_cast<double>(edge) / opt_.rate);
        wait_ns = std::clamp<int64_t>(due_wall - now, 0, wait_ns);
    } else if (now < clock.wall0) {
        wait_ns = std::min(wait_ns, clock.wall0 - now);
    }
    return wait_ns;
}

// Sleeps for wait_ns or until input comes (host bytes, UCWP, the bench's receivers).
void Replay::wait_for_input(int64_t wait_ns) const {
    std::array<pollfd, 8> fds{};
    nfds_t n = 0;
    for (const auto& d : serial_)
        if (d->line->plugged()) fds[n++] = {d->line->fd(), POLLIN, 0};
    if (rs16_ && rs16_->ucwp) fds[n++] = {rs16_->ucwp->fd(), POLLIN, 0};
    if (opt_.bench) {
        for (auto* u : {bench_.msop.get(), bench_.difop.get()})
            if (u) fds[n++] = {u->fd(), POLLIN, 0};
        for (const auto& s : bench_.serial)
            if (s) fds[n++] = {s->fd(), POLLIN, 0};
    }
    const timespec ts{static_cast<time_t>(wait_ns / 1'000'000'000),
                      static_cast<long>(wait_ns % 1'000'000'000)};
    ::ppoll(fds.data(), n, &ts, nullptr);
}

// Plays until everything has been played and the linger is over, or a stop is asked for.
void Replay::play(PlayClock* clock) {
    for (;;) {
        if (g_stop) break;
        const int64_t now = drivers::mono_now_ns();
        clock->r = replay_time(now, clock);
        play_turn(clock->r);
        if (all_played()) {
            if (clock->end_wall == 0) clock->end_wall = now;
            if (now - clock->end_wall >= static_cast<int64_t>(opt_.linger_s * 1e9)) break;
        }
        wait_for_input(sleep_ns(now, *clock));
    }
}

void Replay::write_summary(const PlayClock& clock) {
    if (opt_.bench) {
        // Let the last bytes cross before counting.
        const int64_t until = drivers::mono_now_ns() + 200'000'000;
        while (drivers::mono_now_ns() < until) {
            bench_drain();
            ::usleep(5000);
        }
    }
    const int64_t end = clock.end_wall != 0 ? clock.end_wall : drivers::mono_now_ns();
    const int64_t wall = std::max<int64_t>(end - clock.wall0, 1);
    const std::string s = summary(wall, std::min<int64_t>(clock.r, rec_t1_ - rec_t0_));
    std::fprintf(stderr, "%s\n", s.c_str());
    if (!opt_.out_dir.empty()) {
        if (std::FILE* f = std::fopen((opt_.out_dir + "/summary.json").c_str(), "w")) {
            std::fprintf(f, "%s\n", s.c_str());
            std::fclose(f);
        }
    }
}

// A pty discards what the host has not read when it closes: give the host time to read.
// Written bytes reach the slave's queue asynchronously (the tty flip buffer), so "empty"
// must hold for a while before it is believed.
void Replay::close_lines() {
    const int64_t drain_until = drivers::mono_now_ns() + 1'000'000'000;
    int64_t quiet_since = drivers::mono_now_ns();
    while (drivers::mono_now_ns() < drain_until &&
           drivers::mono_now_ns() - quiet_since < 60'000'000) {
        for (auto& d : serial_)
            if (d->line->plugged() && d->line->unread_bytes() > 0)
                quiet_since = drivers::mono_now_ns();
        ::usleep(2000);
    }
    for (auto& d : serial_) d->line->unplug();  // removes the symlinks
    if (!bench_.dir.empty()) {
        std::error_code ec;
        std::filesystem::remove_all(bench_.dir, ec);
    }
}

int Replay::run() {
    std::string error;
    if (!setup(&error)) {
        std::fprintf(stderr, "rigreplay: %s\n", error.c_str());
        return kFailure;
    }
    if (!faults_have_devices(&error)) {
        std::fprintf(stderr, "rigreplay: %s\n", error.c_str());
        return kUsage;
    }
    install_stop_handlers();
    PlayClock clock;
    clock.wall0 = drivers::mono_now_ns() + static_cast<int64_t>(opt_.start_delay_s * 1e9);
    play(&clock);
    write_summary(clock);
    close_lines();
    // A stop asked for (SIGINT, SIGTERM) is a clean end: the summary's recorded_left tells.
    return kOk;
}

}  // namespace

int run_replay(const Options& opt, const Inputs& in) {
    Replay r(opt, in);
    return r.run();
}

}  // namespace tumble::rigreplay
