#include "pipeline/imu_buffer.hpp"

#include <algorithm>
#include <cmath>

#include "saave/pipeline.hpp"

namespace tumble::pipeline {

int64_t imu_sample_time_ns(int64_t t_ns, int64_t recv_ns, int32_t raw_len, int32_t baud_bps) {
    if (t_ns != 0) return t_ns;
    const double bits = 10.0 * static_cast<double>(std::max(raw_len, 0));
    const double floor_s = baud_bps > 0 ? bits / static_cast<double>(baud_bps) : 0.0;
    return recv_ns - static_cast<int64_t>(std::llround(floor_s * 1e9));
}

Eigen::Quaterniond StaticInit::q_w_imu() const {
    return Eigen::Quaterniond::FromTwoVectors(mean_accel_imu_mps2, Eigen::Vector3d::UnitZ())
        .normalized();
}

ImuBuffer::ImuBuffer(const ImuBufferParams& params) : params_(params) {
    raw_.reserve(4096);
    meas_.reserve(4096);
}

ImuStatus ImuBuffer::push(const RawImu& s, double* gap_s) {
    if (!s.gyro_radps.allFinite() || !s.accel_mps2.allFinite() || !std::isfinite(s.t_s)) {
        return ImuStatus::kNonFinite;
    }
    if (!raw_.empty() && s.t_s <= raw_.back().t_s) return ImuStatus::kTimeBackwards;
    ImuStatus st = ImuStatus::kOk;
    if (!raw_.empty()) {
        const double dt = s.t_s - raw_.back().t_s;
        if (dt > params_.gap_factor / params_.rate_hz) {
            st = ImuStatus::kGap;
            if (gap_s) *gap_s = dt;
        }
    }
    raw_.push_back(s);
    raw_.back().gyro_meas_radps = s.gyro_radps;
    raw_.back().accel_meas_mps2 = s.accel_mps2;
    raw_.back().corrected = false;
    correct_pending();
    return st;
}

void ImuBuffer::set_params(const ImuBufferParams& params) {
    params_ = params;
    configured_ = true;
    correct_pending();
}

void ImuBuffer::correct_pending() {
    if (!configured_) return;
    const auto apply = [](const saave::Correction& C, const Eigen::Vector3d& v) {
        const auto c = saave::corrected(C, {v.x(), v.y(), v.z()});
        return Eigen::Vector3d(c[0], c[1], c[2]);
    };
    for (auto it = raw_.rbegin(); it != raw_.rend() && !it->corrected; ++it) {
        it->gyro_radps = apply(params_.gyro_correction, it->gyro_meas_radps);
        it->accel_mps2 = apply(params_.accel_correction, it->accel_meas_mps2);
        it->corrected = true;
    }
}

namespace {

bool is_still(const RawImu& s, const StaticParams& p) {
    return s.gyro_radps.norm() < p.max_gyro_radps &&
           std::fabs(s.accel_mps2.norm() - saave::kStandardGravity_mps2) < p.max_accel_dev_mps2;
}

StaticInit average(std::span<const RawImu> s) {
    StaticInit r;
    r.samples = s.size();
    r.t_begin_s = s.front().t_s;
    r.t_end_s = s.back().t_s;
    for (const RawImu& x : s) {
        r.gyro_bias_radps += x.gyro_radps;
        r.mean_accel_imu_mps2 += x.accel_mps2;
    }
    const double n = static_cast<double>(s.size());
    r.gyro_bias_radps /= n;
    r.mean_accel_imu_mps2 /= n;
    const double mean_norm = r.mean_accel_imu_mps2.norm();
    double var = 0.0;
    for (const RawImu& x : s) var += std::pow(x.accel_mps2.norm() - mean_norm, 2);
    r.accel_norm_std_mps2 = std::sqrt(var / n);
    return r;
}

}  // namespace

bool ImuBuffer::try_init(bool final_call) {
    if (init_) return true;
    if (raw_.empty()) return false;
    const StaticParams& p = params_.stat;
    const double t0 = raw_.front().t_s;
    // The first run of still samples lasting min_duration_s, anywhere in the first
    // search_s of the stream (an IMU's own filters may start from zero: a transient first).
    std::size_t run_begin = 0;
    bool in_run = false;
    for (std::size_t i = 0; i < raw_.size(); ++i) {
        const RawImu& x = raw_[i];
        if (is_still(x, p)) {
            if (!in_run) run_begin = i;
            in_run = true;
            const double len = x.t_s - raw_[run_begin].t_s;
            if (len >= p.max_duration_s) return settle(run_begin, i + 1, true);
            continue;
        }
        if (in_run && x.t_s - p.settle_s - raw_[run_begin].t_s >= p.min_duration_s) {
            std::size_t end = i;  // drop the samples of the motion onset
            while (end > run_begin + 1 && raw_[end - 1].t_s > x.t_s - p.settle_s) --end;
            return settle(run_begin, end, true);
        }
        in_run = false;
        if (x.t_s - t0 > p.search_s) break;
    }
    const bool searched = raw_.back().t_s - t0 > p.search_s;
    if (!searched && !final_call) return false;
    if (in_run && raw_.size() - run_begin >= 2) return settle(run_begin, raw_.size(), false);
    // Moving from the start: the first min_duration_s, flagged (a rough guess).
    std::size_t n = 0;
    while (n < raw_.size() && raw_[n].t_s - t0 <= p.min_duration_s) ++n;
    return settle(0, std::max<std::size_t>(n, 1), false);
}

bool ImuBuffer::settle(std::size_t begin, std::size_t end, bool found) {
    StaticInit r = average(std::span<const RawImu>(raw_.data() + begin, end - begin));
    r.found_static = found;
    init_ = r;
    return true;
}

bool ImuBuffer::covers(double t_end_s) const {
    if (raw_.empty()) return false;
    const double look_ahead = params_.saave ? params_.saave_lag_s : 0.0;
    // At least one sample after the scan end: the last piece of the scan is held from it.
    return raw_.back().t_s >= t_end_s + std::max(look_ahead, 1.0 / params_.rate_hz);
}

std::size_t ImuBuffer::index_at_or_before(double t_s) const {
    const auto it = std::upper_bound(
        raw_.begin(), raw_.end(), t_s, [](double t, const RawImu& s) { return t < s.t_s; });
    if (it == raw_.begin()) return 0;
    return static_cast<std::size_t>(it - raw_.begin()) - 1;
}

void ImuBuffer::run_estimator() {
    if (!init_) return;
    const saave::PipelineParams& sp = params_.saave_params;
    if (!detector_) {
        detector_.emplace(sp.imu, sp.detector);
        estimator_.emplace(sp.imu, sp.estimator);
    }
    for (; estimated_ < raw_.size(); ++estimated_) {
        const RawImu& s = raw_[estimated_];
        std::array<double, 3> g{}, gc{}, a{}, a_meas{};
        for (int k = 0; k < 3; ++k) {
            const auto i = static_cast<std::size_t>(k);
            g[i] = s.gyro_meas_radps[k];
            gc[i] = s.gyro_radps[k] - init_->gyro_bias_radps[k];
            a[i] = s.accel_mps2[k];
            a_meas[i] = s.accel_meas_mps2[k];
        }
        const saave::Detection det = detector_->detect(g, s.gyro_clip, a_meas, s.accel_clip);
        saave::EstimatorInput in;
        in.gyro_radps = gc;
        in.accel_mps2 = a;
        in.saturated = det.gyro_saturated;
        in.accel_clipped = det.accel_clipped;
        const saave::EstimatorResult res = estimator_->estimate(in);
        if (det.saturated_count > 0) {
            ++saave_saturated_;
            if (res.reason == saave::RejectReason::kNone) ++saave_estimates_;
        }
        meas_.push_back(saave::make_measurement(s.t_s, res, gc, sp));
    }
}

void ImuBuffer::samples_for(double t_a_s, double t_b_s, std::vector<imu::ImuSample>& out) {
    out.clear();
    if (raw_.empty() || !init_) return;
    const std::size_t i0 = index_at_or_before(t_a_s);
    std::size_t i1 = std::max(index_at_or_before(t_b_s), i0);
    if (i1 + 1 < raw_.size()) ++i1;
    out.reserve(i1 - i0 + 1);
    for (std::size_t i = i0; i <= i1; ++i) {
        imu::ImuSample s;
        s.t_s = raw_[i].t_s;
        s.omega_radps = raw_[i].gyro_radps - init_->gyro_bias_radps;
        s.accel_mps2 = raw_[i].accel_mps2;
        out.push_back(s);
    }
    if (!params_.saave) return;
    run_estimator();
    // RTS over [t_a - lead, t_b + lag]: the full smoother of docs/design.md "SAAVE" on a window
    // wide enough that the samples of the scan see all the data that matters to them.
    const std::size_t j0 = index_at_or_before(t_a_s - params_.saave_lead_s);
    const std::size_t j1 = std::max(index_at_or_before(t_b_s + params_.saave_lag_s), i1);
    saave::RtsSmoother rts(params_.saave_params.smoother);
    rts.reserve(j1 - j0 + 1);
    for (std::size_t j = j0; j <= j1; ++j) rts.add(meas_[j]);
    rts.smooth();
    for (std::size_t i = i0; i <= i1; ++i) {
        const saave::RateEstimate e = rts.at(i - j0);
        imu::ImuSample& s = out[i - i0];
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (int k = 0; k < 3; ++k) {
            const auto ku = static_cast<std::size_t>(k);
            s.omega_radps[k] = e.omega_radps[ku];
            cov(k, k) = e.omega_var_rad2ps2[ku];
        }
        s.gyro_cov_rad2ps2 = cov;
    }
}

void ImuBuffer::forget_before(double t_s) {
    if (!init_ || raw_.empty()) return;
    if (params_.saave) run_estimator();
    const std::size_t k = index_at_or_before(t_s - params_.saave_lead_s - 0.1);
    if (k < 64) return;  // erase in chunks: the front of a vector is not free
    raw_.erase(raw_.begin(), raw_.begin() + static_cast<std::ptrdiff_t>(k));
    if (meas_.size() >= k) {
        meas_.erase(meas_.begin(), meas_.begin() + static_cast<std::ptrdiff_t>(k));
        estimated_ -= k;
    } else {
        meas_.clear();
        estimated_ = 0;
    }
}

}  // namespace tumble::pipeline
