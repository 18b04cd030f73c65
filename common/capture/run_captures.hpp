// A run folder's captures read from files already in memory (no I/O, docs/formats.md): the
// TBLCAP1 serial captures and rs16.pcap, each piece with its receive stamp. Shared by rigd's
// replay (firmware/daemon/replay.hpp) and rigreplay's fakes (common/emulate). Every piece is
// a view into the caller's file buffer, which must outlive it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tumble::capture {

struct TimedBytes {
    int64_t t_ns = 0;  // recorded time (receive stamp, or i / rate for raw streams)
    std::span<const uint8_t> bytes;
};

// A TBLCAP1 file as it was received. False (with *error) when it is not one or a record is
// malformed; a file cut mid-record keeps every whole record (*error says where it was cut).
bool load_serial_capture(std::span<const uint8_t> file,
                         std::vector<TimedBytes>* out,
                         std::string* error);

struct Rs16Datagram {
    int64_t t_ns = 0;  // pcap stamp
    bool difop = false;
    uint32_t src_ip = 0;  // host byte order
    uint16_t src_port = 0;
    std::span<const uint8_t> payload;
};

struct Rs16LoadCounters {
    uint64_t msop = 0;
    uint64_t difop = 0;
    uint64_t skipped = 0;  // not IPv4/UDP, or not an RS-16 datagram (UCWP, other traffic)
};

// MSOP and DIFOP datagrams of a pcap/pcapng file, told apart by their magic (docs/protocols/rs16.md
// §1, §4) so a capture with non-default ports still plays. False (with *error) when the file is not
// a capture or is malformed; a truncated last record is dropped with a note in *error.
bool load_rs16_pcap(std::span<const uint8_t> file,
                    std::vector<Rs16Datagram>* out,
                    Rs16LoadCounters* counters,
                    std::string* error);

}  // namespace tumble::capture
