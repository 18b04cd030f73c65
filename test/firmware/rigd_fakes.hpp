// Fakes of the rig's three sensors over real transports, for rigd's integration tests
// (test/firmware/rigd_*_test.cpp): the IMUs behind pseudo-terminals whose slave is reached
// through a symlink (as /dev/rig/mti30 is), driven by the common/emulate device emulators;
// the RS-16 as real UDP on loopback from 127.0.0.1 (127.0.0.2 plays a foreign host); an LCM
// tap on a URL unique to the test; rigd itself in a thread (run_daemon) or as the binary.
// Everything a fake sends is recorded, so a test can compare it byte for byte with what
// rigd logged and published.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <lcm/lcm-cpp.hpp>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/rigd.hpp"
#include "drivers/mono_clock.hpp"
#include "emulate/rs16_emulator.hpp"
#include "emulate/vn100_emulator.hpp"
#include "emulate/xsens_emulator.hpp"
#include "rig/health_t.hpp"
#include "rs16/msop.hpp"
#include "vn100/vn_binary.hpp"
#include "vn100/vn_framer.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"

namespace rigd_test {

using namespace tumble;
using Bytes = std::vector<uint8_t>;
constexpr int64_t kMs = 1'000'000;
constexpr int64_t kSec = 1'000'000'000;

inline int64_t now_ns() { return drivers::mono_now_ns(); }
inline double us(int64_t ns) { return static_cast<double>(ns) / 1e3; }
inline void sleep_ns(int64_t ns) {
    if (ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(ns));
}

inline Bytes read_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return Bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

struct TempDir {
    std::filesystem::path path;
    TempDir() {
        std::string t = std::filesystem::temp_directory_path() / "rigd-it-XXXXXX";
        if (::mkdtemp(t.data())) path = t;
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

// A distinct LCM URL per test process and per test in it, so parallel ctest runs do not hear
// each other (never 7667, the rig's own port).
inline std::string unique_lcm_url() {
    static int n = 0;
    const int port = 17667 + (static_cast<int>(::getpid()) % 1000) * 8 + (n++ % 8);
    return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0";
}

// A UDP port free right now on 127.0.0.1.
inline int free_udp_port() {
    const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(s);
    return ntohs(a.sin_port);
}

// True once somebody (rigd) holds the UDP port: our own bind then fails.
inline bool wait_bound(int port, int64_t limit_ns = 3 * kSec) {
    const int64_t end = now_ns() + limit_ns;
    while (now_ns() < end) {
        const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        a.sin_port = htons(static_cast<uint16_t>(port));
        const bool taken = ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0;
        ::close(s);
        if (taken) return true;
        sleep_ns(5 * kMs);
    }
    return false;
}

// ---------------------------------------------------------------------------------------
// Serial: a pty whose slave is reached through `link`; unplug closes the master (the slave
// sees EIO, as a pulled USB adapter gives) and removes the link; replug makes a new pty.

class PtyLink {
  public:
    explicit PtyLink(std::filesystem::path link) : link_(std::move(link)) { plug(); }
    ~PtyLink() { unplug(); }
    PtyLink(const PtyLink&) = delete;
    PtyLink& operator=(const PtyLink&) = delete;

    void plug() {
        master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
            ADD_FAILURE() << "posix_openpt: " << std::strerror(errno);
            return;
        }
        std::array<char, 128> name{};
        ::ptsname_r(master_, name.data(), name.size());
        // The slave kept open by us too, so the master never sees a hang-up between rigd's
        // close and reopen (bytes written meanwhile stay queued, as on a real UART).
        slave_keep_ = ::open(name.data(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        const auto tmp = link_.string() + ".new";
        std::filesystem::remove(tmp);
        std::filesystem::create_symlink(name.data(), tmp);
        std::filesystem::rename(tmp, link_);
    }
    void unplug() {
        std::error_code ec;
        std::filesystem::remove(link_, ec);
        if (slave_keep_ >= 0) ::close(slave_keep_);
        if (master_ >= 0) ::close(master_);
        master_ = slave_keep_ = -1;
    }
    bool plugged() const { return master_ >= 0; }
    const std::filesystem::path& link() const { return link_; }

    // What the host wrote since the last call (non-blocking).
    size_t read_host(Bytes& out) {
        if (master_ < 0) return 0;
        std::array<uint8_t, 4096> buf{};
        size_t got = 0;
        for (;;) {
            const ssize_t n = ::read(master_, buf.data(), buf.size());
            if (n <= 0) break;
            out.insert(out.end(), buf.begin(), buf.begin() + n);
            got += static_cast<size_t>(n);
        }
        return got;
    }
    // Writes all of it (waits while the pty buffer is full, at most 1 s).
    bool write_all(std::span<const uint8_t> b) {
        size_t done = 0;
        const int64_t end = now_ns() + kSec;
        while (master_ >= 0 && done < b.size() && now_ns() < end) {
            const ssize_t n = ::write(master_, b.data() + done, b.size() - done);
            if (n > 0) {
                done += static_cast<size_t>(n);
                continue;
            }
            pollfd p{master_, POLLOUT, 0};
            ::poll(&p, 1, 5);
        }
        return done == b.size();
    }

  private:
    std::filesystem::path link_;
    int master_ = -1;
    int slave_keep_ = -1;
};

// ---------------------------------------------------------------------------------------
// One IMU fake: an emulator behind a pty. Output starts only once the host has written (rigd
// opened the port and began configuring): bytes written earlier would be flushed by its open.

enum class ImuKind { kXsens, kVn100 };

struct ImuFakeParams {
    ImuKind kind = ImuKind::kXsens;
    emulate::XsensEmulatorParams xsens{};
    emulate::Vn100EmulatorParams vn{};
    bool raw_mode = false;  // send raw recorded bytes as they are; ignore the host entirely
};

class ImuFake {
  public:
    ImuFake(const std::filesystem::path& link, const ImuFakeParams& p)
        : p_(p), link_(link), xs_(p.xsens), vn_(p.vn) {}

    std::string path() const { return link_.link().string(); }
    bool host_seen() const { return host_seen_; }
    const Bytes& host_bytes() const { return host_; }
    // Whole host frames with their arrival times (Xsens: the mid; VN: the sentence's first
    // byte after '$'), for the retry test.
    struct HostCommand {
        int64_t t_ns;
        uint8_t mid;
    };
    const std::vector<HostCommand>& host_commands() const { return commands_; }
    // Every sample frame sent to rigd, in order (MTData2 frames; VN-100 binary packets).
    const std::vector<Bytes>& sent() const { return sent_; }
    emulate::XsensEmulator& xsens() { return xs_; }
    bool held = false;  // true: no samples (the device still answers)
    emulate::Vn100Emulator& vn() { return vn_; }

    // Reads what rigd wrote and feeds the emulator.
    void poll_host() {
        Bytes in;
        if (link_.read_host(in) == 0) return;
        host_seen_ = true;
        host_.insert(host_.end(), in.begin(), in.end());
        note_commands(in);
        if (p_.raw_mode) return;
        if (p_.kind == ImuKind::kXsens)
            xs_.on_host_bytes(in);
        else
            vn_.on_host_bytes(in);
        flush();
    }
    // One synthetic sample (its recorded form) through the emulator.
    void sample(const Bytes& recorded, int64_t t_ns) {
        if (!host_seen_ || p_.raw_mode || held) return;
        if (p_.kind == ImuKind::kXsens)
            xs_.on_recorded_sample(recorded);
        else
            vn_.on_recorded_packet(recorded, t_ns);
        flush();
    }
    // Recorded bytes: raw mode writes them as they are; else through the emulator.
    void recorded_bytes(std::span<const uint8_t> b, int64_t t_ns) {
        if (!host_seen_) return;
        if (p_.raw_mode) {
            write_and_note(b);
            return;
        }
        if (p_.kind == ImuKind::kXsens)
            xs_.on_recorded_bytes(b);
        else
            vn_.on_recorded_bytes(b, t_ns);
        flush();
    }
    // Bytes that are not valid frames (garbage, corrupted frames): written, not recorded.
    void write_noise(std::span<const uint8_t> b) {
        if (host_seen_) link_.write_all(b);
    }
    // The device goes away; `replug` brings a fresh one (power-cycled: unconfigured).
    void unplug() {
        link_.unplug();
        host_seen_ = false;
    }
    void replug() {
        held = false;
        xs_ = emulate::XsensEmulator(p_.xsens);
        vn_ = emulate::Vn100Emulator(p_.vn);
        link_.plug();
    }

  private:
    void flush() {
        if (p_.kind == ImuKind::kXsens) {
            auto out = xs_.output();
            if (out.empty()) return;
            const Bytes copy(out.begin(), out.end());
            xs_.consume(copy.size());
            write_and_note(copy);
        } else {
            auto out = vn_.output();
            if (out.empty()) return;
            const Bytes copy(out.begin(), out.end());
            vn_.consume(copy.size());
            write_and_note(copy);
        }
    }
    void write_and_note(std::span<const uint8_t> b) {
        if (!link_.write_all(b)) ADD_FAILURE() << "pty write stalled";
        if (p_.kind == ImuKind::kXsens) {
            tumble::feed_all(xf_, b, [&](const xbus::FrameView& f) {
                if (f.mid == xbus::mid::kMtData2)
                    sent_.emplace_back(f.frame.begin(), f.frame.end());
            });
        } else {
            tumble::feed_all(vf_, b, [&](const vn100::Frame& f) {
                if (f.kind == vn100::FrameKind::kBinary)
                    sent_.emplace_back(f.bytes.begin(), f.bytes.end());
            });
        }
    }
    void note_commands(std::span<const uint8_t> in) {
        const int64_t t = now_ns();
        if (p_.kind == ImuKind::kXsens) {
            hf_.feed(in);
            xbus::FrameView f;
            while (hf_.next(f)) commands_.push_back({t, f.mid});
        } else {
            for (uint8_t c : in)
                if (c == '$') commands_.push_back({t, c});
        }
    }

    ImuFakeParams p_;
    PtyLink link_;
    emulate::XsensEmulator xs_;
    emulate::Vn100Emulator vn_;
    xbus::Framer xf_, hf_;
    vn100::Framer vf_;
    bool host_seen_ = false;
    Bytes host_;
    std::vector<HostCommand> commands_;
    std::vector<Bytes> sent_;
};

// A synthetic MTi recording at 100 Hz: counter, sample time, status, rate of turn (a slow
// tumble about z that reaches the 10.5 rad/s saturation point, so SAAVE has work),
// acceleration.
inline Bytes xsens_recorded(uint32_t i, double rate_hz) {
    xbus::MtData2 m{};
    const double t = i / rate_hz;
    m.set(xbus::Field::kPacketCounter);
    m.packet_counter = static_cast<uint16_t>(i);
    m.set(xbus::Field::kSampleTimeFine);
    m.sample_time_fine = static_cast<uint32_t>(std::lround(t * 1e4)) + 1000;
    const double wz = 11.0 * std::sin(2.0 * M_PI * 0.5 * t);
    const bool clip = std::abs(wz) > 10.5;
    m.set(xbus::Field::kStatusWord);
    m.status_word = clip ? (1u << 13) : 0u;
    m.set(xbus::Field::kRateOfTurn);
    m.r(xbus::Field::kRateOfTurn).v = {
        0.3 * std::cos(t), -0.2, clip ? std::copysign(10.5, wz) : wz};
    m.set(xbus::Field::kAcceleration);
    m.r(xbus::Field::kAcceleration).v = {0.1, 0.2 * std::sin(t), 9.81};
    Bytes out(512);
    out.resize(xbus::encode_mtdata2(m, out));
    return out;
}

// A synthetic VN-100 binary packet (TimeStartup, IMU-group accel, rate, SensSat).
inline Bytes vn_recorded(uint32_t i, double rate_hz) {
    vn100::Packet p{};
    p.sel.add(0, vn100::common::kTimeStartup);
    p.sel.add(2, vn100::imu::kAccel | vn100::imu::kAngularRate | vn100::imu::kSensSat);
    p.common.time_startup_ns =
        5'000'000'000ull + static_cast<uint64_t>(std::llround(i * 1e9 / rate_hz));
    const float t = static_cast<float>(i / rate_hz);
    p.imu.angular_rate_radps[0] = 0.5f * std::sin(t);
    p.imu.angular_rate_radps[2] = 1.0f;
    p.imu.accel_mps2[2] = -9.81f;
    Bytes out(600);
    out.resize(vn100::encode_packet(p, out));
    return out;
}

// ---------------------------------------------------------------------------------------
// The RS-16 over UDP from 127.0.0.1 (or another local address), answering UCWP through the
// emulator.

class LidarFake {
  public:
    LidarFake(int msop_port, int difop_port, const char* from = "127.0.0.1")
        : msop_port_(msop_port), difop_port_(difop_port) {
        fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        ::inet_pton(AF_INET, from, &a.sin_addr);
        if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
            ADD_FAILURE() << "bind " << from << ": " << std::strerror(errno);
        int big = 8 << 20;
        ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
    }
    ~LidarFake() { ::close(fd_); }

    // MSOP number i: header time advancing 1.332 ms a packet (10 Hz single return,
    // docs/protocols/rs16.md §2), ranges varying with i so no two packets are alike.
    static std::array<uint8_t, rs16::kPacketBytes> msop(uint32_t i) {
        rs16::MsopBuildInput in;
        in.header_utc_ns = 1'700'000'000'000'000'000 + int64_t{i} * 1'332'000;
        in.start_azimuth_cdeg = std::fmod(i * 24.0 * 40.0 / 2.0, 36000.0);
        for (size_t f = 0; f < in.range_m.size(); ++f)
            for (size_t l = 0; l < in.range_m[f].size(); ++l) {
                in.range_m[f][l] = 1.0 + 0.01 * static_cast<double>((i * 7 + f * 16 + l) % 997);
                in.intensity[f][l] = static_cast<uint8_t>((i + l) & 0xFF);
            }
        std::array<uint8_t, rs16::kPacketBytes> out{};
        rs16::encode_msop(rs16::build_msop(in), out);
        return out;
    }
    bool send_to(int port, std::span<const uint8_t> b) {
        sockaddr_in d{};
        d.sin_family = AF_INET;
        d.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        d.sin_port = htons(static_cast<uint16_t>(port));
        return ::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&d), sizeof d) ==
               static_cast<ssize_t>(b.size());
    }
    void send_msop(uint32_t i) {
        const auto p = msop(i);
        if (send_to(msop_port_, p)) msop_sent_.emplace_back(p.begin(), p.end());
    }
    void send_difop() {
        std::array<uint8_t, rs16::kPacketBytes> p{};
        emu_.make_difop(p);
        if (send_to(difop_port_, p)) difop_sent_.emplace_back(p.begin(), p.end());
    }
    const std::vector<Bytes>& msop_sent() const { return msop_sent_; }
    const std::vector<Bytes>& difop_sent() const { return difop_sent_; }

  private:
    int fd_ = -1;
    int msop_port_, difop_port_;
    emulate::Rs16Emulator emu_;
    std::vector<Bytes> msop_sent_, difop_sent_;
};

// ---------------------------------------------------------------------------------------
// The sensors paced at their nominal rates times `scale` on one thread.

struct RigFakeParams {
    double scale = 1.0;  // 1: RS-16 750 MSOP/s + 1 DIFOP/s, IMUs at imu_hz
    double imu_hz = 100.0;
    double msop_hz = 750.0;  // 10 Hz single return (rs16.md §2: 75 packets a revolution)
    bool rs16 = true;
};

class RigFake {
  public:
    RigFake(const RigFakeParams& p, LidarFake* lidar, ImuFake* mti, ImuFake* vn)
        : p_(p), lidar_(lidar), mti_(mti), vn_(vn) {}
    ~RigFake() { stop(); }

