#include "time/passive_sync.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tumble::time {

int64_t Unwrapper::unwrap(uint64_t raw) {
    if (!started_) {
        started_ = true;
        last_raw_ = raw;
        epoch_ = 0;
        return static_cast<int64_t>(raw);
    }
    // A drop of more than half the modulus is the counter passing its top, not a jump back.
    if (raw < last_raw_ && last_raw_ - raw > modulus_ / 2) {
        epoch_ += static_cast<int64_t>(modulus_);
        ++wraps_;
    }
    last_raw_ = raw;
    return epoch_ + static_cast<int64_t>(raw);
}

void PassiveSync::restart(int64_t device_ns, int64_t recv_mono_ns) {
    initialised_ = true;
    ref_device_ns_ = device_ns;
    ref_offset_ns_ = recv_mono_ns - device_ns;
    last_device_ns_ = device_ns;
    count_ = 0;
    head_ = 0;
    open_min_ = Point{};
    open_start_t_ = 0.0;
    intercept_ = 0.0;
    slope_ = 0.0;
    last_excess_ns_ = 0;
}

SyncUpdate PassiveSync::add(int64_t device_ns, int64_t recv_mono_ns) {
    ++samples_;
    if (!initialised_) {
        restart(device_ns, recv_mono_ns);
        return SyncUpdate::kInitialised;
    }
    const double t = static_cast<double>(device_ns - ref_device_ns_);
    const double o = static_cast<double>((recv_mono_ns - device_ns) - ref_offset_ns_);
    const double residual = o - envelope(t);
    if (suspect(residual, device_ns)) {
        // A confirmed run below the envelope but within a latency of it is the latency floor
        // falling (the first segments were loaded): taken as an ordinary sample.
        const bool low = device_ns >= last_device_ns_ &&
                         residual >= -static_cast<double>(params_.reset_below_ns) && residual < 0.0;
        const SyncUpdate u = on_suspect(device_ns, recv_mono_ns, low);
        if (u != SyncUpdate::kOk) return u;
    } else {
        // The old envelope goes on: the suspects before this sample were outliers.
        outliers_ += suspects_;
        suspects_ = 0;
    }
    last_device_ns_ = device_ns;

    bool refit = false;
    if (t - open_start_t_ >= static_cast<double>(params_.segment_ns)) {
        close_segment();
        open_start_t_ = t;
        open_min_ = Point{t, o};
        refit = true;
    } else if (o < open_min_.o) {
        open_min_ = Point{t, o};
        refit = true;
    }
    if (refit) {
        fit();
    }
    last_excess_ns_ = std::llround(o - envelope(t));
    return SyncUpdate::kOk;
}

// A latency cannot be negative, nor seconds long; below the standing line by more than any
// latency gain: the device time or the receive stamp is not the stream's.
bool PassiveSync::suspect(double residual, int64_t device_ns) const {
    const double below =
        static_cast<double>(count_ >= 2 ? params_.outlier_below_ns : params_.reset_below_ns);
    return device_ns < last_device_ns_ || residual < -below ||
           residual > static_cast<double>(params_.reset_above_ns);
}

// A run of suspects that agree with each other (increasing device time, offsets within what a
// latency spans) is confirmed once `confirm` follow the first: a step of the device clock (the
// filter restarts from the last), or, when the run began below the envelope by less than any
// clock step (reset_below_ns), the latency floor falling (kOk: the last is taken as a sample).
// One that does not agree starts a new run (the old one: outliers).
SyncUpdate PassiveSync::on_suspect(int64_t device_ns, int64_t recv_mono_ns, bool low) {
    const int64_t offset = recv_mono_ns - device_ns;
    const int64_t d = offset - suspect_offset_ns_;
    const bool agrees = suspects_ > 0 && device_ns > suspect_last_device_ns_ &&
                        d >= -params_.reset_below_ns && d <= params_.reset_above_ns;
    if (!agrees) {
        outliers_ += suspects_;
        suspects_ = 0;
        suspect_offset_ns_ = offset;
    }
    if (!agrees) suspect_low_ = low;
    ++suspects_;
    suspect_last_device_ns_ = device_ns;
    if (suspects_ <= params_.confirm) return SyncUpdate::kSuspect;
    suspects_ = 0;
    if (suspect_low_) return SyncUpdate::kOk;  // the caller takes it as an ordinary sample
    ++resets_;
    restart(device_ns, recv_mono_ns);
    return SyncUpdate::kReset;
}

void PassiveSync::close_segment() {
    minima_[head_] = open_min_;
    head_ = (head_ + 1) % kSegments;
    if (count_ < kSegments) {
        ++count_;
    }
}

void PassiveSync::fit() {
    const double max_slope = params_.max_drift_ppm * 1e-6;
    // Too few closed segments for a slope: the envelope is the minimum so far (Olson's
    // estimator without drift).
    if (count_ < 2) {
        double lowest = open_min_.o;
        for (std::size_t i = 0; i < count_; ++i) {
            lowest = std::min(lowest, minima_[i].o);
        }
        slope_ = 0.0;
        intercept_ = lowest;
        return;
    }
    // The linear program min sum(o_k - b - s t_k) s.t. o_k >= b + s t_k has its optimum on a
    // line through two minima: try every pair (count_ <= 16, so at most 120 pairs, once a
    // segment or when a new minimum arrives).
    double sum_t = 0.0;
    double sum_o = 0.0;
    for (std::size_t k = 0; k < count_; ++k) {
        sum_t += minima_[k].t;
        sum_o += minima_[k].o;
    }
    const double n = static_cast<double>(count_);
    double best_cost = std::numeric_limits<double>::infinity();
    double best_s = 0.0;
    double best_b = 0.0;
    for (std::size_t i = 0; i < count_; ++i) {
        for (std::size_t j = i + 1; j < count_; ++j) {
            const Point& p = minima_[i];
            const Point& q = minima_[j];
            if (q.t == p.t) {
                continue;
            }
            const double s = std::clamp((q.o - p.o) / (q.t - p.t), -max_slope, max_slope);
            const double b = p.o - s * p.t;
            bool feasible = true;
            // 1e-3 ns: rounding slack of the doubles, far below any clock effect.
            for (std::size_t k = 0; k < count_ && feasible; ++k) {
                feasible = minima_[k].o >= b + s * minima_[k].t - 1e-3;
            }
            const double cost = sum_o - n * b - s * sum_t;
            if (feasible && cost < best_cost) {
                best_cost = cost;
                best_s = s;
                best_b = b;
            }
        }
    }
    if (!std::isfinite(best_cost)) {
        // No feasible line (every pair's slope was clamped and the clamped lines cut through
        // some minimum): fall back to no drift, under every minimum.
        best_s = 0.0;
        best_b = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < count_; ++k) {
            best_b = std::min(best_b, minima_[k].o);
        }
    }
    slope_ = best_s;
    // The open segment's minimum is a lower bound too: a latency is never negative.
    intercept_ = std::min(best_b, open_min_.o - best_s * open_min_.t);
}

int64_t PassiveSync::to_mono(int64_t device_ns) const {
    const double t = static_cast<double>(device_ns - ref_device_ns_);
    return device_ns + ref_offset_ns_ + std::llround(envelope(t)) - params_.latency_floor_ns;
}

double PassiveSync::offset_ns_at(int64_t device_ns) const {
    return static_cast<double>(to_mono(device_ns) - device_ns);
}

}  // namespace tumble::time
