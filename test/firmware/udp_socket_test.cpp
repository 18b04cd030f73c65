// firmware/drivers/udp_socket over real UDP sockets on loopback: batches, kernel stamps on the
// one clock, source/size filtering with counters, a burst without loss, and the UCWP sender.
#include "drivers/udp_socket.hpp"

#include <gtest/gtest.h>
#include <poll.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include "drivers/mono_clock.hpp"
#include "util/bytes.hpp"

namespace {

using tumble::drivers::IoStatus;
using tumble::drivers::mono_now_ns;
using tumble::drivers::UdpDatagram;
using tumble::drivers::UdpReceiver;
using tumble::drivers::UdpReceiverConfig;
using tumble::drivers::UdpSender;
using tumble::drivers::UdpSenderConfig;

constexpr int64_t kMs = 1'000'000;

std::unique_ptr<UdpReceiver> make_receiver(const std::string& source = "127.0.0.1") {
    UdpReceiverConfig c;
    c.bind_address = "127.0.0.1";
    c.port = 0;  // ephemeral: tests run in parallel
    c.source_address = source;
    auto r = std::make_unique<UdpReceiver>(c);
    EXPECT_EQ(r->open(), IoStatus::kOk);
    return r;
}

UdpSender make_sender(const std::string& from, uint16_t port) {
    UdpSenderConfig c;
    c.bind_address = from;  // bound explicitly so the source address is the one we mean
    c.dest_address = "127.0.0.1";
    c.dest_port = port;
    UdpSender s(c);
    EXPECT_EQ(s.open(), IoStatus::kOk);
    return s;
}

// An MSOP-sized datagram carrying its sequence number.
std::vector<uint8_t> packet(uint32_t seq, std::size_t size = 1248) {
    std::vector<uint8_t> p(size);
    for (std::size_t i = 0; i < size; ++i) p[i] = static_cast<uint8_t>(i * 7 + seq);
    tumble::store_be32(p.data(), seq);
    return p;
}

void send_blocking(UdpSender& s, const std::vector<uint8_t>& p) {
    for (;;) {
        const auto r = s.send(p);
        if (r.status == IoStatus::kOk) return;
        ASSERT_EQ(r.status, IoStatus::kWouldBlock);
        pollfd pf{s.fd(), POLLOUT, 0};
        ::poll(&pf, 1, 100);
    }
}

// Receives until `want` datagrams or 2 s of silence.
std::vector<std::vector<uint8_t>> receive_n(UdpReceiver& r,
                                            std::size_t want,
                                            std::vector<UdpDatagram>* meta = nullptr) {
    std::vector<std::vector<uint8_t>> got;
    std::array<UdpDatagram, 64> batch{};
    while (got.size() < want) {
        std::size_t n = 0;
        const IoStatus st = r.receive(batch, 2000, &n);
        if (st == IoStatus::kTimeout) break;
        for (std::size_t i = 0; i < n; ++i) {
            got.emplace_back(batch[i].data, batch[i].data + batch[i].size);
            if (meta != nullptr) meta->push_back(batch[i]);
        }
    }
    return got;
}

TEST(UdpReceiver, BatchesArriveWholeAndInOrder) {
    auto rx = make_receiver();
    auto tx = make_sender("127.0.0.1", rx->bound_port());
    for (uint32_t s = 0; s < 50; ++s) send_blocking(tx, packet(s));
    const auto got = receive_n(*rx, 50);
    ASSERT_EQ(got.size(), 50u);
    for (uint32_t s = 0; s < 50; ++s) EXPECT_EQ(got[s], packet(s)) << s;
    // All 50 were queued before the first receive: recvmmsg took them in one or two calls.
    EXPECT_LE(rx->counters().batches, 2u);
    EXPECT_EQ(rx->counters().datagrams, 50u);
    EXPECT_EQ(rx->counters().bytes, 50u * 1248u);
    // SO_TIMESTAMPNS (or SO_TIMESTAMP where only that exists, e.g. qemu-user) delivered a
    // stamp for every datagram.
    EXPECT_NE(rx->stamp_mode(), tumble::drivers::StampMode::kNone);
    RecordProperty("stamp_mode_ns", rx->stamp_mode() == tumble::drivers::StampMode::kNanoseconds);
    EXPECT_EQ(rx->counters().no_timestamp, 0u);
}

TEST(UdpReceiver, KernelStampsOnTheMonotonicClock) {
    auto rx = make_receiver();
    auto tx = make_sender("127.0.0.1", rx->bound_port());
    std::vector<int64_t> sent_ns;
    std::vector<UdpDatagram> meta;
    for (uint32_t s = 0; s < 20; ++s) {
        sent_ns.push_back(mono_now_ns());
        send_blocking(tx, packet(s));
        receive_n(*rx, 1, &meta);
        tumble::drivers::sleep_until_mono_ns(mono_now_ns() + 2 * kMs);
    }
    ASSERT_EQ(meta.size(), 20u);
    std::vector<int64_t> latency;
    for (std::size_t i = 0; i < meta.size(); ++i) {
        const UdpDatagram& d = meta[i];
        EXPECT_NE(d.kernel_realtime_ns, 0);
        // The kernel stamped it after we sent and before we read it. 0.5 ms slack: the
        // offset sample's own uncertainty (the window tolerance of RealtimeMonoMap).
        EXPECT_GE(d.recv_mono_ns, sent_ns[i] - kMs / 2);
        EXPECT_LE(d.recv_mono_ns, d.user_mono_ns + kMs / 2);
        // Close to user space: 200 ms bounds a loaded 2-core CI machine under qemu, and still
        // catches a realtime stamp used as monotonic (decades apart) or a wrong offset sign.
        EXPECT_LT(d.user_mono_ns - d.recv_mono_ns, 200 * kMs);
        if (i > 0) {
            EXPECT_GT(d.recv_mono_ns, meta[i - 1].recv_mono_ns);
        }
        latency.push_back(d.user_mono_ns - d.recv_mono_ns);
    }
    std::sort(latency.begin(), latency.end());
    RecordProperty("median_kernel_to_user_us", std::to_string(latency[10] / 1000));
    EXPECT_EQ(rx->counters().stamp_fallbacks, 0u);
    EXPECT_EQ(rx->clock_map().steps(), 0);
}

TEST(UdpReceiver, ForeignSourceWrongSizeAndTruncatedAreCounted) {
    auto rx = make_receiver("127.0.0.1");
    auto good = make_sender("127.0.0.1", rx->bound_port());
    auto foreign = make_sender("127.0.0.2", rx->bound_port());
    send_blocking(foreign, packet(1));
    send_blocking(foreign, packet(2));
    send_blocking(good, packet(3, 1000));  // wrong size
    send_blocking(good, packet(4, 1249));  // one byte too many
    send_blocking(good, packet(5, 3000));  // beyond the 2048-byte slot: truncated
    send_blocking(good, packet(6));        // the lidar's
    const auto got = receive_n(*rx, 1);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0], packet(6));
    const auto& c = rx->counters();
    EXPECT_EQ(c.foreign_source, 2u);
    EXPECT_EQ(c.wrong_size, 2u);
    EXPECT_EQ(c.truncated, 1u);
    EXPECT_EQ(c.datagrams, 1u);
}

