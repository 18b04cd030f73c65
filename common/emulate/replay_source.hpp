// What rigreplay plays, cut into timed pieces from files already in memory (no I/O): a run
// folder's TBLCAP1 serial captures and rs16.pcap (docs/formats.md, read by
// capture/run_captures.hpp, which rigd's replay shares), or a raw device byte stream without
// stamps (the real captures in test/data/imu), paced at the device's nominal
// rate. Every piece is a view into the caller's file buffer, which must outlive it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "capture/run_captures.hpp"

namespace tumble::emulate {

using capture::load_rs16_pcap;
using capture::load_serial_capture;
using capture::Rs16Datagram;
using capture::Rs16LoadCounters;
using capture::TimedBytes;

enum class RawStream : uint8_t { kXbus, kVn100 };

// A raw stream cut so that each piece ends with one sample frame (MTData2 for Xbus, a binary
// packet for the VN-100), carrying every byte before it since the previous piece (acks,
// ASCII, a logger's text records: nothing is lost); trailing bytes go with the last piece.
// Piece i is stamped t0_ns + i / rate_hz. The pieces concatenated are the file.
std::vector<TimedBytes> split_raw_stream(std::span<const uint8_t> file,
                                         RawStream kind,
                                         double rate_hz,
                                         int64_t t0_ns = 0);

}  // namespace tumble::emulate
