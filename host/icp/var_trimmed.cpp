#include "icp/var_trimmed.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tumble::icp {

bool var_trimmed_threshold(std::span<const double> dist2_m2,
                           const VarTrimmedParams& params,
                           std::vector<double>& scratch,
                           TrimResult& out) {
    scratch.clear();
    bool any_finite = false;
    for (const double d2 : dist2_m2) {
        if (!std::isfinite(d2)) continue;
        any_finite = true;
        if (d2 > 0.0) scratch.push_back(d2);
    }
    if (!any_finite) return false;
    const std::size_t n = scratch.size();
    out.candidates = n;
    if (n == 0) {
        out.ratio = 1.0;
        out.threshold_dist2_m2 = 0.0;
        return true;
    }
    const double nd = static_cast<double>(n);
    const auto count = [nd, n](double ratio) {
        const auto k = static_cast<std::size_t>(std::floor(ratio * nd));
        return std::clamp<std::size_t>(k, 1, n);
    };
    const std::size_t k_min = count(params.min_ratio);
    const std::size_t k_max = std::max(count(params.max_ratio), k_min);
    // Only the order of s_{k_min..k_max} matters; everything below needs only its sum. Two
    // partitions and a partial sort cost O(n) + O((max-min) n log n) instead of a full sort.
    const auto first = scratch.begin();
    const auto to = [first](std::size_t i) { return first + static_cast<std::ptrdiff_t>(i); };
    std::nth_element(first, to(k_max - 1), scratch.end());
    std::nth_element(first, to(k_min - 1), to(k_max));
    std::sort(to(k_min - 1), to(k_max));
    double cumsum = 0.0;
    for (std::size_t j = 0; j + 1 < k_min; ++j) cumsum += scratch[j];
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_k = k_min;
    for (std::size_t k = k_min; k <= k_max; ++k) {
        cumsum += scratch[k - 1];
        const double f = static_cast<double>(k) / nd;
        const double f_lambda = std::pow(f, params.lambda);
        const double frms = cumsum / static_cast<double>(k) / (f_lambda * f_lambda);
        if (frms < best) {
            best = frms;
            best_k = k;
        }
    }
    out.ratio = static_cast<double>(best_k) / nd;
    out.threshold_dist2_m2 = scratch[best_k - 1];
    return true;
}

}  // namespace tumble::icp