    void start() {
        run_.store(true);
        th_ = std::thread([this] { loop(); });
    }
    void stop() {
        run_.store(false);
        if (th_.joinable()) th_.join();
    }
    // Everything the thread touches is accessed through this lock by the test meanwhile.
    template <typename F>
    void with_lock(F f) {
        std::lock_guard<std::mutex> lk(mu_);
        f();
    }
    // Extra work each loop turn (faults), under the lock.
    std::function<void(int64_t)> hook;

  private:
    void loop() {
        const int64_t t0 = now_ns();
        const double s = p_.scale;
        const auto period = [&](double hz) { return static_cast<int64_t>(1e9 / (hz * s)); };
        const int64_t msop_p = period(p_.msop_hz), difop_p = period(1.0), imu_p = period(p_.imu_hz);
        int64_t next_msop = t0, next_difop = t0, next_mti = t0, next_vn = t0 + imu_p / 2;
        uint32_t i_msop = 0, i_mti = 0, i_vn = 0;
        while (run_.load()) {
            const int64_t now = now_ns();
            {
                std::lock_guard<std::mutex> lk(mu_);
                if (mti_) mti_->poll_host();
                if (vn_) vn_->poll_host();
                // The lidar talks as soon as it is powered; the IMUs once rigd has opened them.
                if (lidar_ && p_.rs16) {
                    for (int k = 0; now >= next_msop && k < 64; ++k, next_msop += msop_p)
                        lidar_->send_msop(i_msop++);
                    if (now >= next_difop) {
                        lidar_->send_difop();
                        next_difop += difop_p;
                    }
                }
                for (; mti_ && now >= next_mti; next_mti += imu_p)
                    if (mti_->host_seen()) mti_->sample(xsens_recorded(i_mti++, p_.imu_hz), now);
                for (; vn_ && now >= next_vn; next_vn += imu_p)
                    if (vn_->host_seen()) vn_->sample(vn_recorded(i_vn++, p_.imu_hz), now);
                if (hook) hook(now);
            }
            int64_t next = std::min({next_mti, next_vn, now + kMs});
            if (lidar_ && p_.rs16) next = std::min(next, next_msop);
            sleep_ns(next - now_ns());
        }
    }

