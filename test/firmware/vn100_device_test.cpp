// The VN-100 device state machine against the VN-100 emulator, back to back in-process with
// simulated time; bytes cross only when both ends run at the same baud rate.
#include "devices/vn100/vn100_device.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "emulate/vn100_emulator.hpp"

namespace {

using namespace tumble;
using devices::Vn100Device;
using devices::Vn100State;

struct Line : devices::Vn100Io {
    emulate::Vn100Emulator* dev = nullptr;
    uint32_t host_baud = 115200;
    std::vector<devices::Vn100Sample> samples;
    bool write(std::span<const uint8_t> b) override {
        if (host_baud == dev->line_baud_bps()) dev->on_host_bytes(b);
        return true;
    }
    bool set_baud(uint32_t bps) override {
        host_baud = bps;
        return true;
    }
    void on_sample(const devices::Vn100Sample& s) override { samples.push_back(s); }
};

struct Bench {
    emulate::Vn100Emulator emu;
    Line line;
    Vn100Device vn;
    int64_t now = 5'000'000'000;
    uint64_t t_startup = 1'000'000'000;
    bool source_on = true;

    Bench(const devices::Vn100Params& p, const emulate::Vn100EmulatorParams& e = {})
        : emu(e), vn(p, line) {
        line.dev = &emu;
    }
    std::vector<uint8_t> recorded() {
        vn100::Packet pk{};
        pk.sel.add(0, vn100::common::kTimeStartup);
        pk.sel.add(2,
                   vn100::imu::kAccel | vn100::imu::kAngularRate | vn100::imu::kSensSat |
                       vn100::imu::kTemp);
        pk.common.time_startup_ns = t_startup += 10'000'000;
        pk.imu.accel_mps2[2] = 9.81f;
        pk.imu.angular_rate_radps[0] = 12.5f;
        pk.imu.sens_sat = 1u << 6;  // gyro X saturated
        std::vector<uint8_t> out(700);
        out.resize(vn100::encode_packet(pk, out));
        return out;
    }
    void run(int64_t duration_ns) {
        for (int64_t t = 0; t < duration_ns; t += 10'000'000) {
            now += 10'000'000;
            if (source_on) emu.on_recorded_packet(recorded(), now);
            for (int k = 0; k < 2; ++k) {
                auto out = emu.output();
                if (out.empty()) continue;
                if (line.host_baud == emu.line_baud_bps()) vn.on_bytes(out, now, now);
                emu.consume(out.size());
            }
            vn.tick(now);
        }
    }
};

TEST(Vn100Device, ConfiguresBinaryOutputAndStreamsIt) {
    Bench b({.rate_hz = 100.0});
    b.vn.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.vn.state(), Vn100State::kStreaming) << to_string(b.vn.state());
    EXPECT_EQ(b.emu.binary_output(), b.vn.requested_output());
    EXPECT_EQ(b.vn.requested_output().rate_divisor, 8);  // 800 / 100 Hz
    ASSERT_FALSE(b.line.samples.empty());
    const auto& s = b.line.samples.back().sample;
    EXPECT_TRUE(s.has_angular_rate && s.has_accel && s.has_time_startup && s.has_sens_sat);
    EXPECT_TRUE(s.gyro_sat[0]);
    EXPECT_FALSE(s.gyro_sat[1]);
    EXPECT_EQ(s.angular_rate_radps[0], 12.5f);
    EXPECT_EQ(b.vn.counters().gap_events, 0u);
    EXPECT_EQ(b.vn.counters().vn_errors, 0u);
}

TEST(Vn100Device, SwitchesBaudThroughRegisterFive) {
    Bench b({.rate_hz = 200.0, .baud_bps = 230400});
    b.vn.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.vn.state(), Vn100State::kStreaming) << to_string(b.vn.state());
    EXPECT_EQ(b.emu.line_baud_bps(), 230400u);
    EXPECT_EQ(b.line.host_baud, 230400u);
}

