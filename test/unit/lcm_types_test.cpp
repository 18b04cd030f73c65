// The generated rig types: encode/decode round trips, an LCM log written and read back with
// LCM's own log API, and a real publish/subscribe over UDP multicast on loopback.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "lcm/channels.hpp"
#include "lcm/decode.hpp"
#include "rig/calibration_t.hpp"
#include "rig/clock_map_t.hpp"
#include "rig/health_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/lidar_packet_v1_t.hpp"
#include "rig/pose_t.hpp"
#include "rig/saave_state_t.hpp"

namespace {

template <typename T>
T round_trip(const T& in) {
    std::vector<uint8_t> buf(static_cast<size_t>(in.getEncodedSize()));
    EXPECT_EQ(in.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
    T out;
    EXPECT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())),
              static_cast<int>(buf.size()));
    return out;
}

rig::lidar_packet_t make_packet(std::mt19937& rng, int64_t seq) {
    rig::lidar_packet_t p{};
    p.recv_ns = 1'000'000'000'000 + seq * 1'332'000;
    p.recv_user_ns = p.recv_ns + 20'000;
    p.device_time_ns = 1'700'000'000'000'000'000 + seq;
    p.t_ns = p.recv_ns - 1'332'000;
    p.seq = seq;
    p.src_port = 6699;
    p.dst_port = 6699;
    p.src_ip = static_cast<int32_t>(0xC0A801C8u);  // 192.168.1.200
    p.len = 1248;
    p.data.resize(1248);
    for (auto& b : p.data) b = static_cast<uint8_t>(rng());
    return p;
}

rig::calibration_t make_calibration() {
    rig::calibration_t c{};
    c.mono_ns = 5;
    c.rig_name = "paper-cage";
    c.com_rig_m[0] = 0.01;
    c.com_rig_m[1] = -0.02;
    c.com_rig_m[2] = 0.03;
    c.mass_kg = 5.5;
    c.num_sensors = 2;
    c.sensors.resize(2);
    c.sensors[0].name = "rs16";
    c.sensors[1].name = "mti30";
    c.sensors[1].q_rig_sensor_wxyz[0] = 1.0;
    c.num_imus = 1;
    c.imus.resize(1);
    c.imus[0].name = "mti30";
    c.imus[0].lever_arm_imu_m[1] = -0.085;
    c.imus[0].gyro_saturation_radps = 10.5;
    c.imus[0].rate_hz = 100.0;
    c.lidar_rpm = 600;
    c.cage_min_lidar_m[0] = -0.5;
    c.cage_max_lidar_m[0] = 0.5;
    return c;
}

TEST(LcmTypes, LidarPacketRoundTripKeepsEveryByte) {
    std::mt19937 rng(7);
    const auto in = make_packet(rng, 42);
    const auto out = round_trip(in);
    EXPECT_EQ(out.data, in.data);
    EXPECT_EQ(out.recv_ns, in.recv_ns);
    EXPECT_EQ(out.src_ip, in.src_ip);
    EXPECT_EQ(out.seq, 42);
}

// lcm-gen structs leave members uninitialised; every message is value-initialised ({}).
TEST(LcmTypes, ImuSampleRoundTrip) {
    rig::imu_sample_t s{};
    s.device = rig::imu_sample_t::DEVICE_MTI30;
    s.recv_ns = 123;
    s.packet_counter = 65535;
    s.gyro_radps[2] = 10.5;
    s.accel_mps2[0] = -199.9;
    s.gyro_clip[2] = 1;
    s.raw_len = 3;
    s.raw = {0xFA, 0xFF, 0x36};
    const auto out = round_trip(s);
    EXPECT_EQ(int{out.device},
              int{rig::imu_sample_t::DEVICE_MTI30});  // lcm-gen constants have no out-of-line
                                                      // definition: copy them
    EXPECT_EQ(out.gyro_radps[2], 10.5);
    EXPECT_EQ(out.accel_mps2[0], -199.9);
    EXPECT_TRUE(out.gyro_clip[2]);
    EXPECT_FALSE(out.gyro_clip[0]);
    EXPECT_EQ(out.raw, s.raw);
}

TEST(LcmTypes, NestedTypesRoundTrip) {
    const auto c = round_trip(make_calibration());
    EXPECT_EQ(c.rig_name, "paper-cage");
    ASSERT_EQ(c.sensors.size(), 2u);
    EXPECT_EQ(c.sensors[1].name, "mti30");
    ASSERT_EQ(c.imus.size(), 1u);
    EXPECT_EQ(c.imus[0].lever_arm_imu_m[1], -0.085);

    rig::health_t h{};
    h.num_devices = 1;
    h.devices.resize(1);
    h.devices[0].name = "vn100";
    h.devices[0].checksum_errors = 17;
    h.log_state = "disk-full";
    const auto h2 = round_trip(h);
    EXPECT_EQ(h2.devices.at(0).checksum_errors, 17);
    EXPECT_EQ(h2.log_state, "disk-full");

    rig::clock_map_t m{};
    m.num_devices = 2;
    m.device = {"mti30", "vn100"};
    m.device_offset_ns = {1.5, -2.5};
    m.device_drift_ppm = {10, -20};
    EXPECT_EQ(round_trip(m).device_offset_ns, m.device_offset_ns);

    rig::saave_state_t st{};
    st.cov_rad2ps2[4] = 3.65;
    st.source[1] = rig::saave_state_t::SOURCE_ESTIMATE;
    const auto st2 = round_trip(st);
    EXPECT_EQ(st2.cov_rad2ps2[4], 3.65);
    EXPECT_EQ(int{st2.source[1]}, int{rig::saave_state_t::SOURCE_ESTIMATE});

    rig::pose_t p{};
    p.q_map_lidar_wxyz[0] = 1.0;
    EXPECT_EQ(round_trip(p).q_map_lidar_wxyz[0], 1.0);
}

