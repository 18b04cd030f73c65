// The Xbus lexer's rules (docs/protocols/xbus.md §1.2, §4 "Implications"), table-driven: every case
// says which frames come out and exactly what the counters must show.
#include "xbus/xbus_framer.hpp"

#include <gtest/gtest.h>

#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace tumble::xbus {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes frame(uint8_t mid, const Bytes& payload, uint8_t bid = kBidMaster) {
    Bytes out(frame_bytes_for(payload.size()));
    EXPECT_EQ(encode_frame(mid, payload, out, bid), out.size());
    return out;
}

// Payload bytes that never contain the preamble, so resync counts are predictable.
Bytes payload(size_t n, uint8_t seed) {
    Bytes p(n);
    for (size_t i = 0; i < n; ++i) p[i] = static_cast<uint8_t>((seed + 7 * i) % 0xF0);
    return p;
}

Bytes cat(std::initializer_list<Bytes> parts) {
    Bytes out;
    for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
}

const Bytes kA = frame(0x31, {});                // GoToConfigAck, 5 bytes
const Bytes kB = frame(0x36, payload(40, 3));    // MTData2-sized, 45 bytes
const Bytes kC = frame(0x36, payload(300, 11));  // extended length, 307 bytes
const Bytes kJunk = {0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66};

struct Expect {
    uint64_t checksum_errors = 0;
    uint64_t length_errors = 0;
    uint64_t resync_bytes = 0;
    uint64_t truncated = 0;
};

struct Result {
    std::vector<Bytes> frames;
    FramerCounters counters;
    uint64_t truncated = 0;
    size_t pending = 0;
};

// Feeds `bytes` split at the given cut points, pulls every frame, then finishes the stream.
Result run(const Bytes& bytes, const std::vector<size_t>& cuts, FramerParams p = {}) {
    Framer f(p);
    Result r;
    FrameView v;
    size_t from = 0;
    std::vector<size_t> ends = cuts;
    ends.push_back(bytes.size());
    for (size_t to : ends) {
        f.feed(std::span(bytes).subspan(from, to - from));
        while (f.next(v)) r.frames.emplace_back(v.frame.begin(), v.frame.end());
        from = to;
    }
    f.finish();
    while (f.next(v)) r.frames.emplace_back(v.frame.begin(), v.frame.end());
    r.counters = f.counters();
    r.truncated = f.counters().truncated_at_end;
    r.pending = f.pending_bytes();
    return r;
}

void check(const Result& r, const std::vector<Bytes>& frames, const Expect& e, size_t bytes_in) {
    ASSERT_EQ(r.frames.size(), frames.size());
    for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(r.frames[i], frames[i]) << "frame " << i;
    EXPECT_EQ(r.counters.frames, frames.size());
    EXPECT_EQ(r.counters.checksum_errors, e.checksum_errors);
    EXPECT_EQ(r.counters.length_errors, e.length_errors);
    EXPECT_EQ(r.counters.resync_bytes, e.resync_bytes);
    EXPECT_EQ(r.truncated, e.truncated);
    EXPECT_EQ(r.counters.overflow_bytes, 0u);
    EXPECT_EQ(r.pending, 0u);
    EXPECT_EQ(r.counters.bytes_in, bytes_in);
    // Every byte is accounted for: in a frame or dropped while hunting.
    size_t in_frames = 0;
    for (const auto& f : r.frames) in_frames += f.size();
    EXPECT_EQ(in_frames + r.counters.resync_bytes, bytes_in);
}

Bytes with(Bytes b, size_t i, uint8_t v) {
    b.at(i) = v;
    return b;
}

struct Case {
    std::string name;
    Bytes stream;
    std::vector<Bytes> frames;
    Expect expect;
};

