// Receipt-to-publish latency, in fixed 10 us bins up to 20 ms (no allocation on the hot
// path); quantiles for the bench report.
#pragma once

#include <array>
#include <cstdint>

namespace tumble::rigd {

class LatencyHistogram {
  public:
    static constexpr int64_t kBinNs = 10'000;
    static constexpr size_t kBins = 2000;

    void add(int64_t ns) {
        const int64_t b = ns < 0 ? 0 : ns / kBinNs;
        ++bins_[b >= static_cast<int64_t>(kBins) ? kBins - 1 : static_cast<size_t>(b)];
        ++count_;
        if (ns > max_ns_) max_ns_ = ns;
    }
    // Upper edge of the bin holding quantile q (0..1), in ns; 0 when empty.
    int64_t quantile_ns(double q) const {
        if (count_ == 0) return 0;
        const auto target = static_cast<uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
        uint64_t seen = 0;
        for (size_t i = 0; i < kBins; ++i) {
            seen += bins_[i];
            if (seen >= target) return static_cast<int64_t>(i + 1) * kBinNs;
        }
        return static_cast<int64_t>(kBins) * kBinNs;
    }
    uint64_t count() const { return count_; }
    int64_t max_ns() const { return max_ns_; }

  private:
    std::array<uint64_t, kBins> bins_{};
    uint64_t count_ = 0;
    int64_t max_ns_ = 0;
};

}  // namespace tumble::rigd
