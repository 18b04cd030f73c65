// rigd's own log: LCM's log API reads back every event; rotation by size; a log cut at any
// byte reads up to its last whole event; a full disk (a small tmpfs) stops logging and says so
// while submit() keeps returning at once.
#include "daemon/log_writer.hpp"

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <numeric>

namespace fs = std::filesystem;
using namespace tumble::rigd;

namespace {

std::string make_dir(const std::string& name) {
    const std::string d = ::testing::TempDir() + "/" + name + "-" + std::to_string(::getpid());
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::vector<uint8_t> payload(int i, size_t n) {
    std::vector<uint8_t> v(n);
    std::iota(v.begin(), v.end(), static_cast<uint8_t>(i));
    return v;
}

size_t count_events(const std::string& file) {
    lcm::LogFile log(file, "r");
    if (!log.good()) return 0;
    size_t n = 0;
    while (log.readNextEvent()) ++n;
    return n;
}

std::vector<std::string> files_in(const std::string& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().string());
    std::sort(v.begin(), v.end());
    return v;
}

TEST(LogWriter, EveryEventReadsBackInOrder) {
    const auto dir = make_dir("logw");
    LogWriter w({.dir = dir});
    ASSERT_TRUE(w.start()) << w.error();
    for (int i = 0; i < 2000; ++i) ASSERT_TRUE(w.submit("RS16_MSOP", 1000 + i, payload(i, 1248)));
    w.stop();
    EXPECT_EQ(w.counters().events, 2000u);
    const auto files = files_in(dir);
    ASSERT_EQ(files.size(), 1u);
    lcm::LogFile log(files[0], "r");
    int i = 0;
    while (const lcm::LogEvent* ev = log.readNextEvent()) {
        ASSERT_EQ(ev->channel, "RS16_MSOP");
        ASSERT_EQ(ev->timestamp, 1000 + i);
        ASSERT_EQ(ev->datalen, 1248);
        const auto expect = payload(i, 1248);
        ASSERT_EQ(std::memcmp(ev->data, expect.data(), 1248), 0) << i;
        ++i;
    }
    EXPECT_EQ(i, 2000);
}

TEST(LogWriter, RotatesBySize) {
    const auto dir = make_dir("logrot");
    LogWriter w({.dir = dir, .rotate_bytes = 1 << 20});
    ASSERT_TRUE(w.start());
    for (int i = 0; i < 3000; ++i) ASSERT_TRUE(w.submit("X", i, payload(i, 1248)));
    w.stop();
    const auto files = files_in(dir);
    // 3000 x ~1.28 kB = 3.8 MB over 1 MiB files: 4 files.
    EXPECT_EQ(files.size(), 4u);
    size_t total = 0;
    for (const auto& f : files) total += count_events(f);
    EXPECT_EQ(total, 3000u);
}

TEST(LogWriter, ALogCutAtAnyByteReadsUpToItsLastWholeEvent) {
    const auto dir = make_dir("logcut");
    LogWriter w({.dir = dir});
    ASSERT_TRUE(w.start());
    for (int i = 0; i < 20; ++i) ASSERT_TRUE(w.submit("IMU_MTI30", i, payload(i, 100)));
    w.stop();
    const auto file = files_in(dir).at(0);
    const auto size = fs::file_size(file);
    std::vector<char> bytes(size);
    std::ifstream(file, std::ios::binary).read(bytes.data(), static_cast<long>(size));
    const size_t event_bytes = size / 20;  // every event has the same size here
    ASSERT_EQ(event_bytes * 20, size);
    const std::string cut = dir + "/cut.lcm";
    for (size_t n = 0; n <= size; n += 7) {
        std::ofstream(cut, std::ios::binary | std::ios::trunc)
            .write(bytes.data(), static_cast<long>(n));
        EXPECT_EQ(count_events(cut), n / event_bytes) << "cut at " << n;
    }
}

TEST(LogWriter, FullDiskStopsLoggingButNotTheCaller) {
    if (::geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root";
    const auto dir = make_dir("logfull");
    if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=256k") != 0)
        GTEST_SKIP() << "cannot mount tmpfs here: " << std::strerror(errno);
    {
        LogWriter w({.dir = dir, .sync_period_ns = 10'000'000});
        ASSERT_TRUE(w.start());
        int accepted = 0;
        for (int i = 0; i < 2000; ++i) {
            if (w.submit("RS16_MSOP", i, payload(i, 1248))) ++accepted;
            if (i % 50 == 0) ::usleep(2000);
        }
        w.stop();
        EXPECT_EQ(w.state(), LogState::kDiskFull) << w.error();
        const auto c = w.counters();
        EXPECT_GT(c.events, 50u);  // 256 kB took about 200 events before it filled
        EXPECT_LT(c.events, 2000u);
        EXPECT_GT(c.dropped_off, 0u);  // refused once full, never blocked
        EXPECT_LT(accepted, 2000);
    }
    ::umount(dir.c_str());
}

}  // namespace