    RigFakeParams p_;
    LidarFake* lidar_;
    ImuFake* mti_;
    ImuFake* vn_;
    std::atomic<bool> run_{false};
    std::mutex mu_;
    std::thread th_;
};

// ---------------------------------------------------------------------------------------
// LCM: every message on every channel, with the tap's receive time.

struct TapMessage {
    std::string channel;
    Bytes data;
    int64_t mono_ns;
};

class LcmTap {
  public:
    explicit LcmTap(const std::string& url) : lcm_(url + "&recv_buf_size=16777216") {
        EXPECT_TRUE(lcm_.good()) << url;
        // LCM queues at most 30 messages per subscription by default and drops the rest when
        // the handler falls behind (the loss at 10x was there, not in the kernel): unlimited.
        lcm::Subscription* sub = lcm_.subscribeFunction(".*", &LcmTap::on_message, this);
        if (sub != nullptr) sub->setQueueCapacity(0);
        th_ = std::thread([this] {
            while (run_.load()) lcm_.handleTimeout(20);
        });
    }
    ~LcmTap() { stop(); }
    void stop() {
        run_.store(false);
        if (th_.joinable()) th_.join();
    }
    std::vector<TapMessage> take(const std::string& channel) {
        std::lock_guard<std::mutex> lk(mu_);
        std::vector<TapMessage> out;
        for (const auto& m : msgs_)
            if (m.channel == channel) out.push_back(m);
        return out;
    }
    template <typename Msg>
    std::vector<Msg> decoded(const std::string& channel) {
        std::vector<Msg> out;
        for (const auto& m : take(channel)) {
            Msg x{};
            if (x.decode(m.data.data(), 0, static_cast<int>(m.data.size())) > 0) out.push_back(x);
        }
        return out;
    }
    // Waits until pred(messages on channel) holds.
    template <typename Msg, typename Pred>
    bool wait_for(const std::string& channel, Pred pred, int64_t limit_ns) {
        const int64_t end = now_ns() + limit_ns;
        while (now_ns() < end) {
            for (const auto& m : decoded<Msg>(channel))
                if (pred(m)) return true;
            sleep_ns(20 * kMs);
        }
        return false;
    }

