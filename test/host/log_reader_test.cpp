// The LCM log reader on damaged logs (io/lcm_log.hpp): a damaged header or length costs that
// event, never the events after it. The logs are written here byte by byte from the LCM log
// format (sync word, event number, timestamp, channel and data lengths, big-endian).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "io/lcm_log.hpp"

namespace {

namespace fs = std::filesystem;

struct Written {
    std::vector<uint8_t> bytes;
    std::vector<uint64_t> offsets;  // each event's first byte; one more: the end
};

void be(std::vector<uint8_t>& b, uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

// n events on two channels, sizes 20..1300 bytes, payload bytes from a seeded generator.
Written make_log(int n, unsigned seed) {
    Written w;
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> len(20, 1300), byte(0, 255);
    for (int k = 0; k < n; ++k) {
        w.offsets.push_back(w.bytes.size());
        const std::string ch = k % 3 == 0 ? "IMU_MTI30" : "RS16_MSOP";
        const int dlen = len(rng);
        be(w.bytes, 0xEDA1DA01U, 4);
        be(w.bytes, static_cast<uint64_t>(k), 8);
        be(w.bytes, 1'000'000ULL + static_cast<uint64_t>(k) * 1000, 8);
        be(w.bytes, ch.size(), 4);
        be(w.bytes, static_cast<uint64_t>(dlen), 4);
        w.bytes.insert(w.bytes.end(), ch.begin(), ch.end());
        for (int i = 0; i < dlen; ++i) w.bytes.push_back(static_cast<uint8_t>(byte(rng)));
    }
    w.offsets.push_back(w.bytes.size());
    return w;
}

struct Read {
    std::vector<int64_t> events;
    std::vector<std::string> warnings;
};

Read read_back(const std::vector<uint8_t>& bytes, const std::string& name) {
    const std::string path =
        (fs::temp_directory_path() / (name + "-" + std::to_string(getpid()) + ".lcm")).string();
    {
        std::ofstream f(path, std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
    }
    Read r;
    tumble::io::LogReader reader;
    EXPECT_TRUE(reader.open(path));
    tumble::io::LogEvent e;
    while (reader.next(e)) {
        r.events.push_back(e.event_num);
        for (const auto& w : reader.warnings()) r.warnings.push_back(w);
    }
    for (const auto& w : reader.warnings()) r.warnings.push_back(w);
    fs::remove(path);
    return r;
}

void put_be32(std::vector<uint8_t>& b, uint64_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i)
        b[at + static_cast<uint64_t>(i)] = static_cast<uint8_t>(v >> (24 - 8 * i));
}

std::vector<int64_t> all_but(int n, std::set<int64_t> lost) {
    std::vector<int64_t> v;
    for (int64_t k = 0; k < n; ++k)
        if (!lost.count(k)) v.push_back(k);
    return v;
}

TEST(LogReader, LongerLengthCostsThatEventOnly) {
    // Event 40's data length grows by 5000 bytes: trusted, it would swallow the next events.
    Written w = make_log(100, 1);
    const uint64_t at = w.offsets[40];
    const uint32_t dlen = static_cast<uint32_t>(w.offsets[41] - at - 28 - 9);
    put_be32(w.bytes, at + 24, dlen + 5000);
    const Read r = read_back(w.bytes, "longer");
    EXPECT_EQ(r.events, all_but(100, {40}));
    ASSERT_EQ(r.warnings.size(), 1U);
    EXPECT_NE(r.warnings[0].find("at offset " + std::to_string(at) + " after event 39"),
              std::string::npos)
        << r.warnings[0];
}

TEST(LogReader, LengthLandingOnALaterEventCostsThatEventOnly) {
    // Event 40's length grown to end exactly where event 45 begins: the header there is whole,
    // but not the next event's number, and event 41's header lies inside the span.
    Written w = make_log(100, 4);
    const uint64_t at = w.offsets[40];
    put_be32(w.bytes, at + 24, static_cast<uint32_t>(w.offsets[45] - at - 28 - 9));
    const Read r = read_back(w.bytes, "landing");
    EXPECT_EQ(r.events, all_but(100, {40}));
    EXPECT_EQ(r.warnings.size(), 1U);
}

TEST(LogReader, ShorterLengthCostsThatEventOnly) {
    Written w = make_log(100, 2);
    const uint64_t at = w.offsets[40];
    const uint32_t dlen = static_cast<uint32_t>(w.offsets[41] - at - 28 - 9);
    put_be32(w.bytes, at + 24, dlen - 7);
    const Read r = read_back(w.bytes, "shorter");
    // The event itself is read short (its bytes are damaged; the decoder says so), the next
    // one is found again.
    EXPECT_EQ(r.events, all_but(100, {}));
    ASSERT_EQ(r.warnings.size(), 1U);
}

TEST(LogReader, DamagedSyncWordCostsThatEventOnly) {
    Written w = make_log(100, 3);
    w.bytes[w.offsets[41] + 1] ^= 0x55;
    const Read r = read_back(w.bytes, "sync");
    EXPECT_EQ(r.events, all_but(100, {41}));
    ASSERT_EQ(r.warnings.size(), 1U);
}

TEST(LogReader, RandomBytesCostOnlyTheEventsTheyTouch) {
    // 200 random bytes over 2000 events, 30 seeds: every event no damaged byte falls in is read.
    for (unsigned seed = 0; seed < 30; ++seed) {
        Written w = make_log(2000, 100 + seed);
        std::mt19937 rng(seed);
        std::uniform_int_distribution<std::size_t> pos(0, w.bytes.size() - 1);
        std::uniform_int_distribution<int> byte(0, 255);
        std::set<int64_t> touched;
        for (int i = 0; i < 200; ++i) {
            const std::size_t p = pos(rng);
            const auto v = static_cast<uint8_t>(byte(rng));
            if (w.bytes[p] == v) continue;
            w.bytes[p] = v;
            const auto it = std::upper_bound(w.offsets.begin(), w.offsets.end(), p);
            touched.insert(static_cast<int64_t>(it - w.offsets.begin()) - 1);
        }
        const Read r = read_back(w.bytes, "random");
        std::set<int64_t> got(r.events.begin(), r.events.end());
        for (int64_t k = 0; k < 2000; ++k) {
            if (touched.count(k)) continue;
            EXPECT_TRUE(got.count(k)) << "seed " << seed << " event " << k;
        }
        // A damaged header may read as another event number, never as more events.
        EXPECT_LE(r.events.size(), 2000U) << "seed " << seed;
    }
}

}  // namespace
