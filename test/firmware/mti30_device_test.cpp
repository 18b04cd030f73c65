// The MTi-30 device state machine against the Xsens emulator (the same fake rigreplay puts
// behind a pty), wired back to back in-process with simulated time. Bytes cross only when
// both ends run at the same baud rate, as on a real line.
#include "devices/mti30/mti30_device.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "emulate/xsens_emulator.hpp"

namespace {

using namespace tumble;
using devices::Mti30Device;
using devices::Mti30State;

struct Line : devices::Mti30Io {
    emulate::XsensEmulator* dev = nullptr;
    uint32_t host_baud = 115200;
    std::vector<devices::Mti30Sample> samples;
    uint64_t garbled = 0;
    bool write(std::span<const uint8_t> f) override {
        if (host_baud == dev->line_baud_bps())
            dev->on_host_bytes(f);
        else
            ++garbled;
        return true;
    }
    bool set_baud(uint32_t bps) override {
        host_baud = bps;
        return true;
    }
    void on_sample(const devices::Mti30Sample& s) override { samples.push_back(s); }
};

struct Bench {
    emulate::XsensEmulator emu;
    Line line;
    Mti30Device mti;
    int64_t now = 1'000'000'000;
    uint32_t stf = 0;
    bool streaming_source = true;

    Bench(const devices::Mti30Params& p, const emulate::XsensEmulatorParams& e = {})
        : emu(e), mti(p, line) {
        line.dev = &emu;
    }
    // One 100 Hz recorded sample: rate of turn, acceleration, time, status.
    std::vector<uint8_t> recorded() {
        xbus::MtData2 m{};
        m.set(xbus::Field::kSampleTimeFine);
        m.sample_time_fine = stf += 100;
        m.set(xbus::Field::kStatusWord);
        m.status_word = 0x2000 | 0x80000;  // gyro Z clipped (docs/protocols/xbus.md §1.5)
        m.set(xbus::Field::kRateOfTurn);
        m.r(xbus::Field::kRateOfTurn).v = {0.1, -0.2, 10.5};
        m.set(xbus::Field::kAcceleration);
        m.r(xbus::Field::kAcceleration).v = {1.0, 2.0, 9.8};
        m.set(xbus::Field::kQuaternion);  // recorded but not asked for: must be dropped
        m.r(xbus::Field::kQuaternion).v = {1, 0, 0, 0};
        std::vector<uint8_t> out(512);
        out.resize(xbus::encode_mtdata2(m, out));
        return out;
    }
    // Advance by 10 ms steps: the device's output reaches the host, timers run.
    void run(int64_t duration_ns) {
        for (int64_t t = 0; t < duration_ns; t += 10'000'000) {
            now += 10'000'000;
            if (streaming_source) emu.on_recorded_sample(recorded());
            // Twice: bytes after a baud switch go out at the new rate in the same step.
            for (int k = 0; k < 2; ++k) {
                auto out = emu.output();
                if (out.empty()) continue;
                if (line.host_baud == emu.line_baud_bps()) mti.on_bytes(out, now, now);
                emu.consume(out.size());
            }
            mti.tick(now);
        }
    }
};

TEST(Mti30Device, ConfiguresAStreamingDeviceAndGetsWhatItAsked) {
    Bench b({.rate_hz = 100.0});
    b.mti.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming);
    EXPECT_EQ(b.mti.device_id(), 0x03680042u);
    EXPECT_EQ(b.emu.output_configuration().view().size(), 5u);
    EXPECT_EQ(b.mti.counters().configured, 1u);
    ASSERT_FALSE(b.line.samples.empty());
    const auto& s = b.line.samples.back().sample;
    EXPECT_TRUE(s.has_rate_of_turn && s.has_acceleration && s.has_packet_counter &&
                s.has_sample_time_fine && s.has_status_word);
    EXPECT_TRUE(s.gyro_clip[2]);
    EXPECT_FALSE(s.gyro_clip[0]);
    EXPECT_FLOAT_EQ(static_cast<float>(s.rate_of_turn_radps[2]), 10.5f);
    EXPECT_EQ(b.mti.counters().missing, 0u);
}

