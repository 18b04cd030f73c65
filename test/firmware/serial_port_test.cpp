// firmware/drivers/serial_port over real pseudo-terminals: the driver opens the slave through
// a symlink (as /dev/serial/by-id links are), the test plays the device on the master side.
#include "drivers/serial_port.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "drivers/backoff.hpp"
#include "drivers/mono_clock.hpp"

namespace {

using tumble::drivers::Backoff;
using tumble::drivers::IoStatus;
using tumble::drivers::mono_now_ns;
using tumble::drivers::SerialConfig;
using tumble::drivers::SerialPort;

constexpr int64_t kMs = 1'000'000;

// A pty pair: the master is the fake device, the slave's path goes to the driver.
struct Pty {
    int master = -1;
    std::string slave_path;

    Pty() {
        master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
        EXPECT_GE(master, 0);
        EXPECT_EQ(::grantpt(master), 0);
        EXPECT_EQ(::unlockpt(master), 0);
        std::array<char, 128> name{};
        EXPECT_EQ(::ptsname_r(master, name.data(), name.size()), 0);
        slave_path = name.data();
    }
    ~Pty() { close(); }
    void close() {
        if (master >= 0) {
            ::close(master);
            master = -1;
        }
    }
    // Writes everything (the master is non-blocking).
    void write_all(const std::vector<uint8_t>& bytes) const {
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(master, bytes.data() + done, bytes.size() - done);
            if (n > 0) {
                done += static_cast<std::size_t>(n);
            } else {
                ASSERT_EQ(errno, EAGAIN);
                pollfd p{master, POLLOUT, 0};
                ::poll(&p, 1, 100);
            }
        }
    }
    // Reads `count` bytes from the master within the time limit.
    std::vector<uint8_t> read_n(std::size_t count, int64_t limit_ns = 2000 * kMs) const {
        std::vector<uint8_t> out;
        const int64_t deadline = mono_now_ns() + limit_ns;
        while (out.size() < count && mono_now_ns() < deadline) {
            pollfd p{master, POLLIN, 0};
            if (::poll(&p, 1, 50) <= 0) continue;
            std::array<uint8_t, 512> buf{};
            const ssize_t n = ::read(master, buf.data(), buf.size());
            if (n > 0) out.insert(out.end(), buf.begin(), buf.begin() + n);
        }
        return out;
    }
};

// A temporary directory holding the symlink the driver is configured with.
struct LinkDir {
    std::filesystem::path dir;
    std::filesystem::path link;
    LinkDir() {
        std::string tmpl = std::filesystem::temp_directory_path() / "rigd-serial-XXXXXX";
        EXPECT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir = tmpl;
        link = dir / "imu";
    }
    ~LinkDir() { std::filesystem::remove_all(dir); }
    // Points the link at a new target atomically (as udev re-creates by-id links).
    void point_at(const std::string& target) const {
        const auto tmp = dir / "imu.new";
        std::filesystem::remove(tmp);
        std::filesystem::create_symlink(target, tmp);
        std::filesystem::rename(tmp, link);
    }
};

SerialConfig config_for(const LinkDir& d, uint32_t baud = 115200) {
    SerialConfig c;
    c.path = d.link;
    c.baud_bps = baud;
    c.reopen_initial_ns = 20 * kMs;
    c.reopen_max_ns = 160 * kMs;
    return c;
}

// Reads exactly `count` bytes through the driver within 2 s.
std::vector<uint8_t> port_read_n(SerialPort& port, std::size_t count) {
    std::vector<uint8_t> out;
    std::array<uint8_t, 300> buf{};
    const int64_t deadline = mono_now_ns() + 2000 * kMs;
    while (out.size() < count && mono_now_ns() < deadline) {
        const auto r = port.read(buf, 50);
        if (r.status == IoStatus::kOk) {
            out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.bytes));
        } else if (r.status != IoStatus::kTimeout) {
            break;
        }
    }
    return out;
}

