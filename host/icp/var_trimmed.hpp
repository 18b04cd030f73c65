// Variable trimmed distance outlier filter (docs/method.md "libpointmatcher"; Phillips, Liu &
// Tomasi 2007, fractional RMSD). Over the sorted squared match distances s_1 <= ... <= s_n it picks
// the kept count k in [floor(min_ratio n), floor(max_ratio n)] minimising
//     FRMS(k) = (sum_{j<=k} s_j / k) / (f^lambda)^2,   f = k / n,
// and keeps (weight 1) the matches at or below s_k. Distances are squared, as libnabo returns
// them; non-finite distances (no match within the matcher's radius) and zero distances do not
// enter the ratio (libpointmatcher's rule), but a zero distance is kept.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace tumble::icp {

struct VarTrimmedParams {
    double min_ratio = 0.5;  ///< paper §5.2 / prototype: removes 30-50 % of the pairs
    double max_ratio = 0.7;
    double lambda = 2.35;  ///< libpointmatcher's default
};

struct TrimResult {
    double ratio = 0.0;               ///< k / n chosen
    double threshold_dist2_m2 = 0.0;  ///< s_k: matches with dist2 <= this are kept
    std::size_t candidates = 0;       ///< n: finite, nonzero distances
};

/// False when there is no finite distance at all (libpointmatcher throws ConvergenceError).
/// When all finite distances are zero, keeps them all (ratio 1, threshold 0).
/// `scratch` is reused working memory.
bool var_trimmed_threshold(std::span<const double> dist2_m2,
                           const VarTrimmedParams& params,
                           std::vector<double>& scratch,
                           TrimResult& out);

}  // namespace tumble::icp
