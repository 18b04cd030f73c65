#include "rs16/scan.hpp"

#include <cmath>

namespace tumble::rs16 {

ScanSplitter::ScanSplitter(ScanSplitParams p) {
    double a = std::fmod(p.split_azimuth_deg, 360.0);
    if (a < 0) a += 360.0;
    split_cdeg_ = static_cast<uint16_t>(std::lround(a * 100.0) % 36000);
}

ContinuityResult PacketContinuity::feed(int64_t t_ns, ReturnMode mode) {
    ContinuityResult r;
    if (!ref_ns_) {
        ref_ns_ = t_ns;
        return r;
    }
    const int64_t dt = t_ns - *ref_ns_;
    const int64_t dur = packet_duration_ns(mode);
    if (dt > kMaxGapNs || dt < -kMaxGapNs) {
        r.kind = Continuity::kClockStep;
    } else if (dt == 0) {
        r.kind = Continuity::kDuplicate;
    } else if (dt < 0) {
        r.kind = Continuity::kReorder;
        return r;  // the newest time stays the reference
    } else if (dt <= dur + dur / 2) {
        // Half a packet of slack: header jitter is µs, a lost packet is 666 or 1332 µs.
        r.kind = Continuity::kNext;
    } else {
        r.kind = Continuity::kGap;
        r.missing = static_cast<uint32_t>((dt + dur / 2) / dur - 1);
    }
    ref_ns_ = t_ns;
    return r;
}

void ScanSplitter::reset() {
    have_prev_ = false;
    continuity_.reset();
    scan_ = packets_ = gaps_ = missing_ = backsteps_ = time_jumps_ = 0;
}

// Relative to the split angle, azimuth rises through a scan and drops once at the crossing;
// the modular shift handles both the 359.99 -> 0 wrap and a split angle other than 0.
bool ScanSplitter::crosses(uint16_t prev_cdeg, uint16_t cur_cdeg) const {
    const auto rel = [this](uint16_t a) { return (int{a} - int{split_cdeg_} + 36000) % 36000; };
    return rel(cur_cdeg) < rel(prev_cdeg);
}

uint32_t ScanSplitter::count(const ContinuityResult& c) {
    switch (c.kind) {
        case Continuity::kDuplicate:
        case Continuity::kReorder: ++backsteps_; break;
        case Continuity::kClockStep: ++time_jumps_; break;
        case Continuity::kFirst:
        case Continuity::kNext:
        case Continuity::kGap: break;
    }
    return c.missing;
}

uint32_t ScanSplitter::gap_from_azimuth(const MsopRaw& pkt) const {
    // The packet's own mean block step predicts the next packet's first azimuth.
    int span = int{pkt.azimuth_cdeg[kBlocks - 1]} - int{pkt.azimuth_cdeg[0]};
    if (span < 0) span += 36000;
    const double step = span / static_cast<double>(kBlocks - 1);
    if (step <= 0) return 0;
    int jump = int{pkt.azimuth_cdeg[0]} - int{prev_last_az_};
    if (jump < 0) jump += 36000;
    // Without loss the jump is one block step; each lost packet adds twelve.
    const double lost = (jump - step) / (step * static_cast<double>(kBlocks));
    if (lost < 0.5) return 0;
    return static_cast<uint32_t>(std::lround(lost));
}

SplitResult ScanSplitter::feed(const MsopRaw& pkt,
                               std::optional<int64_t> header_utc_ns,
                               ReturnMode mode,
                               std::optional<ContinuityResult> judged) {
    SplitResult r;
    // Every timed packet moves the continuity reference, the first one too.
    if (!judged && header_utc_ns) judged = continuity_.feed(*header_utc_ns, mode);
    const uint32_t missing_by_time = judged ? count(*judged) : 0;
    if (have_prev_) r.missing_packets = judged ? missing_by_time : gap_from_azimuth(pkt);
    // The very first block has no predecessor; from then on every block is compared.
    uint16_t prev = have_prev_ ? prev_last_az_ : pkt.azimuth_cdeg[0];
    for (size_t b = 0; b < kBlocks; ++b) {
        if (crosses(prev, pkt.azimuth_cdeg[b])) {
            if (r.new_scan_block < 0) r.new_scan_block = static_cast<int>(b);
            ++scan_;
        }
        prev = pkt.azimuth_cdeg[b];
    }
    if (r.missing_packets) {
        ++gaps_;
        missing_ += r.missing_packets;
    }
    have_prev_ = true;
    prev_last_az_ = pkt.azimuth_cdeg[kBlocks - 1];
    ++packets_;
    r.scan_index = scan_;
    return r;
}

}  // namespace tumble::rs16