// A decoder that sees a different type on a channel must refuse it (LCM's fingerprint).
TEST(LcmTypes, FingerprintRejectsWrongType) {
    const auto c = make_calibration();
    std::vector<uint8_t> buf(static_cast<size_t>(c.getEncodedSize()));
    c.encode(buf.data(), 0, static_cast<int>(buf.size()));
    rig::lidar_packet_t p;
    EXPECT_LT(p.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
}

TEST(LcmTypes, LogFileWriteAndReadBack) {
    // CTest runs each case as its own process, and two build trees may test at once: the pid
    // keeps the file this process's own.
    const std::string path =
        ::testing::TempDir() + "/lcm_types_test_" + std::to_string(::getpid()) + ".lcm";
    std::mt19937 rng(11);
    std::vector<rig::lidar_packet_t> sent;
    {
        lcm::LogFile log(path, "w");
        ASSERT_TRUE(log.good());
        for (int i = 0; i < 50; ++i) {
            sent.push_back(make_packet(rng, i));
            std::vector<uint8_t> buf(static_cast<size_t>(sent.back().getEncodedSize()));
            sent.back().encode(buf.data(), 0, static_cast<int>(buf.size()));
            lcm::LogEvent ev;
            ev.eventnum = i;
            ev.timestamp = sent.back().recv_ns / 1000;
            ev.channel = tumble::channels::kRs16Msop;
            ev.datalen = static_cast<int32_t>(buf.size());
            ev.data = buf.data();
            ASSERT_EQ(log.writeEvent(&ev), 0);
        }
    }
    lcm::LogFile log(path, "r");
    ASSERT_TRUE(log.good());
    size_t n = 0;
    while (const lcm::LogEvent* ev = log.readNextEvent()) {
        ASSERT_LT(n, sent.size());
        EXPECT_EQ(ev->channel, tumble::channels::kRs16Msop);
        rig::lidar_packet_t p{};
        ASSERT_EQ(p.decode(ev->data, 0, ev->datalen), ev->datalen);
        EXPECT_EQ(p.data, sent[n].data);
        EXPECT_EQ(ev->timestamp, sent[n].recv_ns / 1000);
        ++n;
    }
    EXPECT_EQ(n, sent.size());
    std::remove(path.c_str());
}

class Receiver {
  public:
    void on(const lcm::ReceiveBuffer*, const std::string&, const rig::imu_sample_t* s) {
        got.push_back(s->packet_counter);
    }
    std::vector<int32_t> got;
};

// Real LCM over UDP multicast on loopback (ttl=0 keeps it on this host).
TEST(LcmTypes, PublishSubscribeOverUdpMulticast) {
    const std::string channel = "TEST_IMU_" + std::to_string(::getpid());
    lcm::LCM lcm("udpm://239.255.76.67:7667?ttl=0");
    ASSERT_TRUE(lcm.good());
    Receiver r;
    lcm.subscribe(channel, &Receiver::on, &r);
    for (int i = 0; i < 20; ++i) {
        rig::imu_sample_t s{};
        s.packet_counter = i;
        s.raw_len = 0;
        ASSERT_EQ(lcm.publish(channel, &s), 0);
        lcm.handleTimeout(50);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (r.got.size() < 20 && std::chrono::steady_clock::now() < deadline) lcm.handleTimeout(20);
    ASSERT_EQ(r.got.size(), 20u);
    for (int i = 0; i < 20; ++i) EXPECT_EQ(r.got[static_cast<size_t>(i)], i);
}

}  // namespace

namespace {

// The encoded bytes of a message.
template <class Msg>
std::vector<uint8_t> encoded(const Msg& m) {
    std::vector<uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
}

// kByteCountAt (lcm/decode.hpp) is where the generated code puts the count: a count of 0x5AA5
// there, and a damaged one is refused before any allocation.
template <class Msg, class Count>
void expect_count_at(Msg m, Count Msg::*count, std::vector<uint8_t> Msg::*bytes) {
    m.*count = 0x5AA5;
    (m.*bytes).assign(0x5AA5, 7);
    std::vector<uint8_t> b = encoded(m);
    const auto at = static_cast<std::size_t>(tumble::lcmmsg::kByteCountAt<Msg>);
    EXPECT_EQ(b[at + 2], 0x5A);
    EXPECT_EQ(b[at + 3], 0xA5);
    Msg out{};
    EXPECT_TRUE(tumble::lcmmsg::decode_exact(std::span<const uint8_t>(b), out));
    for (const uint8_t top : {uint8_t{0x7F}, uint8_t{0xFF}}) {  // near 2^31, and negative
        b[at] = top;
        EXPECT_FALSE(tumble::lcmmsg::decode_exact(std::span<const uint8_t>(b), out));
    }
}

TEST(LcmTypes, DamagedByteCountIsRefusedBeforeAllocating) {
    expect_count_at(rig::imu_sample_t{}, &rig::imu_sample_t::raw_len, &rig::imu_sample_t::raw);
    expect_count_at(rig::lidar_packet_t{}, &rig::lidar_packet_t::len, &rig::lidar_packet_t::data);
    expect_count_at(
        rig::lidar_packet_v1_t{}, &rig::lidar_packet_v1_t::len, &rig::lidar_packet_v1_t::data);
}

}  // namespace