TEST(Vn100Device, AMuteDeviceBacksOffAndIsConfiguredWhenItAnswers) {
    Bench b({.rate_hz = 100.0}, {.answer_config = false});
    b.vn.on_open(b.now);
    b.run(3'000'000'000);
    EXPECT_NE(b.vn.state(), Vn100State::kStreaming);
    EXPECT_GE(b.vn.counters().config_failures, 1u);
    b.emu.set_mute(false);
    b.run(10'000'000'000);
    EXPECT_EQ(b.vn.state(), Vn100State::kStreaming);
}

TEST(Vn100Device, VnErrIsCountedAndRetried) {
    // The device refuses the binary output register: $VNERR,07 to every try.
    Bench b({.rate_hz = 100.0}, {.refuse_register = 75});
    b.vn.on_open(b.now);
    b.run(3'000'000'000);
    EXPECT_GE(b.vn.counters().vn_errors, 1u);
    EXPECT_EQ(b.vn.counters().last_error_code, 7);  // invalid parameter
    EXPECT_NE(b.vn.state(), Vn100State::kStreaming);
}

TEST(Vn100Device, StaleDataReconfiguresAndTimeGapsAreCounted) {
    Bench b({.rate_hz = 100.0});
    b.vn.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.vn.state(), Vn100State::kStreaming);
    for (int i = 0; i < 2; ++i) b.recorded();  // two samples never sent: a gap of 2
    b.run(50'000'000);
    EXPECT_EQ(b.vn.counters().gap_events, 1u);
    EXPECT_EQ(b.vn.counters().missing, 2u);
    b.source_on = false;
    b.run(400'000'000);
    b.source_on = true;
    b.run(1'000'000'000);
    EXPECT_EQ(b.vn.state(), Vn100State::kStreaming);
    EXPECT_GE(b.vn.counters().stale, 1u);
    EXPECT_GE(b.vn.counters().reconnects, 1u);
}

}  // namespace

namespace {

TEST(Vn100Device, TimeStartupGoingFarBackIsARestart) {
    Bench b({.rate_hz = 100.0});
    b.vn.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.vn.state(), Vn100State::kStreaming);
    b.t_startup = 0;  // the device restarted: its clock starts again near zero
    b.run(500'000'000);
    EXPECT_EQ(b.vn.counters().time_restarts, 1u);
    EXPECT_EQ(b.vn.counters().reorders, 0u);
    EXPECT_EQ(b.vn.counters().gap_events, 0u);
}

}  // namespace

namespace {

// Mti30Device's test of the same name: a false sync whose group byte promises a long packet
// holds the last frame of a burst until the line has been quiet for the timeout.
TEST(Vn100Device, FrameBehindAFalseStartIsReleasedWhenTheLineGoesQuiet) {
    Bench b({.rate_hz = 100.0});
    b.vn.on_open(b.now);
    b.run(1'000'000'000);
    ASSERT_EQ(b.vn.state(), Vn100State::kStreaming);
    b.source_on = false;
    const size_t before = b.line.samples.size();
    b.emu.on_recorded_packet(b.recorded(), b.now);
    auto out = b.emu.output();
    // Sync, group byte 0x01 (common), field word 0x00FF: the first eight common outputs, a
    // 106-byte packet, longer than the frame behind it.
    std::vector<uint8_t> burst = {0xFA, 0x01, 0xFF, 0x00};
    burst.insert(burst.end(), out.begin(), out.end());
    b.emu.consume(out.size());
    b.vn.on_bytes(burst, b.now, b.now);
    b.vn.tick(b.now + 40'000'000);
    EXPECT_EQ(b.line.samples.size(), before);
    b.vn.tick(b.now + 60'000'000);
    ASSERT_EQ(b.line.samples.size(), before + 1);
    EXPECT_EQ(b.line.samples.back().recv_ns, b.now);
    EXPECT_EQ(b.vn.counters().partial_timeouts, 1u);
    b.source_on = true;
    b.run(100'000'000);
    EXPECT_GE(b.line.samples.size(), before + 10);
}

}  // namespace
