// VN-100 stream lexer (docs/protocols/vn100.md §2.3, §4): table-driven cases with exact counters,
// splits at every byte, end of stream mid-frame, and the real SD-card log against its packets-only
// file.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "vn100/crc16.hpp"
#include "vn100/vn_framer.hpp"

namespace tumble::vn100 {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes read_data(const std::string& rel) {
    std::ifstream f(std::string(TUMBLE_TEST_DATA) + "/" + rel, std::ios::binary);
    EXPECT_TRUE(f) << rel;
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

Bytes b(std::string_view s) { return {s.begin(), s.end()}; }
Bytes cat(std::initializer_list<Bytes> parts) {
    Bytes out;
    for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
}
Bytes head(const Bytes& x, size_t n) { return {x.begin(), x.begin() + static_cast<long>(n)}; }

// The manual's YPR packet (docs/protocols/vn100.md §2.4): no 0xFA or '$' in its payload or CRC, so
// the counts of every case below can be worked out by hand.
const Bytes kE = {0xFA,
                  0x01,
                  0x08,
                  0x00,
                  0x93,
                  0x50,
                  0x2E,
                  0x42,
                  0x83,
                  0x3E,
                  0xF1,
                  0x3F,
                  0x48,
                  0xB5,
                  0x04,
                  0xBB,
                  0x92,
                  0x88};
const Bytes kS = b("$VNRRG,5*46\r\n");
const Bytes kNmea = b("$GPRMC,000012.800,V,,,,,0.00,0.00,060180,,,N*49\r\n");  // from F00294

Bytes flip(Bytes x, size_t i) {
    x[i] ^= 0x01;
    return x;
}

// A valid packet whose quaternion bytes spell an ASCII command and whose accel holds 0xFA.
Bytes dollar_packet() {
    Packet p;
    p.sel.add(kCommon, common::kQuaternion | common::kAccel);
    const char text[16] = "$VNRRG,5*46\r\n\0";
    std::memcpy(p.common.quaternion, text, 16);
    const uint8_t fa[12] = {0xFA, 0xFA, 0x01, 0x08, 0x00, 0xFA, 0x14, 0x3E, 0x00, 0x3A, 0x00, 0xFA};
    std::memcpy(p.common.accel_mps2, fa, 12);
    Bytes out(64);
    out.resize(encode_packet(p, out));
    return out;
}

// A CRC-valid packet of the Time group (other VectorNav products).
Bytes time_group_packet() {
    Bytes x = {0xFA, 0x02, 0x01, 0x00, 1, 2, 3, 4, 5, 6, 7, 8};
    const uint16_t crc = crc16(std::span<const uint8_t>(x).subspan(1));
    x.push_back(static_cast<uint8_t>(crc >> 8));
    x.push_back(static_cast<uint8_t>(crc));
    return x;
}

struct Counts {
    uint64_t frames = 0, binary = 0, ascii = 0, checksum = 0, length = 0, resync = 0, truncated = 0,
             bad_sentences = 0, ascii_bad = 0;
    bool operator==(const Counts&) const = default;
};
std::ostream& operator<<(std::ostream& o, const Counts& c) {
    return o << "{frames " << c.frames << ", binary " << c.binary << ", ascii " << c.ascii
             << ", checksum " << c.checksum << ", length " << c.length << ", resync " << c.resync
             << ", truncated " << c.truncated << ", bad_sentences " << c.bad_sentences
             << ", ascii_bad " << c.ascii_bad << "}";
}

struct Result {
    Counts counts;
    std::vector<std::pair<FrameKind, Bytes>> frames;
    uint64_t bytes_in = 0, overflow = 0;
};

Result run(const Bytes& stream, const std::vector<size_t>& cuts = {}) {
    Framer f;
    Result r;
    const auto on = [&](const Frame& fr) {
        r.frames.emplace_back(fr.kind, Bytes(fr.bytes.begin(), fr.bytes.end()));
    };
    size_t at = 0;
    for (size_t c : cuts) {
        tumble::feed_all(f, std::span<const uint8_t>(stream).subspan(at, c - at), on);
        at = c;
    }
    tumble::feed_all(f, std::span<const uint8_t>(stream).subspan(at), on);
    tumble::finish_all(f, on);
    const auto& k = f.counters();
    const auto& s = f.stats();
    r.counts = {k.frames,
                s.binary_frames,
                k.ascii_lines,
                k.checksum_errors,
                k.length_errors,
                k.resync_bytes,
                k.truncated_at_end,
                s.bad_sentences,
                s.ascii_checksum_errors};
    r.bytes_in = k.bytes_in;
    r.overflow = k.overflow_bytes;
    // Every byte is in exactly one delivered frame or counted as resync.
    uint64_t framed = 0;
    for (const auto& fr : r.frames) framed += fr.second.size();
    EXPECT_EQ(framed + k.resync_bytes, stream.size());
    EXPECT_EQ(f.pending_bytes(), 0u);
    return r;
}

struct Case {
    const char* name;
    Bytes stream;
    Counts expect;
    std::vector<Bytes> frames;  // expected frames in order
};

std::vector<Case> cases() {
    const Bytes gap = b("M,4169\r\n\r\nB,\n\r\n");  // the logger's own records in F00294
    const Bytes dp = dollar_packet();
    const Bytes tp = time_group_packet();
    const Bytes gga = b("$GPGGA,000020.799,,,,,0,00,,,M,,M,,*7D\r\n");
    //  frames binary ascii checksum length resync truncated bad_sentences ascii_bad
    return {
        {"clean packet", kE, {1, 1, 0, 0, 0, 0, 0, 0, 0}, {kE}},
        {"garbage before", cat({b("junk!"), kE}), {1, 1, 0, 0, 0, 5, 0, 0, 0}, {kE}},
        {"logger text between", cat({kE, gap, kE}), {2, 2, 0, 0, 0, 15, 0, 0, 0}, {kE, kE}},
        {"garbage after", cat({kE, b("tail")}), {1, 1, 0, 0, 0, 4, 0, 0, 0}, {kE}},
        // A bad CRC drops one byte; the rest of the candidate holds no sync: 18 resync bytes.
        {"bad crc", cat({flip(kE, 17), kE}), {1, 1, 0, 1, 0, 18, 0, 0, 0}, {kE}},
        {"bad payload byte", cat({flip(kE, 9), kE}), {1, 1, 0, 1, 0, 18, 0, 0, 0}, {kE}},
        {"extension group bit",
         cat({Bytes{0xFA, 0x81, 0x01, 0x00}, kE}),
         {1, 1, 0, 0, 1, 4, 0, 0, 0},
         {kE}},
        {"extension field bit",
         cat({Bytes{0xFA, 0x01, 0x01, 0x80}, kE}),
         {1, 1, 0, 0, 1, 4, 0, 0, 0},
         {kE}},
        {"empty group byte", cat({Bytes{0xFA, 0x00}, kE}), {1, 1, 0, 0, 1, 2, 0, 0, 0}, {kE}},
        {"unknown field",
         cat({Bytes{0xFA, 0x10, 0x00, 0x02}, kE}),
         {1, 1, 0, 0, 1, 4, 0, 0, 0},
         {kE}},
        // Common + IMU + INS with every known field: 622 bytes > the 600-byte cap.
        {"huge length",
         cat({Bytes{0xFA, 0x25, 0xFF, 0x7F, 0xFF, 0x1F, 0xFF, 0x1F}, kE}),
         {1, 1, 0, 0, 1, 8, 0, 0, 0},
         {kE}},
        // The cut packet's derived length runs into the next one; its CRC fails, then the
        // next packet is found inside the dropped candidate.
        {"truncated packet", cat({head(kE, 10), kE}), {1, 1, 0, 1, 0, 10, 0, 0, 0}, {kE}},
        // FA 14 3E | FA ...: the IMU field word reads 0xFA3E, bit 15 set.
        {"truncated header",
         cat({head(kE, 0), Bytes{0xFA, 0x14, 0x3E}, kE}),
         {1, 1, 0, 0, 1, 3, 0, 0, 0},
         {kE}},
        {"ascii reply", kS, {1, 0, 1, 0, 0, 0, 0, 0, 0}, {kS}},
        {"ascii bad checksum",
         cat({b("$VNRRG,5*47\r\n"), kE}),
         {1, 1, 1, 1, 0, 0, 0, 0, 1},
         {b("$VNRRG,5*47\r\n"), kE}},
        {"nmea from the log", kNmea, {1, 0, 1, 0, 0, 0, 0, 0, 0}, {kNmea}},
        {"text without checksum", cat({b("$VNRRG,5\r\n"), kE}), {1, 1, 0, 0, 0, 10, 0, 1, 0}, {kE}},
        // FA 20 "he": INS field word 0x6568 has bit 13, which has no size.
        {"0xFA inside text",
         cat({b("note \xFA here\r\n"), kE}),
         {1, 1, 0, 0, 1, 13, 0, 0, 0},
         {kE}},
        // FA 24 "VN": IMU field word 0x4E56 has bit 14, which has no size.
        {"0xFA before a sentence", cat({Bytes{0xFA}, kS}), {1, 0, 1, 0, 1, 1, 0, 0, 0}, {kS}},
        // '$' fails on the 0xFA; the 0xFA candidate's attitude word 0xFA0A has bit 15.
        {"0xFA inside a sentence",
         cat({b("$VNRRG,\xFA"
                "5*46\r\n"),
              kE}),
         {1, 1, 0, 0, 1, 14, 0, 1, 0},
         {kE}},
        {"'$' and 0xFA inside binary payload",
         cat({dp, kE}),
         {2, 2, 0, 0, 0, 0, 0, 0, 0},
         {dp, kE}},
        {"interleaved ascii and binary",
         cat({kS, kE, gga, dp, kE, kS}),
         {6, 3, 3, 0, 0, 0, 0, 0, 0},
         {kS, kE, gga, dp, kE, kS}},
        // Framed whole by its size table; the decoder, not the framer, rejects the group.
        {"other product's packet", cat({tp, kE}), {2, 2, 0, 0, 0, 0, 0, 0, 0}, {tp, kE}},
        {"0xFA alone at end", cat({kE, Bytes{0xFA}}), {1, 1, 0, 0, 0, 1, 1, 0, 0}, {kE}},
        {"eof mid header", cat({kE, Bytes{0xFA, 0x14, 0x3E}}), {1, 1, 0, 0, 0, 3, 1, 0, 0}, {kE}},
        {"eof mid packet", cat({kE, head(kE, 10)}), {1, 1, 0, 0, 0, 10, 1, 0, 0}, {kE}},
        {"eof mid sentence", cat({kE, b("$VNRRG,5*4")}), {1, 1, 0, 0, 0, 10, 1, 0, 0}, {kE}},
        {"eof after \\r", cat({kE, b("$VNRRG,5*46\r")}), {1, 1, 0, 0, 0, 12, 1, 0, 0}, {kE}},
        {"sentence over the cap",
         cat({b("$"), Bytes(400, 'A'), b("*00\r\n"), kE}),
         {1, 1, 0, 0, 1, 406, 0, 0, 0},
         {kE}},
        {"empty stream", {}, {0, 0, 0, 0, 0, 0, 0, 0, 0}, {}},
    };
}

TEST(Vn100Framer, TableOfCases) {
    for (const auto& c : cases()) {
        SCOPED_TRACE(c.name);
        const Result r = run(c.stream);
        EXPECT_EQ(r.counts, c.expect);
        ASSERT_EQ(r.frames.size(), c.frames.size());
        for (size_t i = 0; i < c.frames.size(); ++i) EXPECT_EQ(r.frames[i].second, c.frames[i]);
        EXPECT_EQ(r.bytes_in, c.stream.size());
        EXPECT_EQ(r.overflow, 0u);
    }
}

// Every case again with the stream split at every byte, and fed one byte at a time: the same
// frames and counters come out.
TEST(Vn100Framer, SplitAtEveryByte) {
    for (const auto& c : cases()) {
        SCOPED_TRACE(c.name);
        const Result whole = run(c.stream);
        for (size_t k = 0; k <= c.stream.size(); ++k) {
            const Result r = run(c.stream, {k});
            ASSERT_EQ(r.counts, whole.counts) << "split at " << k;
            ASSERT_EQ(r.frames, whole.frames) << "split at " << k;
        }
        std::vector<size_t> every;
        for (size_t k = 1; k < c.stream.size(); ++k) every.push_back(k);
        const Result r = run(c.stream, every);
        EXPECT_EQ(r.counts, whole.counts);
        EXPECT_EQ(r.frames, whole.frames);
    }
}

TEST(Vn100Framer, RealPacketSplitAtEveryByte) {
    const Bytes all = read_data("imu/vn100-field-log/F00294_vn100_packets_only.bin");
    const Bytes two(all.begin(), all.begin() + 248);
    for (size_t k = 0; k <= two.size(); ++k) {
        const Result r = run(two, {k});
        ASSERT_EQ(r.counts, (Counts{2, 2, 0, 0, 0, 0, 0, 0, 0})) << k;
        ASSERT_EQ(r.frames[0].second, head(two, 124)) << k;
    }
}

// docs/protocols/vn100.md §3.3: the raw SD log holds exactly the 99 packets of the packets-only
// file, with the logger's text and 21 GPS NMEA sentences (all with good checksums) between them.
TEST(Vn100Framer, FieldLogYieldsThePacketsOnlyFile) {
    const Bytes raw = read_data("imu/vn100-field-log/F00294");
    const Bytes only = read_data("imu/vn100-field-log/F00294_vn100_packets_only.bin");
    ASSERT_EQ(raw.size(), 15043u);
    ASSERT_EQ(only.size(), 12276u);

    std::mt19937 rng(294);
    std::vector<size_t> cuts;  // reads of 1..300 bytes, as a serial port delivers them
    for (size_t at = 0;;) {
        at += 1 + rng() % 300;
        if (at >= raw.size()) break;
        cuts.push_back(at);
    }
    for (const auto& pieces : {std::vector<size_t>{}, cuts}) {
        const Result r = run(raw, pieces);
        Bytes binary;
        size_t nmea = 0;
        for (const auto& [kind, bytes] : r.frames) {
            if (kind == FrameKind::kBinary)
                binary.insert(binary.end(), bytes.begin(), bytes.end());
            else
                nmea += bytes[1] == 'G' && bytes[2] == 'P';
        }
        EXPECT_EQ(binary, only);  // byte for byte, in order
        EXPECT_EQ(nmea, 21u);
        // 15043 = 12276 binary + 939 NMEA + 1828 logger text.
        EXPECT_EQ(r.counts, (Counts{120, 99, 21, 0, 0, 1828, 0, 0, 0}));
    }

    const Result clean = run(only);
    EXPECT_EQ(clean.counts, (Counts{99, 99, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(Vn100Framer, CapsAreParameters) {
    FramerParams p;
    p.max_packet_bytes = 17;  // the manual packet is 18 bytes
    Framer f(p);
    int n = 0;
    tumble::feed_all(f, kE, [&](const Frame&) { ++n; });
    tumble::finish_all(f, [&](const Frame&) { ++n; });
    EXPECT_EQ(n, 0);
    EXPECT_EQ(f.counters().length_errors, 1u);
    EXPECT_EQ(f.counters().resync_bytes, 18u);
}

TEST(Vn100Framer, NoAllocationPerFrame) {
    const Bytes raw = read_data("imu/vn100-field-log/F00294");
    Framer f;
    uint64_t frames = 0;
    const uint64_t before = tumble::test::allocations();
    for (int loop = 0; loop < 10; ++loop) {
        for (size_t at = 0; at < raw.size(); at += 64)
            tumble::feed_all(
                f,
                std::span<const uint8_t>(raw).subspan(at, std::min<size_t>(64, raw.size() - at)),
                [&](const Frame&) { ++frames; });
    }
    EXPECT_EQ(tumble::test::allocations() - before, 0u);
    EXPECT_EQ(frames, 1200u);
}

// The framer contract (util/framer_counters.hpp): reset forgets the bytes, the counters stay.
TEST(Vn100Framer, ResetForgetsTheBytesAndKeepsTheCounters) {
    Framer f;
    Frame fr;
    EXPECT_EQ(f.feed(std::span<const uint8_t>(kE).first(10)), 10u);
    EXPECT_FALSE(f.next(fr));
    f.reset();
    EXPECT_EQ(f.pending_bytes(), 0u);
    EXPECT_EQ(f.counters().bytes_in, 10u);
    EXPECT_EQ(f.feed(kE), kE.size());
    ASSERT_TRUE(f.next(fr));
    EXPECT_EQ(Bytes(fr.bytes.begin(), fr.bytes.end()), kE);
    EXPECT_EQ(f.counters().frames, 1u);
}

}  // namespace
}  // namespace tumble::vn100
