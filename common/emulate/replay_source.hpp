// What rigreplay plays, cut into timed pieces from files already in memory (no I/O): a run
// folder's TBLCAP1 serial captures and rs16.pcap (docs/formats.md), or a raw device byte
// stream without stamps (the real captures in test/data/imu), paced at the device's nominal
// rate. Every piece is a view into the caller's file buffer, which must outlive it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tumble::emulate {

struct TimedBytes {
    int64_t t_ns = 0;  // recorded time (receive stamp, or i / rate for raw streams)
    std::span<const uint8_t> bytes;
};

enum class RawStream : uint8_t { kXbus, kVn100 };

// A TBLCAP1 file as it was received. False (with *error) when it is not one or a record is
// malformed; a file cut mid-record keeps every whole record (*error says where it was cut).
bool load_serial_capture(std::span<const uint8_t> file,
                         std::vector<TimedBytes>* out,
                         std::string* error);

// A raw stream cut so that each piece ends with one sample frame (MTData2 for Xbus, a binary
// packet for the VN-100), carrying every byte before it since the previous piece (acks,
// ASCII, a logger's text records: nothing is lost); trailing bytes go with the last piece.
// Piece i is stamped t0_ns + i / rate_hz. The pieces concatenated are the file.
std::vector<TimedBytes> split_raw_stream(std::span<const uint8_t> file,
                                         RawStream kind,
                                         double rate_hz,
                                         int64_t t0_ns = 0);

struct Rs16Datagram {
    int64_t t_ns = 0;  // pcap stamp
    bool difop = false;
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

}  // namespace tumble::emulate
