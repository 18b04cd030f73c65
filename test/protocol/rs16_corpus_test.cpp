// The fuzz seed corpora (test/fuzz/corpus/rs16, corpus/pcap) are made by the encoders here.
// The enabled test checks the committed files still decode; the disabled one rewrites them:
//   TUMBLE_WRITE_CORPUS=1 build/test/rs16_corpus_test --gtest_also_run_disabled_tests
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "pcap/pcap.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/ucwp.hpp"
#include "util/bytes.hpp"

namespace tumble::rs16 {
namespace {

const std::string kCorpus = TUMBLE_TEST_DATA "/../fuzz/corpus/";
constexpr int64_t kT0 = 1709294400LL * 1000000000LL;

std::vector<uint8_t> packet(auto encode) {
    std::vector<uint8_t> b(kPacketBytes);
    encode(std::span<uint8_t, kPacketBytes>(b.data(), kPacketBytes));
    return b;
}

Difop corpus_difop() {
    Difop d;
    d.top_frm = {0x06, 0x23, 0x06, 0x06, 0xA0};
    d.bot_frm = {0x08, 0x02, 0x09, 0x01, 0xF0};
    d.fov_start_cdeg = 24000;
    d.fov_end_cdeg = 8000;
    std::array<double, 16> deg{};
    for (size_t i = 0; i < 16; ++i) deg[i] = (i < 8 ? -1.0 : 1.0) * (15.0 - 2.0 * double(i % 8));
    d.vert_angle_raw = vert_angles_to_raw(deg);
    return d;
}

std::vector<uint8_t> corpus_msop(ReturnMode mode, double start_cdeg) {
    MsopBuildInput in;
    in.mode = mode;
    in.header_utc_ns = kT0;
    in.start_azimuth_cdeg = start_cdeg;
    in.block_step_cdeg = is_dual(mode) ? 20 : 40;
    for (size_t f = 0; f < 24; ++f)
        for (size_t l = 0; l < 16; ++l) in.range_m[f][l] = 0.3 + double(f + l);  // some < 0.4
    for (size_t b = 0; b < 12; ++b)
        for (size_t l = 0; l < 16; ++l) in.range2_m[b][l] = 50.0 + double(b);
    const MsopRaw raw = build_msop(in);
    return packet([&](auto out) { encode_msop(raw, out); });
}

std::vector<std::pair<std::string, std::vector<uint8_t>>> files() {
    const Difop d = corpus_difop();
    const auto difop = packet([&](auto out) { encode_difop(d, out); });
    const auto ucwp = packet([&](auto out) { encode_ucwp(*ucwp_from_difop(d, 1200, kT0), out); });
    const auto single = corpus_msop(ReturnMode::kStrongest, 35900);
    const auto dual = corpus_msop(ReturnMode::kDual, 100);
    std::vector<uint8_t> msop_then_difop = single;  // the fuzzer's "MSOP + DIFOP" input form
    msop_then_difop.insert(msop_then_difop.end(), difop.begin(), difop.end());
    pcap::Writer w(pcap::TimeResolution::kNano);
    pcap::UdpFrameSpec s;
    w.append_udp(kT0, s, difop);
    s.vlan_id = 7;
    w.append_udp(kT0 + 1332000, s, single);
    // A pcapng by hand: SHB, IDB (ns), one EPB with a short UDP frame.
    std::vector<uint8_t> ng;
    auto u32 = [&](uint32_t v) {
        ng.resize(ng.size() + 4);
        store_le32(&ng[ng.size() - 4], v);
    };
    u32(0x0A0D0D0A);
    u32(28);
    u32(0x1A2B3C4D);
    u32(1);
    u32(0xFFFFFFFF);
    u32(0xFFFFFFFF);
    u32(28);
    u32(1);
    u32(32);
    u32(1);
    u32(65535);
    u32(0x00010009);
    u32(9);
    u32(0);
    u32(32);
    std::vector<uint8_t> frame(pcap::udp_frame_bytes(4, false));
    const uint8_t pl[4] = {0x55, 0xAA, 0x05, 0x0A};
    pcap::build_udp_frame(pcap::UdpFrameSpec{}, pl, frame);
    const auto epb_len = static_cast<uint32_t>(32 + ((frame.size() + 3) & ~size_t{3}));
    u32(6);
    u32(epb_len);
    u32(0);
    u32(0x17B8);
    u32(0x12345678);
    u32(static_cast<uint32_t>(frame.size()));
    u32(static_cast<uint32_t>(frame.size()));
    ng.insert(ng.end(), frame.begin(), frame.end());
    while (ng.size() % 4) ng.push_back(0);
    u32(epb_len);
    return {{"rs16/msop_single.bin", single},
            {"rs16/msop_dual.bin", dual},
            {"rs16/difop.bin", difop},
            {"rs16/ucwp.bin", ucwp},
            {"rs16/msop_difop.bin", msop_then_difop},
            {"pcap/difop_msop_vlan.pcap", w.bytes()},
            {"pcap/one_epb.pcapng", ng}};
}

TEST(Rs16Corpus, DISABLED_Write) {
    if (!std::getenv("TUMBLE_WRITE_CORPUS")) GTEST_SKIP() << "set TUMBLE_WRITE_CORPUS=1";
    for (const auto& [name, bytes] : files()) {
        std::ofstream(kCorpus + name, std::ios::binary)
            .write(reinterpret_cast<const char*>(bytes.data()),
                   static_cast<std::streamsize>(bytes.size()));
    }
}

TEST(Rs16Corpus, CommittedFilesMatchTheEncoders) {
    for (const auto& [name, bytes] : files()) {
        std::ifstream f(kCorpus + name, std::ios::binary);
        ASSERT_TRUE(f) << name;
        const std::vector<uint8_t> got((std::istreambuf_iterator<char>(f)),
                                       std::istreambuf_iterator<char>());
        EXPECT_EQ(got, bytes) << name << ": regenerate with the disabled test";
    }
}

}  // namespace
}  // namespace tumble::rs16
