// rigreplay's no-I/O parts (common/emulate: fault plan, RS-16 emulator, replay sources, the
// IMU emulators' recorded-stream passthrough) and the binary's command line and bench mode.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "capture/serial_capture.hpp"
#include "emulate/fault_plan.hpp"
#include "emulate/replay_source.hpp"
#include "emulate/rs16_emulator.hpp"
#include "emulate/vn100_emulator.hpp"
#include "emulate/xsens_emulator.hpp"
#include "pcap/pcap.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/ucwp.hpp"
#include "util/bytes.hpp"

namespace {

using namespace tumble;
using emulate::FaultKind;
using emulate::parse_fault;

std::vector<uint8_t> read_bytes(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(RigreplayFaults, ParsesEveryFormAndNamesWhatIsWrong) {
    std::string err;
    auto f = parse_fault("drop:rs16:rate=0.01", 0, &err);
    ASSERT_TRUE(f) << err;
    EXPECT_EQ(f->kind, FaultKind::kDrop);
    EXPECT_DOUBLE_EQ(f->rate, 0.01);
    EXPECT_EQ(f->seed, 1u);
    f = parse_fault("stall:mti30:at=3s:for=0.5s", 2, &err);
    ASSERT_TRUE(f) << err;
    EXPECT_EQ(*f->at_ns, 3'000'000'000);
    EXPECT_EQ(*f->for_ns, 500'000'000);
    EXPECT_EQ(f->seed, 3u);
    f = parse_fault("corrupt:vn100:at=250ms", 0, &err);
    ASSERT_TRUE(f) << err;
    EXPECT_EQ(f->count, 1u);  // at= alone: one unit
    f = parse_fault("mute:mti30", 0, &err);
    ASSERT_TRUE(f) << err;
    EXPECT_EQ(*f->at_ns, 0);
    EXPECT_FALSE(f->for_ns);
    ASSERT_TRUE(parse_fault("unplug:vn100:at=2s:for=1s", 0, &err)) << err;
    ASSERT_TRUE(parse_fault("dup:rs16:at=1:count=4:seed=9", 0, &err)) << err;

    const std::pair<const char*, const char*> bad[] = {
        {"drop", "KIND:DEVICE"},
        {"explode:rs16:rate=0.1", "unknown kind"},
        {"drop:lidar:rate=0.1", "unknown device"},
        {"drop:rs16:rate=1.5", "rate"},
        {"drop:rs16", "needs rate= or at="},
        {"drop:rs16:for=1s", "for= needs at="},
        {"reorder:mti30:rate=0.1", "rs16 datagrams only"},
        {"unplug:rs16:at=1s:for=1s", "serial devices"},
        {"stall:vn100:at=1s", "needs at= and for="},
        {"drop:rs16:at=x", "bad time"},
        {"drop:rs16:rate=0.1:count=3", "not both"},
        {"drop:rs16:at=1s:colour=red", "unknown key"},
    };
    for (const auto& [text, why] : bad) {
        err.clear();
        EXPECT_FALSE(parse_fault(text, 0, &err)) << text;
        EXPECT_NE(err.find(why), std::string::npos) << text << " -> " << err;
        EXPECT_NE(err.find(text), std::string::npos) << "the message names the argument";
    }
}

TEST(RigreplayFaults, CountWindowAndRateFaultsHitWhatTheySay) {
    std::string err;
    emulate::FaultInjector inj;
    inj.add(*parse_fault("drop:rs16:at=1s:count=3", 0, &err));
    inj.add(*parse_fault("dup:rs16:at=2s:for=100ms", 1, &err));
    int drops = 0, dups = 0;
    for (int64_t t = 0; t < 3'000'000'000; t += 10'000'000) {  // one unit per 10 ms
        const auto u = inj.on_unit(t);
        drops += u.drop;
        dups += u.duplicate;
        if (u.drop) {
            EXPECT_GE(t, 1'000'000'000);
        }
        if (u.duplicate) {
            EXPECT_TRUE(t >= 2'000'000'000 && t < 2'100'000'000);
        }
    }
    EXPECT_EQ(drops, 3);
    EXPECT_EQ(dups, 10);  // every unit of the 100 ms window

    // Rate: binomial(20000, 0.05) has sd 31; 5 sd is the bound. Same seed, same units.
    const auto picks = [&](uint64_t seed) {
        emulate::FaultInjector a;
        auto s = *parse_fault("corrupt:mti30:rate=0.05", 0, &err);
        s.seed = seed;
        a.add(s);
        std::vector<int> hit;
        for (int i = 0; i < 20000; ++i)
            if (a.on_unit(i).corrupt) hit.push_back(i);
        return hit;
    };
    const auto h1 = picks(7), h2 = picks(7), h3 = picks(8);
    EXPECT_NEAR(static_cast<double>(h1.size()), 1000.0, 155.0);
    EXPECT_EQ(h1, h2);
    EXPECT_NE(h1, h3);
}

TEST(RigreplayFaults, WindowsAndTheirEdges) {
    std::string err;
    emulate::FaultInjector inj;
    inj.add(*parse_fault("unplug:vn100:at=2s:for=1s", 0, &err));
    inj.add(*parse_fault("mute:vn100:at=500ms", 1, &err));
    EXPECT_FALSE(inj.window(1'999'999'999).unplugged);
    EXPECT_TRUE(inj.window(2'000'000'000).unplugged);
    EXPECT_FALSE(inj.window(3'000'000'000).unplugged);
    EXPECT_FALSE(inj.window(0).muted);
    EXPECT_TRUE(inj.window(9'000'000'000).muted);  // open-ended
    EXPECT_EQ(inj.next_edge_ns(0), 500'000'000);
    EXPECT_EQ(inj.next_edge_ns(500'000'000), 2'000'000'000);
    EXPECT_EQ(inj.next_edge_ns(2'000'000'000), 3'000'000'000);
    std::array<uint8_t, 16> b{};
    const size_t pos = inj.corrupt(b.data(), b.size());
    EXPECT_NE(b[pos], 0);  // one byte changed, the rest not
    EXPECT_EQ(std::count(b.begin(), b.end(), 0), 15);
}

std::array<uint8_t, rs16::kPacketBytes> recorded_difop() {
    rs16::Difop d;
    d.mot_spd_rpm = 600;
    d.cur_rpm = 598;
    d.serial = {1, 2, 3, 4, 5, 6};
    for (size_t i = 0; i < d.eth_raw.size(); ++i) d.eth_raw[i] = static_cast<uint8_t>(0x40 + i);
    std::array<uint8_t, rs16::kPacketBytes> out{};
    rs16::encode_difop(d, out);
    out[600] = 0xAB;  // a byte the struct does not model: must survive the patch
    return out;
}

TEST(Rs16Emulator, ALegalUcwpRpmChangesWhatDifopReportsAndNothingElse) {
    emulate::Rs16Emulator emu;
    const auto rec = recorded_difop();
    std::array<uint8_t, rs16::kPacketBytes> out{};
    ASSERT_TRUE(emu.on_recorded_difop(rec, out));
    EXPECT_EQ(out, rec);  // before any UCWP: as recorded
    rs16::Difop d;
    ASSERT_EQ(rs16::decode_difop(rec, d), rs16::DecodeStatus::kOk);
    std::array<uint8_t, rs16::kPacketBytes> ucwp{};
    rs16::encode_ucwp(*rs16::ucwp_from_difop(d, 1200), ucwp);
    EXPECT_EQ(emu.on_ucwp(ucwp), emulate::UcwpResult::kApplied);
    ASSERT_TRUE(emu.on_recorded_difop(rec, out));
    rs16::Difop got;
    ASSERT_EQ(rs16::decode_difop(out, got), rs16::DecodeStatus::kOk);
    EXPECT_EQ(got.mot_spd_rpm, 1200);
    EXPECT_EQ(got.cur_rpm, 1200);
    EXPECT_EQ(got.eth_raw, d.eth_raw);  // the UCWP echoed the network bytes
    int differ = 0;
    for (size_t i = 0; i < out.size(); ++i) differ += out[i] != rec[i];
    // MOT_SPD 02 58 -> 04 B0 and cur_rpm 02 56 -> 04 B0: four bytes, nothing else (byte 600
    // and the serial number included).
    EXPECT_EQ(differ, 4);
    EXPECT_EQ(out[600], 0xAB);
}

TEST(Rs16Emulator, IllegalRpmBadPacketAndMuteAreRefused) {
    emulate::Rs16Emulator emu;
    rs16::Difop d;
    rs16::Ucwp u = *rs16::ucwp_from_difop(d, 600);
    u.rpm = 900;  // §2.3: would stop the real motor
    std::array<uint8_t, rs16::kPacketBytes> b{};
    rs16::encode_ucwp(u, b);
    EXPECT_EQ(emu.on_ucwp(b), emulate::UcwpResult::kIllegalRpm);
    EXPECT_EQ(emu.on_ucwp(std::span(b.data(), 100)), emulate::UcwpResult::kBadPacket);
    EXPECT_EQ(emu.rpm(), 600);
    emu.set_mute(true);
    u.rpm = 300;
    rs16::encode_ucwp(u, b);
    EXPECT_EQ(emu.on_ucwp(b), emulate::UcwpResult::kIgnored);
    EXPECT_EQ(emu.rpm(), 600);
    emu.set_mute(false);
    EXPECT_EQ(emu.on_ucwp(b), emulate::UcwpResult::kApplied);
    std::array<uint8_t, rs16::kPacketBytes> syn{};
    emu.make_difop(syn);
    rs16::Difop got;
    ASSERT_EQ(rs16::decode_difop(syn, got), rs16::DecodeStatus::kOk);
    EXPECT_EQ(got.mot_spd_rpm, 300);
    EXPECT_EQ(emu.counters().ucwp_received, 4u);
    EXPECT_EQ(emu.counters().ucwp_rejected, 2u);
    EXPECT_EQ(emu.counters().ucwp_ignored, 1u);
}

std::vector<uint8_t> concat(const std::vector<emulate::TimedBytes>& pieces) {
    std::vector<uint8_t> out;
    for (const auto& p : pieces) out.insert(out.end(), p.bytes.begin(), p.bytes.end());
    return out;
}

TEST(ReplaySource, RealCapturesSplitIntoOneSampleAPieceAtTheirNominalRate) {
    const auto xs = read_bytes(TUMBLE_TEST_DATA "/imu/xsens-mtig710-float32/output.bin");
    const auto px = emulate::split_raw_stream(xs, emulate::RawStream::kXbus, 100.0);
    EXPECT_EQ(px.size(), 100u);  // test/data/imu/PROVENANCE.md: 100 MTData2 messages
    EXPECT_EQ(concat(px), xs);
    EXPECT_EQ(px[37].t_ns, 370'000'000);
    const auto vn = read_bytes(TUMBLE_TEST_DATA "/imu/vn100-field-log/F00294");
    const auto pv = emulate::split_raw_stream(vn, emulate::RawStream::kVn100, 10.0);
    // test/data/imu/PROVENANCE.md: 99 CRC-valid packets among the logger's text
    EXPECT_EQ(pv.size(), 99u);
    EXPECT_EQ(concat(pv), vn);
    EXPECT_EQ(pv[98].t_ns, 9'800'000'000);
}

TEST(ReplaySource, CaptureAndPcapLoad) {
    capture::Writer w;
    const std::vector<uint8_t> a = {1, 2, 3}, b = {4};
    w.append(5, a);
    w.append(9, b);
    std::vector<emulate::TimedBytes> pieces;
    std::string err;
    ASSERT_TRUE(emulate::load_serial_capture(w.bytes(), &pieces, &err)) << err;
    ASSERT_EQ(pieces.size(), 2u);
    EXPECT_EQ(pieces[1].t_ns, 9);
    auto cut = w.bytes();
    cut.pop_back();
    pieces.clear();
    EXPECT_TRUE(emulate::load_serial_capture(cut, &pieces, &err));
    EXPECT_EQ(pieces.size(), 1u);
    EXPECT_NE(err.find("cut"), std::string::npos);

    pcap::Writer pw;
    std::array<uint8_t, rs16::kPacketBytes> buf{};
    rs16::encode_msop(rs16::build_msop({}), buf);
    pcap::UdpFrameSpec spec;
    spec.dst_port = 2368;  // a non-default port: told apart by the magic
    pw.append_udp(1000, spec, buf);
    rs16::encode_difop(rs16::Difop{}, buf);
    pw.append_udp(2000, spec, buf);
    pw.append_udp(3000, spec, std::span(buf.data(), 100));  // not an RS-16 datagram
    std::vector<emulate::Rs16Datagram> dg;
    emulate::Rs16LoadCounters c;
    ASSERT_TRUE(emulate::load_rs16_pcap(pw.bytes(), &dg, &c, &err)) << err;
    ASSERT_EQ(dg.size(), 2u);
    EXPECT_FALSE(dg[0].difop);
    EXPECT_TRUE(dg[1].difop);
    EXPECT_EQ(c.skipped, 1u);
}

TEST(XsensEmulator, RecordedBytesPassThroughExactlyUntilTheHostConfigures) {
    const auto xs = read_bytes(TUMBLE_TEST_DATA "/imu/xsens-mtig710-fp1220/output.bin");
    emulate::XsensEmulator emu;
    std::vector<uint8_t> got;
    // Odd cuts: frames straddle pieces, as in a capture of USB reads.
    for (size_t i = 0; i < xs.size(); i += 37) {
        emu.on_recorded_bytes(std::span(xs).subspan(i, std::min<size_t>(37, xs.size() - i)));
        const auto out = emu.output();
        got.insert(got.end(), out.begin(), out.end());
        emu.consume(out.size());
    }
    EXPECT_EQ(got, xs);
    EXPECT_EQ(emu.counters().sent_frames, 100u);
    EXPECT_EQ(emu.counters().passthrough_bytes, xs.size());
}

TEST(Vn100Emulator, RecordedBytesPassThroughExactlyUntilTheHostConfigures) {
    const auto vn = read_bytes(TUMBLE_TEST_DATA "/imu/vn100-field-log/F00294");
    emulate::Vn100Emulator emu;
    std::vector<uint8_t> got;
    for (size_t i = 0; i < vn.size(); i += 211) {
        emu.on_recorded_bytes(std::span(vn).subspan(i, std::min<size_t>(211, vn.size() - i)),
                              static_cast<int64_t>(i));
        const auto out = emu.output();
        got.insert(got.end(), out.begin(), out.end());
        emu.consume(out.size());
    }
    EXPECT_EQ(got, vn);
    EXPECT_EQ(emu.counters().sent_packets, 99u);
}

// The binary: a small run folder made with the encoders.
struct SmallRun {
    std::string dir;
    SmallRun() {
        char tmpl[] = "/tmp/rigreplay-tool-XXXXXX";
        dir = ::mkdtemp(tmpl);
        pcap::Writer pw;
        std::array<uint8_t, rs16::kPacketBytes> buf{};
        for (int i = 0; i < 1500; ++i) {  // 2 s at the real packet rate
            rs16::MsopBuildInput in;
            in.header_utc_ns = rs16::kYmdMinUtcNs + i * 1'332'000LL;
            rs16::encode_msop(rs16::build_msop(in), buf);
            pw.append_udp(i * 1'332'000LL, pcap::UdpFrameSpec{}, buf);
        }
        std::ofstream(dir + "/rs16.pcap", std::ios::binary)
            .write(reinterpret_cast<const char*>(pw.bytes().data()),
                   static_cast<std::streamsize>(pw.bytes().size()));
    }
    ~SmallRun() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
};

int run_tool(const std::string& args, std::string* err_text) {
    const std::string err_path = std::filesystem::temp_directory_path() / "rigreplay_tool_test.err";
    const std::string cmd =
        std::string(TUMBLE_BINARY_DIR "/tools/rigreplay/rigreplay ") + args + " 2>" + err_path;
    const int st = std::system(cmd.c_str());
    std::ifstream f(err_path);
    err_text->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(RigreplayTool, BenchModeAt20xLosesNothing) {
    SmallRun run;
    std::string err;
    ASSERT_EQ(run_tool(run.dir + " --bench --rate 20 --quiet", &err), 0) << err;
    // The summary is the JSON line on stderr that starts with "summary".
    const size_t at = err.find("{\"summary\"");
    ASSERT_NE(at, std::string::npos) << err;
    const auto j = nlohmann::json::parse(err.substr(at, err.find('\n', at) - at), nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << err;
    EXPECT_TRUE(j.at("bench").at("lossless").get<bool>()) << err;
    // 1500 MSOP and, with no DIFOP recorded, one synthesised at 0 s and 1 s.
    EXPECT_EQ(j.at("rs16").at("difop").get<int>(), 2) << err;
    EXPECT_EQ(j.at("bench").at("udp_received").get<int>(), 1502) << err;
    // Paced at 20x, a 2 s run takes 0.1 s; a loaded 2-core box may stretch it, so only
    // half the asked rate is required here (the figure itself is in docs/rigreplay.md).
    EXPECT_GE(j.at("achieved_rate").get<double>(), 10.0) << err;
}

TEST(RigreplayTool, BadArgumentsExitTwoNamingThem) {
    SmallRun run;
    std::string err;
    EXPECT_EQ(run_tool(run.dir + " --fault drop:rs16:rate=7", &err), 2);
    EXPECT_NE(err.find("drop:rs16:rate=7"), std::string::npos) << err;
    EXPECT_EQ(run_tool(run.dir + " --frobnicate", &err), 2);
    EXPECT_NE(err.find("--frobnicate"), std::string::npos) << err;
    EXPECT_EQ(run_tool(run.dir + " --ucwp-port 0 --fault stall:mti30:at=1s:for=1s", &err), 2);
    EXPECT_NE(err.find("not being replayed"), std::string::npos) << err;
    EXPECT_EQ(run_tool("/nonexistent-run", &err), 2);
}

}  // namespace
