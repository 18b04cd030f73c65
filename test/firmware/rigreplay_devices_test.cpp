// The real rigreplay binary against rigd's real device state machines over real transports:
// the fake MTi-30 and VN-100 behind pseudo-terminals, opened through SerialPort and configured
// by Mti30Device / Vn100Device; the fake RS-16 over loopback UDP into UdpReceiver and
// Rs16Device, answering a UCWP. Each fault is checked against what arrived and the summary.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "capture/serial_capture.hpp"
#include "devices/mti30/mti30_device.hpp"
#include "devices/rs16/rs16_device.hpp"
#include "devices/vn100/vn100_device.hpp"
#include "drivers/mono_clock.hpp"
#include "drivers/serial_port.hpp"
#include "drivers/udp_socket.hpp"
#include "pcap/pcap.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "vn100/vn_binary.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

extern char** environ;

namespace {

using namespace tumble;
using drivers::IoStatus;
using drivers::mono_now_ns;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kT0 = 1000LL * 1'000'000'000LL;  // recorded clock origin (rigsim's)
const std::string kBinary = TUMBLE_BINARY_DIR "/tools/rigreplay/rigreplay";

std::vector<uint8_t> read_bytes(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void write_bytes(const std::string& p, const std::vector<uint8_t>& b) {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// A small run folder made with the encoders: 100 Hz IMUs, RS-16 at its real packet rate.
struct RunFolder {
    std::string dir;
    std::vector<std::vector<uint8_t>> msop;  // as recorded, in order
    explicit RunFolder(double seconds, uint16_t difop_rpm = 600) {
        char tmpl[] = "/tmp/rigreplay-test-XXXXXX";
        dir = ::mkdtemp(tmpl);
        const int n_imu = static_cast<int>(seconds * 100);
        capture::Writer mti, vn;
        for (int i = 0; i < n_imu; ++i) {
            const int64_t t = kT0 + i * 10 * kMs;
            xbus::MtData2 m{};
            m.set(xbus::Field::kPacketCounter);
            m.packet_counter = static_cast<uint16_t>(i);
            m.set(xbus::Field::kSampleTimeFine);
            m.sample_time_fine = static_cast<uint32_t>(i * 100);
            m.set(xbus::Field::kStatusWord);
            m.set(xbus::Field::kRateOfTurn);
            m.r(xbus::Field::kRateOfTurn).v = {0.1, -0.2, 0.01 * i};
            m.set(xbus::Field::kAcceleration);
            m.r(xbus::Field::kAcceleration).v = {0.0, 0.0, 9.81};
            std::array<uint8_t, 512> pay{}, fr{};
            const size_t np = xbus::encode_mtdata2(m, pay);
            const size_t nf =
                xbus::encode_frame(xbus::mid::kMtData2, std::span(pay.data(), np), fr);
            mti.append(t + 400'000, std::span(fr.data(), nf));
            vn100::Packet pk{};
            pk.sel.add(0, vn100::common::kTimeStartup);
            pk.sel.add(2, vn100::imu::kAccel | vn100::imu::kAngularRate | vn100::imu::kSensSat);
            pk.common.time_startup_ns = static_cast<uint64_t>(1'000'000'000LL + i * 10 * kMs);
            pk.imu.accel_mps2[2] = 9.81f;
            std::array<uint8_t, 700> vb{};
            const size_t nv = vn100::encode_packet(pk, vb);
            vn.append(t + 300'000, std::span(vb.data(), nv));
        }
        write_bytes(dir + "/mti30.cap", mti.bytes());
        write_bytes(dir + "/vn100.cap", vn.bytes());
        pcap::Writer pw;
        const int n_msop = static_cast<int>(seconds * 1e6 / 1332);
        int next_difop = 0;
        for (int i = 0; i < n_msop; ++i) {
            const int64_t t = kT0 + static_cast<int64_t>(i) * 1'332'000;
            std::array<uint8_t, rs16::kPacketBytes> buf{};
            pcap::UdpFrameSpec spec;
            if (t >= kT0 + next_difop * 1'000'000'000LL) {
                rs16::Difop d;
                d.mot_spd_rpm = difop_rpm;
                d.bot_frm = {0x08, 0x02, 0x09, 0, 0};
                rs16::encode_difop(d, buf);
                spec.src_port = spec.dst_port = 7788;
                pw.append_udp(t, spec, buf);
                ++next_difop;
            }
            rs16::MsopBuildInput in;
            in.header_utc_ns = rs16::kYmdMinUtcNs + static_cast<int64_t>(i) * 1'332'000;
            in.start_azimuth_cdeg = (i * 480) % 36000;
            in.range_m[0][0] = 1.0 + 0.001 * i;
            rs16::encode_msop(rs16::build_msop(in), buf);
            spec.src_port = spec.dst_port = 6699;
            pw.append_udp(t, spec, buf);
            msop.emplace_back(buf.begin(), buf.end());
        }
        write_bytes(dir + "/rs16.pcap", pw.bytes());
    }
    ~RunFolder() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
};

// rigreplay as a child process; stderr kept in a file for the summary.
struct Replayer {
    pid_t pid = -1;
    std::string err_path;
    explicit Replayer(const std::vector<std::string>& args, const std::string& dir) {
        err_path = dir + "/stderr.txt";
        std::vector<std::string> all = {kBinary};
        all.insert(all.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (auto& a : all) argv.push_back(a.data());
        argv.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        posix_spawn_file_actions_addopen(
            &fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        EXPECT_TRUE(std::filesystem::exists(kBinary)) << "build the rigreplay target first";
        EXPECT_EQ(posix_spawn(&pid, kBinary.c_str(), &fa, nullptr, argv.data(), environ), 0);
        posix_spawn_file_actions_destroy(&fa);
    }
    int wait() {
        int status = 0;
        ::waitpid(pid, &status, 0);
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    ~Replayer() {
        if (pid > 0) {
            ::kill(pid, SIGINT);
            wait();
        }
    }
    std::string summary() const {
        std::ifstream f(err_path);
        std::string line, last;
        while (std::getline(f, line))
            if (line.rfind("{\"summary\"", 0) == 0) last = line;
        return last;
    }
};

// A number from the summary: `key` inside the object of `device` ("" for the top level).
// The first number named `key` in the summary object (depth first, in the order written),
// under `device` when one is named; -1 when there is none.
double find_number(const nlohmann::ordered_json& j, const std::string& key) {
    if (!j.is_object()) return -1;
    for (const auto& [k, v] : j.items()) {
        if (k == key && v.is_number()) return v.get<double>();
        const double x = find_number(v, key);
        if (x != -1) return x;
    }
    return -1;
}

double field(const std::string& s, const std::string& device, const std::string& key) {
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(s, nullptr, false);
    if (j.is_discarded()) return -1;
    if (device.empty()) return find_number(j, key);
    return j.contains(device) ? find_number(j[device], key) : -1;
}

bool wait_for_path(const std::string& p, int64_t limit_ns = 3000 * kMs) {
    const int64_t end = mono_now_ns() + limit_ns;
    struct stat sb {};
    while (mono_now_ns() < end) {
        if (::lstat(p.c_str(), &sb) == 0) return true;
        ::usleep(10000);
    }
    return false;
}

// rigd's side of a serial IMU: SerialPort + a device state machine.
template <typename Device, typename IoBase, typename Params, typename Sample>
struct SerialHost : IoBase {
    drivers::SerialPort port;
    Device dev;
    uint64_t samples = 0;
    bool was_open = false;
    SerialHost(const std::string& path, const Params& p)
        : port(drivers::SerialConfig{.path = path,
                                     .baud_bps = p.initial_baud_bps,
                                     .reopen_initial_ns = 50 * kMs,
                                     .reopen_max_ns = 200 * kMs}),
          dev(p, *this) {}
    bool write(std::span<const uint8_t> b) override {
        return port.write_until(b, mono_now_ns() + 100 * kMs).status == IoStatus::kOk;
    }
    bool set_baud(uint32_t bps) override { return port.set_baud(bps) == IoStatus::kOk; }
    void on_sample(const Sample&) override { ++samples; }
    // One turn of rigd's loop for this device.
    void step() {
        const int64_t now = mono_now_ns();
        if (!port.is_open()) {
            if (was_open) {
                dev.on_lost(now);
                was_open = false;
            }
            if (port.service(now) == IoStatus::kOk) {
                was_open = true;
                dev.on_open(now);
            }
            dev.tick(now);
            return;
        }
        std::array<uint8_t, 2048> buf{};
        const drivers::IoResult r = port.read(buf, 2);
        if (r.status == IoStatus::kOk) dev.on_bytes(std::span(buf.data(), r.bytes), now, now);
        dev.tick(mono_now_ns());
    }
};
using MtiHost =
    SerialHost<devices::Mti30Device, devices::Mti30Io, devices::Mti30Params, devices::Mti30Sample>;
using VnHost =
    SerialHost<devices::Vn100Device, devices::Vn100Io, devices::Vn100Params, devices::Vn100Sample>;

template <typename F>
void run_for(int64_t ns, F&& step) {
    const int64_t end = mono_now_ns() + ns;
    while (mono_now_ns() < end) step();
}

TEST(RigreplayDevices, ImusAreConfiguredThroughPtysIncludingTheBaudSwitch) {
    RunFolder run(4.0);
    const std::string mti_link = run.dir + "/mti30", vn_link = run.dir + "/vn100";
    Replayer rr({run.dir,
                 "--no-rs16",
                 "--mti30-link",
                 mti_link,
                 "--vn100-link",
                 vn_link,
                 "--start-delay",
                 "1.5",
                 "--quiet"},
                run.dir);
    ASSERT_TRUE(wait_for_path(mti_link) && wait_for_path(vn_link));
    // No data flows in the start delay: a long stale limit keeps the first configuration.
    MtiHost mti(mti_link, {.rate_hz = 100.0, .baud_bps = 460800, .stale_ns = 10'000'000'000});
    VnHost vn(vn_link, {.rate_hz = 100.0, .baud_bps = 230400, .stale_ns = 10'000'000'000});
    uint64_t mti_at_start = 0, vn_at_start = 0;
    run_for(6000 * kMs, [&] {
        mti.step();
        vn.step();
        if (mti_at_start == 0 && mti.dev.state() == devices::Mti30State::kStreaming)
            mti_at_start = mti.samples + 1;
        if (vn_at_start == 0 && vn.dev.state() == devices::Vn100State::kStreaming)
            vn_at_start = vn.samples + 1;
    });
    EXPECT_EQ(rr.wait(), 0);
    const std::string s = rr.summary();
    // Both configured during the start delay, then streamed all 400 recorded samples at 100 Hz
    // in the format asked (the host's decoder counted them).
    EXPECT_EQ(mti.dev.counters().configured, 1u);
    EXPECT_EQ(mti.port.baud_bps(), 460800u);
    EXPECT_EQ(field(s, "mti30", "line_baud"), 460800);
    EXPECT_EQ(field(s, "mti30", "baud_switches"), 1);
    EXPECT_EQ(mti.dev.counters().samples, 400u);
    EXPECT_EQ(mti.dev.counters().missing, 0u);
    EXPECT_EQ(vn.dev.counters().configured, 1u);
    EXPECT_EQ(vn.port.baud_bps(), 230400u);
    EXPECT_EQ(field(s, "vn100", "line_baud"), 230400);
    EXPECT_EQ(vn.dev.counters().samples, 400u);
    EXPECT_GT(field(s, "mti30", "config_answered"), 4);
    EXPECT_GT(field(s, "vn100", "config_answered"), 4);
    EXPECT_EQ(field(s, "mti30", "frames"), 400);
}

TEST(RigreplayDevices, AHostAtTheWrongBaudSeesGarbleOnly) {
    RunFolder run(1.0);
    const std::string link = run.dir + "/mti30";
    Replayer rr({run.dir, "--no-rs16", "--mti30-link", link, "--start-delay", "0.5", "--quiet"},
                run.dir);
    ASSERT_TRUE(wait_for_path(link));
    drivers::SerialPort port({.path = link, .baud_bps = 230400});
    ASSERT_EQ(port.open(), IoStatus::kOk);
    xbus::Framer framer;
    uint64_t bytes = 0, frames = 0;
    run_for(2000 * kMs, [&] {
        std::array<uint8_t, 1024> buf{};
        const auto r = port.read(buf, 5);
        if (r.status != IoStatus::kOk) return;
        bytes += r.bytes;
        framer.feed(std::span(buf.data(), r.bytes));
        xbus::FrameView f;
        while (framer.next(f)) ++frames;
    });
    EXPECT_EQ(rr.wait(), 0);
    EXPECT_EQ(frames, 0u);
    EXPECT_GT(bytes, 0u);
    EXPECT_EQ(field(rr.summary(), "mti30", "garbled_out_bytes"), static_cast<double>(bytes));
}

// A free UDP port on loopback (bound once and released: the replay binds it next).
drivers::UdpReceiverConfig loopback_rx(const std::string& source) {
    drivers::UdpReceiverConfig c;
    c.bind_address = "127.0.0.1";
    c.port = 0;
    c.source_address = source;
    return c;
}
drivers::UdpSenderConfig loopback_tx(const std::string& to, uint16_t port) {
    drivers::UdpSenderConfig c;
    c.dest_address = to;
    c.dest_port = port;
    return c;
}

uint16_t free_port() {
    drivers::UdpReceiver r(loopback_rx(""));
    EXPECT_EQ(r.open(), IoStatus::kOk);
    return r.bound_port();
}

struct LidarHost : devices::Rs16Io {
    drivers::UdpReceiver msop, difop;
    drivers::UdpSender ucwp;
    devices::Rs16Device dev;
    std::vector<std::vector<uint8_t>> got;
    LidarHost(const std::string& source, uint16_t ucwp_port, uint16_t rpm)
        : msop(loopback_rx(source)),
          difop(loopback_rx(source)),
          ucwp(loopback_tx(source.empty() ? "127.0.0.1" : source, ucwp_port)),
          dev({.rpm = rpm, .retry = {.tries_per_step = 5, .retry_period_ns = 1500 * kMs}}, *this) {
        EXPECT_EQ(msop.open(), IoStatus::kOk);
        EXPECT_EQ(difop.open(), IoStatus::kOk);
        EXPECT_EQ(ucwp.open(), IoStatus::kOk);
    }
    bool send_ucwp(std::span<const uint8_t> p) override {
        return ucwp.send(p).status == IoStatus::kOk;
    }
    void step() {
        std::array<drivers::UdpDatagram, 64> d{};
        size_t n = 0;
        if (msop.receive(d, 2, &n) == IoStatus::kOk)
            for (size_t i = 0; i < n; ++i) {
                dev.on_msop({d[i].data, d[i].size}, mono_now_ns());
                got.emplace_back(d[i].data, d[i].data + d[i].size);
            }
        if (difop.receive(d, 0, &n) == IoStatus::kOk)
            for (size_t i = 0; i < n; ++i) dev.on_difop({d[i].data, d[i].size}, mono_now_ns());
        dev.tick(mono_now_ns());
    }
    std::vector<std::string> args(uint16_t ucwp_port) const {
        return {"--msop-port",
                std::to_string(msop.bound_port()),
                "--difop-port",
                std::to_string(difop.bound_port()),
                "--ucwp-port",
                std::to_string(ucwp_port)};
    }
};

TEST(RigreplayDevices, AUcwpRpmChangeShowsInDifopAndTheSourceAddressIsTheOneAsked) {
    RunFolder run(3.5);
    const uint16_t ucwp_port = free_port();
    LidarHost host("127.0.0.2", ucwp_port, 1200);
    std::vector<std::string> args = {run.dir, "--quiet", "--rs16-src", "127.0.0.2"};
    for (auto& a : host.args(ucwp_port)) args.push_back(a);
    Replayer rr(args, run.dir);
    run_for(4500 * kMs, [&] { host.step(); });
    EXPECT_EQ(rr.wait(), 0);
    const std::string s = rr.summary();
    ASSERT_TRUE(host.dev.last_difop().has_value());
    EXPECT_EQ(host.dev.last_difop()->mot_spd_rpm, 1200);  // recorded 600, set by UCWP
    // Verified through DIFOP (the run has ended since, so the stream may be stale by now).
    EXPECT_EQ(host.dev.counters().rpm_failures, 0u);
    EXPECT_NE(host.dev.state(), devices::Rs16State::kSetRpm) << to_string(host.dev.state());
    EXPECT_GE(field(s, "rs16", "ucwp_applied"), 1);
    EXPECT_EQ(field(s, "rs16", "rpm"), 1200);
    // Every datagram came from 127.0.0.2: the filter refused none, and all MSOP arrived.
    EXPECT_EQ(host.msop.counters().foreign_source, 0u);
    EXPECT_EQ(host.got.size(), run.msop.size());
    EXPECT_EQ(host.dev.counters().missing, 0u);
}

TEST(RigreplayDevices, AForeignSourceIsFilteredByTheReceiver) {
    RunFolder run(0.5);
    LidarHost host("127.0.0.1", 0, 600);
    std::vector<std::string> args = {run.dir, "--quiet", "--rs16-src", "127.0.0.2"};
    for (auto& a : host.args(0)) args.push_back(a);
    Replayer rr(args, run.dir);
    run_for(1200 * kMs, [&] { host.step(); });
    EXPECT_EQ(rr.wait(), 0);
    EXPECT_EQ(host.got.size(), 0u);
    EXPECT_EQ(host.msop.counters().foreign_source, run.msop.size());
}

TEST(RigreplayDevices, UdpFaultsDoWhatTheySayAndTheCountsMatch) {
    RunFolder run(1.5);
    LidarHost host("", 0, 600);
    std::vector<std::string> args = {run.dir,
                                     "--quiet",
                                     "--rate",
                                     "2",
                                     "--fault",
                                     "drop:rs16:at=0.2s:count=5",
                                     "--fault",
                                     "dup:rs16:at=0.4s:count=3",
                                     "--fault",
                                     "reorder:rs16:at=0.6s:count=2",
                                     "--fault",
                                     "corrupt:rs16:at=0.8s:count=4",
                                     "--fault-log",
                                     run.dir + "/faults.jsonl"};
    for (auto& a : host.args(0)) args.push_back(a);
    Replayer rr(args, run.dir);
    run_for(1500 * kMs, [&] { host.step(); });
    EXPECT_EQ(rr.wait(), 0);
    const std::string s = rr.summary();
    EXPECT_EQ(field(s, "rs16", "dropped"), 5);
    EXPECT_EQ(field(s, "rs16", "duplicated"), 3);
    EXPECT_EQ(field(s, "rs16", "reordered"), 2);
    EXPECT_EQ(field(s, "rs16", "corrupted"), 4);
    // The windows fall on MSOP (the DIFOPs are at whole seconds), so MSOP carries them all.
    EXPECT_EQ(host.got.size(), run.msop.size() - 5 + 3);
    std::set<std::vector<uint8_t>> recorded(run.msop.begin(), run.msop.end());
    const auto foreign = std::count_if(
        host.got.begin(), host.got.end(), [&](const auto& g) { return !recorded.contains(g); });
    EXPECT_EQ(foreign, 4);  // each corrupted datagram differs from every recorded one
    EXPECT_EQ(host.dev.counters().duplicates, 3u);
    EXPECT_EQ(host.dev.counters().reorders, 2u);
    // 14 lines in the log: one per faulted datagram.
    std::ifstream log(run.dir + "/faults.jsonl");
    EXPECT_EQ(
        std::count(std::istreambuf_iterator<char>(log), std::istreambuf_iterator<char>(), '\n'),
        14);
}

TEST(RigreplayDevices, UnplugRemovesTheLinkAndTheSerialPortReopensWhenItReturns) {
    RunFolder run(4.0);
    const std::string link = run.dir + "/mti30";
    Replayer rr({run.dir,
                 "--no-rs16",
                 "--mti30-link",
                 link,
                 "--start-delay",
                 "1",
                 "--quiet",
                 "--fault",
                 "unplug:mti30:at=1s:for=1s"},
                run.dir);
    ASSERT_TRUE(wait_for_path(link));
    MtiHost mti(link, {.rate_hz = 100.0, .stale_ns = 10'000'000'000});
    bool seen_gone = false, seen_back = false;
    run_for(5500 * kMs, [&] {
        mti.step();
        struct stat sb {};
        const bool there = ::lstat(link.c_str(), &sb) == 0;
        seen_gone |= !there;
        seen_back |= seen_gone && there;
    });
    EXPECT_EQ(rr.wait(), 0);
    const std::string s = rr.summary();
    EXPECT_TRUE(seen_gone);
    EXPECT_TRUE(seen_back);
    EXPECT_GE(mti.port.counters().losses, 1u);
    EXPECT_GE(mti.port.counters().reopens, 1u);
    EXPECT_EQ(mti.dev.counters().configured, 2u);  // once before, once after the replug
    EXPECT_EQ(field(s, "mti30", "unplugs"), 1);
    EXPECT_EQ(field(s, "mti30", "replugs"), 1);
    EXPECT_NEAR(field(s, "mti30", "unplugged_lost"), 100, 1);  // 1 s at 100 Hz, edge ±1
}

TEST(RigreplayDevices, MuteAnswersNothingAndStallStopsTheStream) {
    RunFolder run(3.0);
    const std::string mti_link = run.dir + "/mti30", vn_link = run.dir + "/vn100";
    Replayer rr({run.dir,
                 "--no-rs16",
                 "--mti30-link",
                 mti_link,
                 "--vn100-link",
                 vn_link,
                 "--start-delay",
                 "1",
                 "--quiet",
                 "--fault",
                 "mute:vn100",
                 "--fault",
                 "stall:mti30:at=1.5s:for=0.5s",
                 "--fault",
                 "corrupt:mti30:at=0.5s:count=3"},
                run.dir);
    ASSERT_TRUE(wait_for_path(mti_link) && wait_for_path(vn_link));
    MtiHost mti(mti_link, {.rate_hz = 100.0, .stale_ns = 300'000'000});
    VnHost vn(vn_link, {.rate_hz = 100.0});
    // The device resets its framer (and its counters) when it reconfigures: keep the peak.
    uint64_t bad_peak = 0;
    run_for(4500 * kMs, [&] {
        mti.step();
        vn.step();
        const FramerCounters& fc = mti.dev.framer_counters();
        bad_peak = std::max(bad_peak, fc.checksum_errors + fc.length_errors + fc.resync_bytes);
    });
    EXPECT_EQ(rr.wait(), 0);
    const std::string s = rr.summary();
    EXPECT_EQ(vn.dev.counters().configured, 0u);
    EXPECT_GE(vn.dev.counters().config_failures, 1u);
    EXPECT_EQ(field(s, "vn100", "config_answered"), 0);
    EXPECT_GT(field(s, "vn100", "config_ignored"), 0);
    EXPECT_NEAR(field(s, "mti30", "stalled"), 50, 1);  // 0.5 s at 100 Hz, edge ±1
    EXPECT_GE(mti.dev.counters().stale, 1u);
    EXPECT_EQ(field(s, "mti30", "corrupted"), 3);
    // A corrupted frame fails its checksum or its length, or loses its preamble: either way
    // the host's framer throws it away and the packet counter shows the hole.
    EXPECT_GE(bad_peak, 3u);
    EXPECT_GE(mti.dev.counters().missing, 1u);
}

// The real captures (test/data/imu) through the ptys arrive byte-exact when not reconfigured.
void expect_byte_exact(const std::string& file,
                       const std::string& dev,
                       uint32_t baud,
                       const std::string& rate) {
    const std::vector<uint8_t> want = read_bytes(file);
    ASSERT_FALSE(want.empty());
    char tmpl[] = "/tmp/rigreplay-raw-XXXXXX";
    const std::string dir = ::mkdtemp(tmpl);
    const std::string link = dir + "/" + dev;
    Replayer rr({"--" + dev + "-raw",
                 file,
                 "--" + dev + "-link",
                 link,
                 "--" + dev + "-baud",
                 std::to_string(baud),
                 "--rate",
                 rate,
                 "--start-delay",
                 "0.5",
                 "--quiet"},
                dir);
    ASSERT_TRUE(wait_for_path(link));
    drivers::SerialPort port({.path = link, .baud_bps = baud});
    ASSERT_EQ(port.open(), IoStatus::kOk);
    std::vector<uint8_t> got;
    run_for(2500 * kMs, [&] {
        std::array<uint8_t, 4096> buf{};
        const auto r = port.read(buf, 5);
        if (r.status == IoStatus::kOk)
            got.insert(got.end(), buf.begin(), buf.begin() + static_cast<long>(r.bytes));
    });
    EXPECT_EQ(rr.wait(), 0);
    EXPECT_EQ(got.size(), want.size()) << rr.summary();
    const auto mm = std::mismatch(got.begin(), got.end(), want.begin(), want.end());
    EXPECT_TRUE(got == want) << "first difference at byte " << (mm.first - got.begin());
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
}

TEST(RigreplayDevices, RealXsensCapturesArriveByteExact) {
    expect_byte_exact(
        TUMBLE_TEST_DATA "/imu/xsens-mtig710-float32/output.bin", "mti30", 115200, "2");
    expect_byte_exact(
        TUMBLE_TEST_DATA "/imu/xsens-mtig710-fp1220/output.bin", "mti30", 115200, "2");
}

TEST(RigreplayDevices, RealVn100FieldLogArrivesByteExactLoggerTextAndAll) {
    // 99 packets at the log's 10 Hz are 9.9 s: played at 10x. 57600 baud as recorded.
    expect_byte_exact(TUMBLE_TEST_DATA "/imu/vn100-field-log/F00294", "vn100", 57600, "10");
}

}  // namespace