TEST(SerialPort, RawModeReallySet) {
    Pty pty;
    LinkDir d;
    d.point_at(pty.slave_path);
    SerialPort port(config_for(d));
    ASSERT_EQ(port.open(), IoStatus::kOk);
    termios t{};
    ASSERT_EQ(::tcgetattr(port.fd(), &t), 0);
    // Every flag that would translate or swallow bytes is off (docs/protocols/xbus.md §1.1: 8N1, no
    // flow).
    EXPECT_EQ(t.c_iflag & (IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON |
                           IXOFF | IXANY | INPCK),
              0u);
    EXPECT_EQ(t.c_oflag & OPOST, 0u);
    EXPECT_EQ(t.c_lflag & (ECHO | ECHONL | ICANON | ISIG | IEXTEN), 0u);
    EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
    EXPECT_EQ(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
    EXPECT_NE(t.c_cflag & CREAD, 0u);
    EXPECT_NE(t.c_cflag & CLOCAL, 0u);
    EXPECT_EQ(t.c_cc[VMIN], 1);
    EXPECT_EQ(t.c_cc[VTIME], 0);
    EXPECT_EQ(::cfgetospeed(&t), static_cast<speed_t>(B115200));
    EXPECT_EQ(::cfgetispeed(&t), static_cast<speed_t>(B115200));
    const int flags = ::fcntl(port.fd(), F_GETFL);
    EXPECT_NE(flags & O_NONBLOCK, 0);
    // A pty has no serial_struct: ASYNC_LOW_LATENCY is attempted and ignored.
    EXPECT_FALSE(port.low_latency_active());
}

TEST(SerialPort, AllByteValuesBothWaysUntranslated) {
    Pty pty;
    LinkDir d;
    d.point_at(pty.slave_path);
    SerialPort port(config_for(d));
    ASSERT_EQ(port.open(), IoStatus::kOk);
    // Every byte value four times (CR, LF, XON/XOFF, ^C, ^D, DEL among them), then CR LF pairs
    // that a cooked tty would rewrite.
    std::vector<uint8_t> bytes;
    for (int rep = 0; rep < 4; ++rep) {
        for (int v = 0; v < 256; ++v) bytes.push_back(static_cast<uint8_t>(v));
    }
    for (int i = 0; i < 16; ++i) {
        bytes.push_back('\r');
        bytes.push_back('\n');
        bytes.push_back(0x11);
        bytes.push_back(0x13);
    }
    pty.write_all(bytes);
    EXPECT_EQ(port_read_n(port, bytes.size()), bytes);
    EXPECT_EQ(port.counters().bytes_in, bytes.size());
    // Nothing echoed back to the device (a cooked tty echoes at once; 100 ms is ample).
    EXPECT_TRUE(pty.read_n(1, 100 * kMs).empty());

    const auto w = port.write_until(bytes, mono_now_ns() + 2000 * kMs);
    ASSERT_EQ(w.status, IoStatus::kOk);
    EXPECT_EQ(w.bytes, bytes.size());
    EXPECT_EQ(port.drain(), IoStatus::kOk);
    EXPECT_EQ(pty.read_n(bytes.size()), bytes);
    EXPECT_EQ(port.counters().bytes_out, bytes.size());
}

// Whether the tty layer keeps a speed at all, probed with raw termios calls.
bool tty_holds_speed(int fd, speed_t speed) {
    termios t{};
    if (::tcgetattr(fd, &t) != 0) return false;
    const termios saved = t;
    ::cfsetospeed(&t, speed);
    ::cfsetispeed(&t, speed);
    ::tcsetattr(fd, TCSANOW, &t);
    termios back{};
    const bool held = ::tcgetattr(fd, &back) == 0 && ::cfgetospeed(&back) == speed;
    ::tcsetattr(fd, TCSANOW, &saved);
    return held;
}

TEST(SerialPort, BaudTableAndChangeWhileOpen) {
    speed_t s{};
    for (uint32_t ok : {9600u, 57600u, 115200u, 230400u, 460800u, 921600u, 2000000u, 4000000u}) {
        EXPECT_TRUE(tumble::drivers::baud_to_speed(ok, &s)) << ok;
    }
    // Xsens 3686400/76800/28800/14400 and VN 128000 have no termios constant
    // (docs/protocols/xbus.md §1.1, docs/protocols/vn100.md §2.1).
    for (uint32_t bad : {3686400u, 128000u, 76800u, 28800u, 14400u, 0u, 115201u}) {
        EXPECT_FALSE(tumble::drivers::baud_to_speed(bad, &s)) << bad;
    }
    Pty pty;
    LinkDir d;
    d.point_at(pty.slave_path);
    SerialPort port(config_for(d));
    ASSERT_EQ(port.open(), IoStatus::kOk);
    if (!tty_holds_speed(port.fd(), B921600)) {
        // qemu-user 7.2 translates termios between guest and host and maps speeds above
        // B230400 to B0; the driver's read-back catches that, which is checked here.
        EXPECT_EQ(port.set_baud(921600), IoStatus::kUnsupported);
        GTEST_SKIP() << "this tty layer cannot hold 921600 baud (qemu-user?)";
    }
    for (uint32_t baud : {921600u, 460800u, 230400u}) {
        ASSERT_EQ(port.set_baud(baud), IoStatus::kOk) << baud;
        termios t{};
        ASSERT_EQ(::tcgetattr(port.fd(), &t), 0);
        speed_t want{};
        tumble::drivers::baud_to_speed(baud, &want);
        EXPECT_EQ(::cfgetospeed(&t), want);
        EXPECT_EQ(::cfgetispeed(&t), want);
        EXPECT_EQ(port.baud_bps(), baud);
    }
    EXPECT_EQ(port.set_baud(128000), IoStatus::kUnsupported);
    EXPECT_EQ(port.baud_bps(), 230400u);  // unchanged by the refused request
    SerialPort bad(config_for(d, 3686400));
    EXPECT_EQ(bad.open(), IoStatus::kUnsupported);
}

TEST(SerialPort, ExclusiveOpenRefusesSecond) {
    Pty pty;
    LinkDir d;
    d.point_at(pty.slave_path);
    SerialPort first(config_for(d));
    ASSERT_EQ(first.open(), IoStatus::kOk);
    SerialPort second(config_for(d));
    EXPECT_EQ(second.open(), IoStatus::kBusy);
    EXPECT_FALSE(second.is_open());
    first.close();
    EXPECT_EQ(second.open(), IoStatus::kOk);
}

TEST(SerialPort, PollTimeout) {
    Pty pty;
    LinkDir d;
    d.point_at(pty.slave_path);
    SerialPort port(config_for(d));
    ASSERT_EQ(port.open(), IoStatus::kOk);
    std::array<uint8_t, 16> buf{};
    const int64_t t0 = mono_now_ns();
    const auto r = port.read(buf, 60);
    const int64_t waited = mono_now_ns() - t0;
    EXPECT_EQ(r.status, IoStatus::kTimeout);
    EXPECT_EQ(r.bytes, 0u);
    // poll() waits at least the timeout; 1 s upper bound for a loaded shared machine.
    EXPECT_GE(waited, 59 * kMs);
    EXPECT_LT(waited, 1000 * kMs);
    EXPECT_EQ(port.counters().timeouts, 1u);
    EXPECT_EQ(port.read(buf).status, IoStatus::kWouldBlock);
    EXPECT_TRUE(port.is_open());
}

TEST(SerialPort, DeviceLossThenReopenUnderSameLink) {
    auto pty = std::make_unique<Pty>();
    LinkDir d;
    d.point_at(pty->slave_path);
    SerialPort port(config_for(d));
    ASSERT_EQ(port.service(mono_now_ns()), IoStatus::kOk);  // the first open
    pty->write_all({1, 2, 3});
    EXPECT_EQ(port_read_n(port, 3), (std::vector<uint8_t>{1, 2, 3}));

    pty->close();  // the device goes away (USB unplugged)
    std::array<uint8_t, 16> buf{};
    const auto r = port.read(buf, 500);
    EXPECT_EQ(r.status, IoStatus::kLost);
    EXPECT_FALSE(port.is_open());
    EXPECT_EQ(port.counters().losses, 1u);
    EXPECT_EQ(port.read(buf, 10).status, IoStatus::kClosed);
    // Before the back-off has passed nothing is tried.
    EXPECT_EQ(port.service(port.next_attempt_mono_ns() - 1), IoStatus::kClosed);
    // The link still points at the dead pty: attempts fail and the back-off grows.
    int64_t now = port.next_attempt_mono_ns();
    EXPECT_NE(port.service(now), IoStatus::kOk);
    const int64_t gap1 = port.next_attempt_mono_ns() - now;
    now = port.next_attempt_mono_ns();
    EXPECT_NE(port.service(now), IoStatus::kOk);
    const int64_t gap2 = port.next_attempt_mono_ns() - now;
    EXPECT_GT(gap2, gap1);
    EXPECT_LE(gap2, 160 * kMs);

    // The fake re-creates the device and the link; the next attempt opens it.
    pty = std::make_unique<Pty>();
    d.point_at(pty->slave_path);
    ASSERT_EQ(port.service(port.next_attempt_mono_ns()), IoStatus::kOk);
    EXPECT_EQ(port.counters().reopens, 1u);
    pty->write_all({9, 8, 7, 0x0D, 0x0A});
    EXPECT_EQ(port_read_n(port, 5), (std::vector<uint8_t>{9, 8, 7, 0x0D, 0x0A}));
    // A fresh loss starts the back-off from its first interval again.
    pty->close();
    EXPECT_EQ(port.read(buf, 500).status, IoStatus::kLost);
    EXPECT_EQ(port.next_attempt_mono_ns() - mono_now_ns() <= 20 * kMs, true);
}

TEST(SerialPort, VanishedPathIsALoss) {
    Pty pty;  // the master stays open: only the path goes
    LinkDir d;
    d.point_at(pty.slave_path);
    SerialPort port(config_for(d));
    ASSERT_EQ(port.open(), IoStatus::kOk);
    std::filesystem::remove(d.link);
    std::array<uint8_t, 16> buf{};
    EXPECT_EQ(port.read(buf, 30).status, IoStatus::kLost);
    EXPECT_EQ(port.counters().losses, 1u);
    EXPECT_EQ(port.service(port.next_attempt_mono_ns()), IoStatus::kNotFound);
    EXPECT_EQ(port.counters().open_failures, 1u);
}

TEST(Backoff, GrowsAndIsBounded) {
    Backoff b(100 * kMs, 1000 * kMs);
    const int64_t want[] = {100, 200, 400, 800, 1000, 1000, 1000};
    for (int64_t w : want) EXPECT_EQ(b.next_ns(), w * kMs);
    EXPECT_EQ(b.attempts(), 7);
    b.reset();
    EXPECT_EQ(b.next_ns(), 100 * kMs);
    // A bound that is not a power-of-two multiple is still reached and never exceeded.
    Backoff odd(3 * kMs, 50 * kMs);
    int64_t last = 0;
    for (int i = 0; i < 20; ++i) {
        const int64_t v = odd.next_ns();
        EXPECT_GE(v, last);
        EXPECT_LE(v, 50 * kMs);
        last = v;
    }
    EXPECT_EQ(last, 50 * kMs);
}

}  // namespace
