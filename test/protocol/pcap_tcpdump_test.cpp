// What the writer produces is readable by tcpdump (run only when tcpdump is installed).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include "pcap/pcap.hpp"

namespace tumble::pcap {
namespace {

std::string find_tcpdump() {
    for (const char* p : {"/usr/sbin/tcpdump", "/usr/bin/tcpdump"})
        if (access(p, X_OK) == 0) return p;
    return {};
}

std::string run(const std::string& cmd) {
    std::string out;
    FILE* f = popen(cmd.c_str(), "r");
    if (!f) return out;
    std::array<char, 512> buf{};
    while (fgets(buf.data(), static_cast<int>(buf.size()), f)) out += buf.data();
    pclose(f);
    return out;
}

class Tcpdump : public ::testing::TestWithParam<TimeResolution> {};

TEST_P(Tcpdump, ReadsOurFile) {
    const std::string tcpdump = find_tcpdump();
    if (tcpdump.empty()) GTEST_SKIP() << "tcpdump not installed (/usr/sbin or /usr/bin)";
    Writer w(GetParam());
    std::vector<uint8_t> payload(1248, 0x5A);
    UdpFrameSpec s;
    w.append_udp(1709294400LL * 1000000000LL + 1000, s, payload);
    s.udp_checksum = false;
    s.dst_port = 7788;
    s.src_port = 7788;
    w.append_udp(1709294400LL * 1000000000LL + 2000, s, payload);
    // Per process: CTest runs the two resolutions, and other build trees, in parallel.
    const std::string path = ::testing::TempDir() + "tumble_tcpdump_" + std::to_string(::getpid()) +
                             "_" + std::to_string(static_cast<int>(GetParam())) + ".pcap";
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(w.bytes().data()),
               static_cast<std::streamsize>(w.bytes().size()));
    // -vv makes tcpdump verify the UDP checksum; -tt prints epoch seconds.
    const std::string out = run(tcpdump + " -r " + path + " -nn -tt -vv 2>&1");
    EXPECT_NE(out.find("192.168.1.200.6699 > 192.168.1.102.6699: [udp sum ok] UDP, length 1248"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find("192.168.1.200.7788 > 192.168.1.102.7788: [no cksum] UDP, length 1248"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find("1709294400.000001"), std::string::npos) << out;
    EXPECT_EQ(out.find("bad cksum"), std::string::npos) << out;
    std::remove(path.c_str());
}

INSTANTIATE_TEST_SUITE_P(MicroAndNano,
                         Tcpdump,
                         ::testing::Values(TimeResolution::kMicro, TimeResolution::kNano));

}  // namespace
}  // namespace tumble::pcap
