// The SAAVE rate-error metric (paper §6.2; docs/design.md "Metrics"): over saturated samples, the
// absolute error of the angular SPEED |ω| (frame-invariant, so each IMU stays in its own
// frame) against a reference interpolated at the MTi-30 sample times, with and without SAAVE.
// Header-only and without I/O so that test/unit can check it directly.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace tumble::rigeval {

/// Median; the mean of the two middle values for an even count; NaN when empty.
inline double median(std::vector<double> v) {
    if (v.empty()) return std::nan("");
    const std::size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
    const double hi = v[h];
    if (v.size() % 2 == 1) return hi;
    const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h));
    return 0.5 * (lo + hi);
}

/// 100·(1 − with/without): the paper's "reduces the error median by 83.4 %". NaN when the
/// error without is zero or NaN.
inline double reduction_pct(double without, double with) {
    if (!(without > 0.0)) return std::nan("");
    return 100.0 * (1.0 - with / without);
}

/// A vector signal sampled at increasing times (a reference IMU, or the simulator's truth).
struct Series {
    std::vector<std::int64_t> t_ns;
    std::vector<Eigen::Vector3d> value;
    /// Samples excluded as a reference (e.g. the VN-100 flagged clipping): not interpolated
    /// across. Empty means all valid.
    std::vector<bool> invalid;

    void push(std::int64_t t, const Eigen::Vector3d& v, bool bad = false) {
        t_ns.push_back(t);
        value.push_back(v);
        invalid.push_back(bad);
    }
    std::size_t size() const { return t_ns.size(); }
};

/// Linear interpolation at t between the two samples around it, which must be valid and at
/// most max_gap_ns apart; nullopt outside the series or across a gap. Exact at a sample.
inline std::optional<Eigen::Vector3d> interpolate(const Series& s,
                                                  std::int64_t t,
                                                  std::int64_t max_gap_ns) {
    if (s.size() == 0 || t < s.t_ns.front() || t > s.t_ns.back()) return std::nullopt;
    const auto it = std::lower_bound(s.t_ns.begin(), s.t_ns.end(), t);
    const std::size_t j = static_cast<std::size_t>(it - s.t_ns.begin());
    const auto bad = [&](std::size_t k) { return !s.invalid.empty() && s.invalid[k]; };
    if (s.t_ns[j] == t) {
        if (bad(j)) return std::nullopt;
        return s.value[j];
    }
    const std::size_t i = j - 1;  // t > t_ns.front(), so j ≥ 1
    if (bad(i) || bad(j) || s.t_ns[j] - s.t_ns[i] > max_gap_ns) return std::nullopt;
    const double u =
        static_cast<double>(t - s.t_ns[i]) / static_cast<double>(s.t_ns[j] - s.t_ns[i]);
    return ((1.0 - u) * s.value[i] + u * s.value[j]).eval();
}

/// | |estimate| − |reference| |: speed error, independent of either IMU's frame.
inline double speed_error(const Eigen::Vector3d& estimate, const Eigen::Vector3d& reference) {
    return std::abs(estimate.norm() - reference.norm());
}

/// Whether a time in `sorted_t_ns` (increasing) lies within ±window_ns of t: the impact
/// diagnostic of docs/saave-evaluation.md (samples near |a| > 50 m/s², where free fall fails).
inline bool near_any(const std::vector<std::int64_t>& sorted_t_ns,
                     std::int64_t t,
                     std::int64_t window_ns) {
    const auto it = std::lower_bound(sorted_t_ns.begin(), sorted_t_ns.end(), t - window_ns);
    return it != sorted_t_ns.end() && *it <= t + window_ns;
}

/// Errors of saturated samples against one reference, with and without SAAVE.
struct ErrorSet {
    std::vector<double> without_radps;  // clipped gyro
    std::vector<double> with_radps;     // SAAVE (RTS smoothed)
    std::size_t no_reference = 0;       // saturated samples the reference did not cover

    void append(const ErrorSet& o) {
        without_radps.insert(without_radps.end(), o.without_radps.begin(), o.without_radps.end());
        with_radps.insert(with_radps.end(), o.with_radps.begin(), o.with_radps.end());
        no_reference += o.no_reference;
    }
};

struct ErrorSummary {
    std::size_t samples = 0;
    double median_without_radps = std::nan("");
    double median_with_radps = std::nan("");
    double reduction_pct = std::nan("");
};

inline ErrorSummary summarize(const ErrorSet& e) {
    ErrorSummary s;
    s.samples = e.with_radps.size();
    s.median_without_radps = median(e.without_radps);
    s.median_with_radps = median(e.with_radps);
    s.reduction_pct = rigeval::reduction_pct(s.median_without_radps, s.median_with_radps);
    return s;
}

/// One saturated sample against a reference series: appends both errors, or counts it as
/// uncovered.
inline void add_sample(ErrorSet& e,
                       const Series& reference,
                       std::int64_t t_ns,
                       const Eigen::Vector3d& gyro_radps,
                       const Eigen::Vector3d& saave_radps,
                       std::int64_t max_gap_ns) {
    const std::optional<Eigen::Vector3d> ref = interpolate(reference, t_ns, max_gap_ns);
    if (!ref) {
        ++e.no_reference;
        return;
    }
    e.without_radps.push_back(speed_error(gyro_radps, *ref));
    e.with_radps.push_back(speed_error(saave_radps, *ref));
}

}  // namespace tumble::rigeval