  private:
    static void on_message(const lcm::ReceiveBuffer* rb, const std::string& channel, LcmTap* self) {
        const auto* d = static_cast<const uint8_t*>(rb->data);
        std::lock_guard<std::mutex> lk(self->mu_);
        self->msgs_.push_back({channel, Bytes(d, d + rb->data_size), now_ns()});
    }

    lcm::LCM lcm_;
    std::atomic<bool> run_{true};
    std::mutex mu_;
    std::vector<TapMessage> msgs_;
    std::thread th_;
};

// Waits until rigd has published at least `n` messages on `channel`: under emulation or load
// it may run well behind the fakes, and a test that stops it early would see a loss that is
// not there.
inline bool wait_published(LcmTap& tap,
                           const std::string& channel,
                           size_t n,
                           int64_t limit_ns = 10 * kSec) {
    const int64_t end = now_ns() + limit_ns;
    while (tap.take(channel).size() < n) {
        if (now_ns() > end) return false;
        sleep_ns(20 * kMs);
    }
    return true;
}

// ---------------------------------------------------------------------------------------
// rigd's own log, read back.

struct LogEvent {
    std::string channel;
    Bytes data;
    int64_t timestamp_us;
};

inline std::vector<LogEvent> read_log(const std::string& file, bool* whole = nullptr) {
    std::vector<LogEvent> out;
    lcm::LogFile f(file, "r");
    if (!f.good()) return out;
    while (const lcm::LogEvent* e = f.readNextEvent()) {
        const auto* d = static_cast<const uint8_t*>(e->data);
        out.push_back({e->channel, Bytes(d, d + e->datalen), e->timestamp});
    }
    if (whole) {
        // Every byte of the file was consumed by whole events.
        FILE* fp = f.getFilePtr();
        const long at = std::ftell(fp);
        std::fseek(fp, 0, SEEK_END);
        *whole = at == std::ftell(fp);
    }
    return out;
}

// All rigd log files in `dir`, oldest first, concatenated.
inline std::vector<LogEvent> read_log_dir(const std::filesystem::path& dir) {
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().extension() == ".lcm") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::vector<LogEvent> all;
    for (const auto& f : files) {
        auto ev = read_log(f);
        all.insert(
            all.end(), std::make_move_iterator(ev.begin()), std::make_move_iterator(ev.end()));
    }
    return all;
}

template <typename Msg>
std::vector<Msg> decode_events(const std::vector<LogEvent>& events, const std::string& channel) {
    std::vector<Msg> out;
    for (const auto& e : events) {
        if (e.channel != channel) continue;
        Msg m{};
        if (m.decode(e.data.data(), 0, static_cast<int>(e.data.size())) > 0) out.push_back(m);
    }
    return out;
}

// ---------------------------------------------------------------------------------------
// rigd in a thread of the test process.

class DaemonThread {
  public:
    // fifo_priority > 0: the daemon's thread asks SCHED_FIFO at it first, as the deployed
    // unit gives rigd (CPUSchedulingPolicy=fifo); realtime() says whether it got it.
    void start(const rigd::RigdConfig& cfg,
               const rigd::RunOptions& opt = {},
               int fifo_priority = 0) {
        cfg_ = cfg;
        th_ = std::thread([this, opt, fifo_priority] {
            if (fifo_priority > 0) {
                sched_param sp{};
                sp.sched_priority = fifo_priority;
                realtime_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
            }
            started_.store(true);
            rc_ = rigd::run_daemon(cfg_, opt, stop_, &stats_);
        });
        while (!started_.load()) std::this_thread::yield();
    }
    bool realtime() const { return realtime_; }
    int stop() {
        stop_.store(true);
        if (th_.joinable()) th_.join();
        return rc_;
    }
    ~DaemonThread() { stop(); }
    const rigd::RunStats& stats() const { return stats_; }

