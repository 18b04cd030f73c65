// Scan assembly helper (docs/protocols/rs16.md §2.2 "Frame split"): tells where a packet stream
// crosses the split azimuth and counts missing packets. No I/O, no allocation.
#pragma once

#include <cstdint>
#include <optional>

#include "rs16/constants.hpp"
#include "rs16/msop.hpp"

namespace tumble::rs16 {

struct ScanSplitParams {
    double split_azimuth_deg = 0.0;  // RSD default SPLIT_BY_ANGLE at 0°
};

// Header-time steps longer than this are clock jumps, not lost packets (750 packets).
inline constexpr int64_t kMaxGapNs = 1000000000;

// §2.1: 24 sequences (1332 µs) in single return, 12 (666 µs) in dual.
inline constexpr int64_t packet_duration_ns(ReturnMode m) {
    return is_dual(m) ? 12 * kSequenceNs : 24 * kSequenceNs;
}

// What one MSOP header time says of the stream (§2.1), the one rule rigd and rigmap use.
enum class Continuity : uint8_t {
    kFirst,      // no reference yet
    kNext,       // within half a packet of the next one
    kGap,        // `missing` packets lost before this one
    kDuplicate,  // the same header time again
    kReorder,    // older than the newest seen, by less than a second: the newest stays the
                 // reference, so the packet after it is not taken for a gap
    kClockStep,  // moved by more than kMaxGapNs either way (GPS, UCWP time, a restart): the
                 // new time is the reference
};

struct ContinuityResult {
    Continuity kind = Continuity::kFirst;
    uint32_t missing = 0;
};

class PacketContinuity {
  public:
    ContinuityResult feed(int64_t header_utc_ns, ReturnMode mode);
    void reset() { ref_ns_.reset(); }

  private:
    std::optional<int64_t> ref_ns_;
};

struct SplitResult {
    // Block index (0..11) of the first block of a new scan in this packet, or -1 when the
    // whole packet continues the current scan.
    int new_scan_block = -1;
    uint64_t scan_index = 0;       // scan of the packet's last block, from 0
    uint32_t missing_packets = 0;  // gap found before this packet
};

class ScanSplitter {
  public:
    explicit ScanSplitter(ScanSplitParams p = {});

    // `header_utc_ns` from the packet (nullopt if its time was invalid: the gap check then
    // uses the azimuth). `judged`: what rigd decided of the packet's continuity (carried in
    // lidar_packet_t), taken instead of this splitter's own rule. The stream's first block
    // never starts a scan: it has no predecessor.
    SplitResult feed(const MsopRaw& pkt,
                     std::optional<int64_t> header_utc_ns,
                     ReturnMode mode,
                     std::optional<ContinuityResult> judged = std::nullopt);

    uint64_t packets() const { return packets_; }
    uint64_t gaps() const { return gaps_; }                 // gap events
    uint64_t missing_packets() const { return missing_; }   // packets lost, summed
    uint64_t time_backsteps() const { return backsteps_; }  // duplicates and reorders
    uint64_t time_jumps() const { return time_jumps_; }     // clock steps (kClockStep)
    void reset();

  private:
    bool crosses(uint16_t prev_cdeg, uint16_t cur_cdeg) const;
    uint32_t count(const ContinuityResult& c);
    PacketContinuity continuity_;
    uint32_t gap_from_azimuth(const MsopRaw& pkt) const;

    uint16_t split_cdeg_;
    bool have_prev_ = false;
    uint16_t prev_last_az_ = 0;
    uint64_t scan_ = 0;
    uint64_t packets_ = 0, gaps_ = 0, missing_ = 0, backsteps_ = 0, time_jumps_ = 0;
};

}  // namespace tumble::rs16
