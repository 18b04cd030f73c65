#include "capture/serial_capture.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace {

using namespace tumble::capture;

TEST(SerialCapture, WriteThenReadGivesTheSameChunks) {
    Writer w;
    const std::vector<uint8_t> a = {0xFA, 0xFF, 0x30, 0x00, 0xD1};
    const std::vector<uint8_t> b = {};
    const std::vector<uint8_t> c(300, 0x55);
    w.append(1'000'000'123, a);
    w.append(-5, b);
    w.append(1'000'000'999, c);
    ASSERT_TRUE(is_capture(w.bytes()));
    Reader r(w.bytes());
    Chunk ch;
    ASSERT_EQ(r.next(ch), ReadStatus::kOk);
    EXPECT_EQ(ch.recv_ns, 1'000'000'123);
    EXPECT_EQ(std::vector<uint8_t>(ch.bytes.begin(), ch.bytes.end()), a);
    EXPECT_EQ(ch.offset, 8u);
    ASSERT_EQ(r.next(ch), ReadStatus::kOk);
    EXPECT_EQ(ch.recv_ns, -5);
    EXPECT_TRUE(ch.bytes.empty());
    ASSERT_EQ(r.next(ch), ReadStatus::kOk);
    EXPECT_EQ(ch.bytes.size(), 300u);
    EXPECT_EQ(r.next(ch), ReadStatus::kEnd);
}

TEST(SerialCapture, TruncatedRecordStopsWithItsOffset) {
    Writer w;
    w.append(1, std::vector<uint8_t>(10, 1));
    w.append(2, std::vector<uint8_t>(10, 2));
    auto bytes = w.bytes();
    for (size_t cut = 1; cut < 22; ++cut) {
        std::vector<uint8_t> cutted(bytes.begin(), bytes.end() - static_cast<long>(cut));
        Reader r(cutted);
        Chunk ch;
        ASSERT_EQ(r.next(ch), ReadStatus::kOk) << cut;
        EXPECT_EQ(r.next(ch), ReadStatus::kTruncated) << cut;
        EXPECT_EQ(r.offset(), 8u + 22u) << cut;
    }
}

TEST(SerialCapture, HugeLengthIsAnError) {
    Writer w;
    w.append(1, std::vector<uint8_t>(4, 1));
    auto bytes = w.bytes();
    bytes[8 + 8 + 3] = 0x7F;  // length's top byte: 2 GB
    Reader r(bytes);
    Chunk ch;
    EXPECT_EQ(r.next(ch), ReadStatus::kBadLength);
    EXPECT_EQ(r.offset(), 8u);
}

TEST(SerialCapture, NotACaptureIsReportedAsSuch) {
    const std::vector<uint8_t> raw = {0xFA, 0xFF, 0x30, 0x00, 0xD1, 0, 0, 0};
    EXPECT_FALSE(is_capture(raw));
    EXPECT_FALSE(is_capture(std::vector<uint8_t>{}));
}

}  // namespace