TEST(UdpReceiver, BurstOfThousandWithoutLoss) {
    auto rx = make_receiver();
    // A loopback 1248-byte datagram costs ~2.3 KiB of buffer (skb truesize); 1000 need
    // ~2.3 MiB. getsockopt reports twice the usable size.
    RecordProperty("rcvbuf_granted_bytes", std::to_string(rx->rcvbuf_granted_bytes()));
    if (rx->rcvbuf_granted_bytes() < 6 * 1024 * 1024) {
        GTEST_SKIP() << "receive buffer granted only " << rx->rcvbuf_granted_bytes()
                     << " bytes (raise net.core.rmem_max or run with CAP_NET_ADMIN, see "
                        "docs/deploy-drivers.md)";
    }
    auto tx = make_sender("127.0.0.1", rx->bound_port());
    for (uint32_t s = 0; s < 1000; ++s) send_blocking(tx, packet(s));
    const auto got = receive_n(*rx, 1000);
    ASSERT_EQ(got.size(), 1000u);
    for (uint32_t s = 0; s < 1000; ++s) {
        ASSERT_EQ(tumble::load_be32(got[s].data()), s);
    }
    EXPECT_EQ(got[999], packet(999));
    EXPECT_GE(rx->counters().batches, 1000u / 64u);  // kBatch per call at most
}

TEST(UdpSender, SendsUcwpToTheConfiguredPort) {
    auto rx = make_receiver("");  // any source
    UdpSenderConfig c;
    c.dest_address = "127.0.0.1";
    c.dest_port = rx->bound_port();
    UdpSender tx(c);
    ASSERT_EQ(tx.open(), IoStatus::kOk);
    // UCWP: 1248 bytes, header AA 00 FF 11 22 22 AA AA, motor speed 600 rpm = 02 58
    // (docs/protocols/rs16.md §4.2).
    std::vector<uint8_t> ucwp(1248, 0);
    const uint8_t hdr[] = {0xAA, 0x00, 0xFF, 0x11, 0x22, 0x22, 0xAA, 0xAA, 0x02, 0x58};
    std::memcpy(ucwp.data(), hdr, sizeof hdr);
    ASSERT_EQ(tx.send(ucwp).status, IoStatus::kOk);
    std::vector<UdpDatagram> meta;
    const auto got = receive_n(*rx, 1, &meta);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0], ucwp);
    EXPECT_EQ(meta[0].source_ip, 0x7F000001u);
    EXPECT_EQ(tx.sent(), 1u);
}

TEST(UdpReceiver, BadConfigurationIsAnError) {
    UdpReceiverConfig c;
    c.bind_address = "127.0.0.1";
    c.port = 0;
    c.source_address = "192.168.1.300";
    UdpReceiver r(c);
    EXPECT_EQ(r.open(), IoStatus::kInvalid);
    auto first = make_receiver();
    UdpReceiverConfig same;
    same.bind_address = "127.0.0.1";
    same.port = first->bound_port();
    UdpReceiver second(same);
    EXPECT_EQ(second.open(), IoStatus::kBusy);  // the port is taken
}

}  // namespace