TEST(Mti30Device, SwitchesTheBaudRateWithSetBaudrateThenReset) {
    Bench b({.rate_hz = 400.0, .baud_bps = 460800});
    b.mti.on_open(b.now);
    b.run(2'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming) << to_string(b.mti.state());
    EXPECT_EQ(b.emu.line_baud_bps(), 460800u);
    EXPECT_EQ(b.line.host_baud, 460800u);
    EXPECT_EQ(b.emu.counters().resets, 1u);
}

TEST(Mti30Device, AMuteDeviceIsRetriedWithBackoffThenConfiguredWhenItAnswers) {
    Bench b({.rate_hz = 100.0}, {.answer_config = false});
    b.mti.on_open(b.now);
    b.run(3'000'000'000);
    EXPECT_NE(b.mti.state(), Mti30State::kStreaming);
    EXPECT_GE(b.mti.counters().config_failures, 1u);
    // 10 tries of 200 ms, then back-off: far fewer than one command per 10 ms.
    EXPECT_LE(b.mti.counters().config_attempts, 25u);
    b.emu.set_mute(false);
    b.run(10'000'000'000);
    EXPECT_EQ(b.mti.state(), Mti30State::kStreaming);
}

TEST(Mti30Device, DataStoppingIsStaleAndReconfigures) {
    Bench b({.rate_hz = 100.0});
    b.mti.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming);
    b.streaming_source = false;
    b.run(500'000'000);
    b.streaming_source = true;
    b.run(1'000'000'000);
    EXPECT_EQ(b.mti.state(), Mti30State::kStreaming);
    EXPECT_GE(b.mti.counters().stale, 1u);
    EXPECT_GE(b.mti.counters().reconnects, 1u);
    EXPECT_EQ(b.mti.counters().configured, b.mti.counters().reconnects + 1);
}

TEST(Mti30Device, AnotherDeviceFamilyIsRefused) {
    Bench b({.rate_hz = 100.0}, {.device_id = 0x01234567});
    b.mti.on_open(b.now);
    b.run(500'000'000);
    EXPECT_EQ(b.mti.state(), Mti30State::kWrongDevice);
    EXPECT_EQ(b.mti.counters().wrong_device, 1u);
}

TEST(Mti30Device, PacketCounterGapsAreCounted) {
    Bench b({.rate_hz = 100.0});
    b.mti.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming);
    // Lose three frames on the line.
    for (int i = 0; i < 3; ++i) {
        b.emu.on_recorded_sample(b.recorded());
        b.emu.consume(b.emu.output().size());
    }
    b.run(100'000'000);
    EXPECT_EQ(b.mti.counters().missing, 3u);
    EXPECT_EQ(b.mti.counters().gap_events, 1u);
}

}  // namespace

namespace {

// Health counts over the device's life: a reconnect must not wipe the framer's history.
TEST(Mti30Device, FramerCountersSurviveAReconnect) {
    Bench b({.rate_hz = 100.0});
    b.mti.on_open(b.now);
    b.run(500'000'000);
    const uint8_t junk[] = {0xFA, 0xFF, 0x36, 0x02, 0x00, 0x00, 0x00};  // bad checksum
    b.mti.on_bytes(junk, b.now, b.now);
    const auto before = b.mti.framer_counters();
    ASSERT_GE(before.checksum_errors, 1u);
    b.mti.on_lost(b.now);
    b.mti.on_open(b.now);
    b.run(500'000'000);
    const auto after = b.mti.framer_counters();
    EXPECT_GE(after.checksum_errors, before.checksum_errors);
    EXPECT_GT(after.frames, before.frames);
}

}  // namespace

namespace {

// After a reconfiguration (the device may have been reset) and after a far backward jump of
// the packet counter, counting starts again from the new value: no flood of reorders.
TEST(Mti30Device, CounterRestartIsNotCountedAsReorders) {
    Bench b({.rate_hz = 100.0});
    b.mti.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming);
    // The fake's own counter restarts as a reset device's would.
    b.emu = emulate::XsensEmulator(emulate::XsensEmulatorParams{});
    b.mti.on_lost(b.now);
    b.mti.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming);
    EXPECT_EQ(b.mti.counters().reorders, 0u);
    EXPECT_EQ(b.mti.counters().missing, 0u);
}

}  // namespace

namespace {

// A false start (preamble, BID, MID and a length of 64) just before the last frame of a
// burst: the lexer waits for 64 bytes that never come. Once the line has been quiet for
// partial_frame_timeout_ns the wait is given up and the valid frame behind it is handed on.
TEST(Mti30Device, FrameBehindAFalseStartIsReleasedWhenTheLineGoesQuiet) {
    Bench b({.rate_hz = 100.0});
    b.mti.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.mti.state(), Mti30State::kStreaming);
    b.streaming_source = false;
    const size_t before = b.line.samples.size();
    b.emu.on_recorded_sample(b.recorded());
    auto out = b.emu.output();
    std::vector<uint8_t> burst = {0xFA, 0xFF, 0x36, 0x40};
    burst.insert(burst.end(), out.begin(), out.end());
    b.emu.consume(out.size());
    b.mti.on_bytes(burst, b.now, b.now);
    b.mti.tick(b.now + 40'000'000);  // quiet, but not for long enough
    EXPECT_EQ(b.line.samples.size(), before);
    b.mti.tick(b.now + 60'000'000);
    ASSERT_EQ(b.line.samples.size(), before + 1);
    EXPECT_EQ(b.line.samples.back().recv_ns, b.now);  // the stamp of the chunk that held it
    EXPECT_EQ(b.mti.counters().partial_timeouts, 1u);
    // The stream goes on as before.
    b.streaming_source = true;
    b.run(100'000'000);
    EXPECT_GE(b.line.samples.size(), before + 10);
    EXPECT_EQ(b.mti.counters().partial_timeouts, 1u);
}

}  // namespace
