#include "rs16/scan.hpp"

#include <cmath>

namespace tumble::rs16 {

ScanSplitter::ScanSplitter(ScanSplitParams p) {
    double a = std::fmod(p.split_azimuth_deg, 360.0);
    if (a < 0) a += 360.0;
    split_cdeg_ = static_cast<uint16_t>(std::lround(a * 100.0) % 36000);
}

void ScanSplitter::reset() {
    have_prev_ = false;
    prev_t_ns_.reset();
    scan_ = packets_ = gaps_ = missing_ = backsteps_ = time_jumps_ = 0;
}

// Relative to the split angle, azimuth rises through a scan and drops once at the crossing;
// the modular shift handles both the 359.99 -> 0 wrap and a split angle other than 0.
bool ScanSplitter::crosses(uint16_t prev_cdeg, uint16_t cur_cdeg) const {
    const auto rel = [this](uint16_t a) { return (int{a} - int{split_cdeg_} + 36000) % 36000; };
    return rel(cur_cdeg) < rel(prev_cdeg);
}

uint32_t ScanSplitter::gap_from_time(int64_t t_ns, ReturnMode mode) {
    if (!prev_t_ns_) return 0;
    const int64_t dt = t_ns - *prev_t_ns_;
    if (dt <= 0) {
        ++backsteps_;
        return 0;
    }
    // A jump of more than a second is the sensor clock being set (GPS, UCWP), not loss.
    if (dt > kMaxGapNs) {
        ++time_jumps_;
        return 0;
    }
    const int64_t dur = packet_duration_ns(mode);
    // Half a packet of slack: header jitter is µs, a lost packet is 666 or 1332 µs.
    if (dt <= dur + dur / 2) return 0;
    return static_cast<uint32_t>((dt + dur / 2) / dur - 1);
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
                               ReturnMode mode) {
    SplitResult r;
    if (have_prev_) {
        r.missing_packets =
            header_utc_ns ? gap_from_time(*header_utc_ns, mode) : gap_from_azimuth(pkt);
    }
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
    if (header_utc_ns) prev_t_ns_ = header_utc_ns;
    ++packets_;
    r.scan_index = scan_;
    return r;
}

}  // namespace tumble::rs16