std::vector<Case> cases() {
    const Bytes a_bad_cs = with(kA, 4, static_cast<uint8_t>(kA[4] ^ 0x01));
    // LEN corrupted from 0 to 20: the candidate would swallow the next frame's bytes.
    const Bytes a_long = with(kA, 3, 20);
    // LEN corrupted to 200 and the stream ends first: given up at end of file.
    const Bytes a_eof = with(kA, 3, 200);
    const Bytes huge = {0xFA, 0xFF, 0x36, 0xFF, 0x10, 0x00};       // 4096 > cap 2048
    const Bytes short_ext = {0xFA, 0xFF, 0x36, 0xFF, 0x00, 0x05};  // ext form below 255
    const Bytes bad_bid = frame(0x30, {}, 0x00);                   // FA 00 30 00 D0
    const Bytes c_head(kC.begin(), kC.begin() + 10);
    return {
        {"clean", cat({kA, kB, kC}), {kA, kB, kC}, {}},
        {"garbage_before", cat({kJunk, kA, kB}), {kA, kB}, {0, 0, 7, 0}},
        {"garbage_between", cat({kA, kJunk, kB, kJunk, kC}), {kA, kB, kC}, {0, 0, 14, 0}},
        {"garbage_after", cat({kA, kB, kJunk}), {kA, kB}, {0, 0, 7, 0}},
        {"lone_preambles", cat({{0xFA}, kA, {0xFA, 0xFA}, kB}), {kA, kB}, {0, 0, 3, 0}},
        // The whole bad frame is dropped one byte at a time: 1 checksum error, 5 bytes.
        {"bad_checksum", cat({a_bad_cs, kB}), {kB}, {1, 0, 5, 0}},
        {"bad_checksum_last", cat({kB, a_bad_cs}), {kB}, {1, 0, 5, 0}},
        {"huge_length", cat({huge, kB}), {kB}, {0, 1, 6, 0}},
        {"short_extended_length", cat({short_ext, kB}), {kB}, {0, 1, 6, 0}},
        {"unknown_bid", cat({bad_bid, kA}), {kA}, {0, 0, 5, 0}},
        // Checksum before trusting the length: the next frames are still found.
        {"length_swallows_next", cat({a_long, kB, kC}), {kB, kC}, {1, 0, 5, 0}},
        {"length_swallows_next_at_eof", cat({a_eof, kB}), {kB}, {0, 0, 5, 1}},
        {"truncated_at_eof", cat({kA, c_head}), {kA}, {0, 0, 10, 1}},
        {"eof_in_header", cat({kA, {0xFA, 0xFF, 0x36}}), {kA}, {0, 0, 3, 1}},
        {"only_garbage", kJunk, {}, {0, 0, 7, 0}},
    };
}

class FramerCases : public ::testing::TestWithParam<Case> {};

TEST_P(FramerCases, WholeStreamAtOnce) {
    const Case& c = GetParam();
    check(run(c.stream, {}), c.frames, c.expect, c.stream.size());
}

TEST_P(FramerCases, SplitAtEveryBytePosition) {
    const Case& c = GetParam();
    for (size_t k = 0; k <= c.stream.size(); ++k) {
        SCOPED_TRACE("split at " + std::to_string(k));
        check(run(c.stream, {k}), c.frames, c.expect, c.stream.size());
        if (HasFatalFailure()) return;
    }
}

TEST_P(FramerCases, OneByteAtATime) {
    const Case& c = GetParam();
    std::vector<size_t> cuts(c.stream.size());
    std::iota(cuts.begin(), cuts.end(), size_t{0});
    check(run(c.stream, cuts), c.frames, c.expect, c.stream.size());
}

TEST_P(FramerCases, RandomReadSizes) {
    const Case& c = GetParam();
    std::mt19937 rng(42);  // fixed seed: deterministic read sizes of 1..64 bytes
    for (int rep = 0; rep < 20; ++rep) {
        std::vector<size_t> cuts;
        for (size_t at = 0;;) {
            at += 1 + rng() % 64;
            if (at >= c.stream.size()) break;
            cuts.push_back(at);
        }
        check(run(c.stream, cuts), c.frames, c.expect, c.stream.size());
    }
}

INSTANTIATE_TEST_SUITE_P(Lexer,
                         FramerCases,
                         ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& p) { return p.param.name; });

TEST(Framer, FrameSplitAcrossThreeReadsAtEveryPair) {
    const Bytes s = cat({kJunk, kB, kA});
    for (size_t i = 0; i <= s.size(); ++i)
        for (size_t j = i; j <= s.size(); ++j) {
            const Result r = run(s, {i, j});
            ASSERT_EQ(r.frames.size(), 2u) << i << "," << j;
            EXPECT_EQ(r.frames[0], kB);
            EXPECT_EQ(r.counters.resync_bytes, kJunk.size());
        }
}