  private:
    rigd::RigdConfig cfg_;
    std::atomic<bool> stop_{false}, started_{false};
    std::thread th_;
    rigd::RunStats stats_;
    int rc_ = -1;
    bool realtime_ = false;
};

// A config for the fakes: loopback addresses, free ports, ptys, a unique LCM URL, fast
// health, short retry and back-off times.
struct TestRig {
    TempDir dir;
    int msop_port = free_udp_port();
    int difop_port = free_udp_port();
    int ucwp_port = free_udp_port();
    std::string lcm_url = unique_lcm_url();
    std::filesystem::path log_dir = dir.path / "log";
    std::filesystem::path mti_link = dir.path / "mti30";
    std::filesystem::path vn_link = dir.path / "vn100";

    TestRig() { std::filesystem::create_directories(log_dir); }

    rigd::RigdConfig config(bool rs16, bool mti, bool vn) const {
        rigd::RigdConfig c;
        c.rs16.enabled = rs16;
        c.rs16.lidar_address = "127.0.0.1";
        c.rs16.bind_address = "127.0.0.1";
        c.rs16.msop_port = msop_port;
        c.rs16.difop_port = difop_port;
        c.rs16.ucwp_port = ucwp_port;
        c.mti30.enabled = mti;
        c.mti30.device = mti_link;
        c.vn100.enabled = vn;
        c.vn100.device = vn_link;
        for (auto* d : {&c.mti30, &c.vn100}) {
            d->retry_period_s = 0.05;
            d->backoff_max_s = 0.4;
        }
        c.lcm.url = lcm_url;
        c.log.dir = log_dir;
        c.log.sync_period_s = 0.1;
        c.can.enabled = false;
        c.watchdog.enabled = false;
        c.health_period_s = 0.2;
        return c;
    }
};

inline const rig::device_health_t* find_device(const rig::health_t& h, const std::string& name) {
    for (const auto& d : h.devices)
        if (d.name == name) return &d;
    return nullptr;
}

}  // namespace rigd_test
