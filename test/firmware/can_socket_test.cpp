// firmware/drivers/can_socket: SAAVE frames (common/can) through the SocketCAN driver, over a
// socketpair(AF_UNIX, SOCK_SEQPACKET) carrying struct can_frame records, and over vcan0 when
// the machine has one.
#include "drivers/can_socket.hpp"

#include <gtest/gtest.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

#include "can/saave_frames.hpp"

namespace {

namespace can = tumble::can;
using tumble::drivers::CanConfig;
using tumble::drivers::CanSocket;
using tumble::drivers::FdHandle;
using tumble::drivers::from_can_frame;
using tumble::drivers::IoStatus;
using tumble::drivers::to_can_frame;

struct Pair {
    CanSocket a{CanConfig{}};
    CanSocket b{CanConfig{}};
    Pair() {
        int fds[2] = {-1, -1};
        EXPECT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, fds), 0);
        a.adopt(FdHandle(fds[0]));
        b.adopt(FdHandle(fds[1]));
    }
};

can::SaaveRate sample_rate() {
    can::SaaveRate r;
    r.omega_radps = {12.5, -19.25, 0.004};
    r.valid = {true, true, true};
    r.counter = 9;
    return r;
}

TEST(CanSocket, SaaveFramesOverSocketpair) {
    Pair p;
    can::SaaveStatus st;
    st.saturated = {true, false, false};
    st.source = {can::AxisSource::kEstimate, can::AxisSource::kGyro, can::AxisSource::kGyro};
    st.healthy = true;
    st.counter = 9;
    st.packet_counter = 4242;
    ASSERT_EQ(p.a.send(to_can_frame(can::encode(st).frame)), IoStatus::kOk);
    ASSERT_EQ(p.a.send(to_can_frame(can::encode(sample_rate()).frame)), IoStatus::kOk);

    can_frame cf{};
    ASSERT_EQ(p.b.receive(&cf, 1000), IoStatus::kOk);
    EXPECT_EQ(cf.can_id, 0x120u);
    EXPECT_EQ(cf.len, 8);
    can::Frame f;
    ASSERT_TRUE(from_can_frame(cf, &f));
    can::SaaveStatus st_back;
    ASSERT_EQ(can::decode(f, &st_back), can::DecodeStatus::kOk);
    EXPECT_EQ(st_back.saturated, st.saturated);
    EXPECT_EQ(st_back.source, st.source);
    EXPECT_EQ(st_back.packet_counter, 4242);

    ASSERT_EQ(p.b.receive(&cf, 1000), IoStatus::kOk);
    ASSERT_TRUE(from_can_frame(cf, &f));
    can::SaaveRate r_back;
    ASSERT_EQ(can::decode(f, &r_back), can::DecodeStatus::kOk);
    EXPECT_DOUBLE_EQ(r_back.omega_radps[0], 12.5);
    EXPECT_DOUBLE_EQ(r_back.omega_radps[1], -19.25);
    EXPECT_DOUBLE_EQ(r_back.omega_radps[2], 0.004);
    EXPECT_EQ(r_back.counter, 9);
    EXPECT_EQ(p.a.counters().frames_out, 2u);
    EXPECT_EQ(p.b.counters().frames_in, 2u);
}

TEST(CanSocket, ShortRecordTimeoutAndPeerClose) {
    Pair p;
    const uint8_t junk[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    ASSERT_EQ(p.a.write(junk).status, IoStatus::kOk);
    can_frame cf{};
    EXPECT_EQ(p.b.receive(&cf, 1000), IoStatus::kInvalid);
    EXPECT_EQ(p.b.counters().short_reads, 1u);
    EXPECT_EQ(p.b.receive(&cf, 20), IoStatus::kTimeout);
    p.a.close();
    EXPECT_EQ(p.b.receive(&cf, 1000), IoStatus::kLost);
}

TEST(CanSocket, ExtendedRtrAndErrorFramesAreNotSaaveFrames) {
    can::Frame f;
    can_frame cf{};
    cf.can_id = 0x120 | CAN_EFF_FLAG;
    EXPECT_FALSE(from_can_frame(cf, &f));
    cf.can_id = 0x120 | CAN_RTR_FLAG;
    EXPECT_FALSE(from_can_frame(cf, &f));
    cf.can_id = CAN_ERR_FLAG;
    EXPECT_FALSE(from_can_frame(cf, &f));
}

TEST(CanSocket, UnknownInterfaceIsAClearError) {
    CanSocket s(CanConfig{"nosuchcan9"});
    const IoStatus st = s.open();
    // kNotFound with the can module loaded; kUnsupported where the kernel has no PF_CAN.
    EXPECT_TRUE(st == IoStatus::kNotFound || st == IoStatus::kUnsupported)
        << tumble::drivers::to_string(st);
    EXPECT_FALSE(s.is_open());
    EXPECT_EQ(CanSocket(CanConfig{"this-name-is-too-long-for-ifnamsiz"}).open(),
              IoStatus::kInvalid);
}

TEST(CanSocket, Vcan0WhenPresent) {
    if (::if_nametoindex("vcan0") == 0) {
        GTEST_SKIP() << "no vcan0 (modprobe vcan && ip link add dev vcan0 type vcan && "
                        "ip link set up vcan0)";
    }
    CanSocket tx(CanConfig{"vcan0"});
    CanSocket rx(CanConfig{"vcan0"});
    ASSERT_EQ(tx.open(), IoStatus::kOk);
    ASSERT_EQ(rx.open(), IoStatus::kOk);
    ASSERT_EQ(tx.send(to_can_frame(can::encode(sample_rate()).frame)), IoStatus::kOk);
    can_frame cf{};
    // Other traffic on a shared vcan0 is skipped until ours arrives.
    for (int i = 0; i < 100; ++i) {
        ASSERT_EQ(rx.receive(&cf, 1000), IoStatus::kOk);
        if (cf.can_id == can::kSaaveRateId) break;
    }
    can::Frame f;
    ASSERT_TRUE(from_can_frame(cf, &f));
    can::SaaveRate back;
    ASSERT_EQ(can::decode(f, &back), can::DecodeStatus::kOk);
    EXPECT_DOUBLE_EQ(back.omega_radps[1], -19.25);
}

}  // namespace