TEST(Framer, ViewsStayValidUntilTheNextFeed) {
    // Frames found in the carry buffer (a frame split across reads) and in the chunk must
    // both still read right after next() has returned false.
    const Bytes s = cat({kA, kB, kA, kC});
    Framer f;
    FrameView v;
    f.feed(std::span(s).first(3));
    EXPECT_FALSE(f.next(v));
    EXPECT_EQ(f.pending_bytes(), 3u);
    const Bytes second(s.begin() + 3, s.end() - 100);
    f.feed(second);
    std::vector<FrameView> views;
    while (f.next(v)) views.push_back(v);
    ASSERT_EQ(views.size(), 3u);
    EXPECT_EQ(Bytes(views[0].frame.begin(), views[0].frame.end()), kA);
    EXPECT_EQ(Bytes(views[1].frame.begin(), views[1].frame.end()), kB);
    EXPECT_EQ(Bytes(views[2].frame.begin(), views[2].frame.end()), kA);
    EXPECT_EQ(views[1].mid, 0x36);
    EXPECT_EQ(views[1].payload.size(), 40u);
    EXPECT_EQ(Bytes(views[1].payload.begin(), views[1].payload.end()), payload(40, 3));
    EXPECT_EQ(f.pending_bytes(), kC.size() - 100);
}

TEST(Framer, ExtendedLengthFrameAndCap) {
    const Bytes big = frame(0x36, payload(2048, 5));
    EXPECT_EQ(big[3], 0xFF);
    EXPECT_EQ(big[4], 0x08);
    EXPECT_EQ(big[5], 0x00);
    check(run(big, {}), {big}, {}, big.size());
    // With a lower cap the same frame is a length error and is dropped byte by byte.
    FramerParams p;
    p.max_data_bytes = 1024;
    const Result r = run(cat({big, kA}), {}, p);
    ASSERT_EQ(r.frames.size(), 1u);
    EXPECT_EQ(r.frames[0], kA);
    EXPECT_EQ(r.counters.length_errors, 1u);
    EXPECT_EQ(r.counters.resync_bytes, big.size());
}

TEST(Framer, Bid01AcceptedAndAnyBidOption) {
    const Bytes b1 = frame(0x31, {}, kBidFirst);
    const Bytes b7 = frame(0x31, {}, 0x07);
    EXPECT_EQ(run(cat({b1, b7}), {}).frames, std::vector<Bytes>{b1});
    FramerParams p;
    p.any_bid = true;
    EXPECT_EQ(run(cat({b1, b7}), {}, p).frames, (std::vector<Bytes>{b1, b7}));
}

TEST(Framer, FeedWithoutDrainingCountsOverflow) {
    // A caller that never pulls frames: the framer keeps one maximum frame's worth of the
    // newest bytes and counts the rest as overflow, never growing.
    FramerParams p;
    p.max_data_bytes = 64;
    Framer f(p);
    const size_t max_frame = kExtHeaderBytes + 64 + 1;
    Bytes junk(500, 0x00);
    f.feed(junk);
    f.feed(kA);
    EXPECT_EQ(f.counters().overflow_bytes, junk.size() - max_frame);
    FrameView v;
    ASSERT_TRUE(f.next(v));
    EXPECT_EQ(Bytes(v.frame.begin(), v.frame.end()), kA);
    EXPECT_FALSE(f.next(v));
    EXPECT_EQ(f.counters().resync_bytes, max_frame);
}

// The framer contract (util/framer_counters.hpp): reset forgets the bytes, the counters stay.
TEST(Framer, ResetForgetsTheBytesAndKeepsTheCounters) {
    Framer f;
    FrameView v;
    f.feed(std::span(kB).first(10));
    EXPECT_FALSE(f.next(v));
    f.reset();
    EXPECT_EQ(f.pending_bytes(), 0u);
    EXPECT_EQ(f.counters().bytes_in, 10u);
    f.feed(kA);
    ASSERT_TRUE(f.next(v));
    EXPECT_EQ(v.mid, 0x31);
}

TEST(Framer, EncodeFrameRejectsTooSmallBuffer) {
    std::array<uint8_t, 4> small{};
    EXPECT_EQ(encode_frame(0x30, {}, small), 0u);
    std::vector<uint8_t> huge(70000);
    std::vector<uint8_t> out(70010);
    EXPECT_EQ(encode_frame(0x36, huge, out), 0u);
}

}  // namespace
}  // namespace tumble::xbus
