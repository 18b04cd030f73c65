// SAAVE over a whole MTi-30 stream: detector → estimator (paper §3.1) → RTS smoother
// (docs/design.md "SAAVE": the host runs the full smoother), and the CSV rows of the result.
#include <Eigen/LU>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "lcm/imu_integrity.hpp"
#include "rigsaave.hpp"
#include "saave/correction.hpp"
#include "saave/detector.hpp"
#include "saave/pipeline.hpp"
#include "saave/smoother.hpp"
#include "time/time_gate.hpp"

namespace tumble::rigsaave {

namespace {

bool finite(const rig::imu_sample_t& m) {
    for (std::size_t i = 0; i < 3; ++i)
        if (!std::isfinite(m.gyro_radps[i]) || !std::isfinite(m.accel_mps2[i])) return false;
    return true;
}

std::array<double, 3> arr3(const double (&v)[3]) { return {v[0], v[1], v[2]}; }
std::array<bool, 3> flags3(const std::int8_t (&v)[3]) { return {v[0] != 0, v[1] != 0, v[2] != 0}; }

}  // namespace

LeverArmTrack smooth_lever_arm(const std::vector<saave::LeverArmSample>& samples,
                               const saave::PipelineParams& params) {
    const std::size_t n = samples.size();
    const auto& t0 = params.imu.lever_arm_imu_m;
    const Eigen::Vector3d prior(t0[0], t0[1], t0[2]);
    saave::LeverArmFilter fwd(saave::lever_arm_filter_params(params), prior);
    std::vector<Eigen::Vector3d> ft(n);
    std::vector<Eigen::Matrix3d> fP(n);
    for (std::size_t k = 0; k < n; ++k) {
        fwd.push(samples[k]);
        const saave::LeverArmState s = fwd.state();
        ft[k] = s.lever_arm_m;
        fP[k] = s.lever_arm_cov_m2;
    }
    // The backward pass from a prior of 1 m (no knowledge): its information, 1 m⁻², is taken
    // out of the combination so the calibration's prior is counted once (in the forward pass).
    constexpr double kBroad_m = 1.0;
    saave::LeverArmParams bp = saave::lever_arm_filter_params(params);
    bp.prior_sigma_m = kBroad_m;
    saave::LeverArmFilter bwd(bp, prior);
    LeverArmTrack out;
    out.t_m.resize(n);
    out.cov_m2.resize(n);
    const Eigen::Matrix3d broad_info = Eigen::Matrix3d::Identity() / (kBroad_m * kBroad_m);
    for (std::size_t i = n; i-- > 0;) {
        // The backward state before sample i is pushed: data strictly after it, so no block
        // is counted in both passes except the one each is in the middle of.
        const saave::LeverArmState b = bwd.state();
        const Eigen::Matrix3d If = fP[i].inverse(), Ib = b.lever_arm_cov_m2.inverse();
        const Eigen::Matrix3d I = If + Ib - broad_info;
        const Eigen::Matrix3d P = I.inverse();
        out.t_m[i] = P * (If * ft[i] + Ib * b.lever_arm_m - broad_info * prior);
        out.cov_m2[i] = 0.5 * (P + P.transpose());
        bwd.push(samples[i]);
    }
    fwd.flush();  // the last block waited for a neighbour that never came
    out.final_state = fwd.state();
    out.counters = fwd.counters();
    return out;
}

namespace {

// The samples SAAVE takes (finite, strictly increasing instants), detected and corrected.
struct Taken {
    std::size_t k;
    std::int64_t t_ns;
    std::array<double, 3> gyro, accel;  // as logged
    saave::Detection det;
    saave::LeverArmSample ls;  // corrected (saave/correction.hpp), as rigd's pipeline
};

// The samples SAAVE takes, in order: strictly increasing instants (an equal instant would be a
// second update of the same knot, which a duplicated frame is not), each after the time gate
// (time/time_gate.hpp): a time far ahead of the stream's costs that sample alone.
class Taker {
  public:
    Taker(const saave::PipelineParams& params, SmoothCounters& n, std::size_t size)
        : params_(params), detector_(params.imu, params.detector), n_(n) {
        taken_.reserve(size);
    }
    void push(std::size_t k, std::int64_t t_ns, const rig::imu_sample_t& m) {
        const time::GateVerdict v = gate_.judge(static_cast<double>(t_ns) * 1e-9);
        n_.dropped_far_time += static_cast<std::size_t>(gate_.dropped());
        if (gate_.dropped() > 0) held_.clear();
        if (v == time::GateVerdict::kHold) {
            held_.push_back({k, t_ns, &m});
            return;
        }
        if (v == time::GateVerdict::kRelease) {
            ++n_.far_time_steps;
            for (const Held& h : held_) accept(h.k, h.t_ns, *h.m);
            held_.clear();
        }
        accept(k, t_ns, m);
    }
    std::vector<Taken> finish() {
        n_.dropped_far_time += static_cast<std::size_t>(gate_.finish());
        return std::move(taken_);
    }

  private:
    struct Held {
        std::size_t k;
        std::int64_t t_ns;
        const rig::imu_sample_t* m;
    };
    void accept(std::size_t k, std::int64_t t_ns, const rig::imu_sample_t& m) {
        if (!taken_.empty() && t_ns <= taken_.back().t_ns) {
            ++n_.dropped_time;
            return;
        }
        Taken t{k, t_ns, arr3(m.gyro_radps), arr3(m.accel_mps2), {}, {}};
        t.det = detector_.detect(t.gyro, flags3(m.gyro_clip), t.accel, flags3(m.accel_clip));
        // t in seconds on the log's clock; double keeps 0.2 ns at 1e6 s (docs/saave.md).
        t.ls = {static_cast<double>(t_ns) * 1e-9,
                saave::corrected(params_.imu.gyro_correction, t.gyro),
                saave::corrected(params_.imu.accel_correction, t.accel),
                t.det.saturated_count > 0,
                t.det.accel_clipped};
        taken_.push_back(t);
    }
    const saave::PipelineParams& params_;
    const saave::Detector detector_;
    SmoothCounters& n_;
    time::TimeGate gate_;
    std::vector<Held> held_;
    std::vector<Taken> taken_;
};

std::vector<Taken> take(const std::vector<rig::imu_sample_t>& mti30,
                        const saave::PipelineParams& params,
                        SmoothCounters& n) {
    Taker taker(params, n, mti30.size());
    for (std::size_t k = 0; k < mti30.size(); ++k) {
        const rig::imu_sample_t& m = mti30[k];
        if (!finite(m)) {
            ++n.dropped_nonfinite;
            continue;
        }
        // Damaged after rigd: its own device frame does not bear it out (lcm/imu_integrity.hpp).
        const lcmmsg::RawVerdict rv = lcmmsg::check_imu_raw(m);
        if (rv == lcmmsg::RawVerdict::kBadFrame || rv == lcmmsg::RawVerdict::kMismatch) {
            ++n.dropped_damaged;
            continue;
        }
        std::int64_t t_ns = m.t_ns;
        if (t_ns == 0) {
            t_ns = m.recv_ns;
            ++n.recv_time_used;
        }
        taker.push(k, t_ns, m);
    }
    return taker.finish();
}

std::vector<saave::LeverArmSample> filter_input(const std::vector<Taken>& taken) {
    std::vector<saave::LeverArmSample> ls;
    ls.reserve(taken.size());
    for (const Taken& t : taken) ls.push_back(t.ls);
    return ls;
}

}  // namespace

std::vector<saave::LeverArmSample> lever_arm_samples(const std::vector<rig::imu_sample_t>& mti30,
                                                     const saave::PipelineParams& params) {
    SmoothCounters ignored;
    return filter_input(take(mti30, params, ignored));
}

SmoothResult smooth_stream(const std::vector<rig::imu_sample_t>& mti30,
                           const saave::PipelineParams& params) {
    SmoothResult r;
    SmoothCounters& n = r.counters;
    saave::Estimator estimator(params.imu, params.estimator);
    saave::RtsSmoother rts(params.smoother);
    rts.reserve(mti30.size());
    r.samples.reserve(mti30.size());
    const std::vector<Taken> taken = take(mti30, params, n);

    LeverArmSummary& la = r.lever_arm;
    la.mode = params.lever_arm_mode;
    const auto& t0 = params.imu.lever_arm_imu_m;
    la.prior_m = Eigen::Vector3d(t0[0], t0[1], t0[2]);
    la.prior_sigma_m = params.imu.lever_arm_sigma_m;
    la.estimate.lever_arm_m = la.prior_m;
    la.estimate.lever_arm_cov_m2 =
        Eigen::Matrix3d::Identity() * la.prior_sigma_m * la.prior_sigma_m;
    la.estimate.bias_cov_m2ps4 = Eigen::Matrix3d::Zero();
    LeverArmTrack track;
    if (params.lever_arm_mode == saave::LeverArmMode::kAuto) {
        track = smooth_lever_arm(filter_input(taken), params);
        la.estimate = track.final_state;
        la.counters = track.counters;
        la.discrepancy_sigmas =
            saave::lever_arm_discrepancy_sigmas(la.prior_m, la.prior_sigma_m, la.estimate);
    }

    for (std::size_t i = 0; i < taken.size(); ++i) {
        const Taken& t = taken[i];
        if (!track.t_m.empty()) estimator.set_lever_arm(track.t_m[i], track.cov_m2[i]);
        saave::EstimatorInput in;
        in.gyro_radps = t.ls.gyro_radps;
        in.accel_mps2 = t.ls.accel_mps2;
        in.saturated = t.det.gyro_saturated;
        in.accel_clipped = t.det.accel_clipped;
        const saave::EstimatorResult res = estimator.estimate(in);
        rts.add(saave::make_measurement(t.ls.t_s, res, in.gyro_radps, params));

        SmoothedSample s;
        s.t_ns = t.t_ns;
        s.recv_ns = mti30[t.k].recv_ns;
        s.packet_counter = mti30[t.k].packet_counter;
        s.input_index = t.k;
        s.raw_radps = res.omega_radps;
        s.estimate_var_rad2ps2 = res.var_rad2ps2;
        s.gyro_radps = t.gyro;
        s.saturated = t.det.gyro_saturated;
        s.source = res.source;
        s.reason = res.reason;
        r.samples.push_back(s);
        ++n.samples;
        if (t.det.saturated_count > 0) {
            ++n.saturated;
            if (res.reason == saave::RejectReason::kNone) ++n.estimated;
        }
        if (res.reason != saave::RejectReason::kNone)
            ++n.rejected[static_cast<std::size_t>(res.reason)];
    }
    rts.smooth();
    for (std::size_t k = 0; k < r.samples.size(); ++k) {
        const saave::RateEstimate e = rts.at(k);
        r.samples[k].omega_radps = e.omega_radps;
        r.samples[k].cov_rad2ps2 = e.cov_rad2ps2;
    }
    return r;
}

std::string lever_arm_json(const LeverArmSummary& s) {
    auto v3 = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
    auto m3 = [](const Eigen::Matrix3d& m) {
        nlohmann::json a = nlohmann::json::array();
        for (int i = 0; i < 9; ++i) a.push_back(m(i / 3, i % 3));
        return a;
    };
    nlohmann::json j;
    j["mode"] = saave::lever_arm_mode_name(s.mode);
    j["prior_lever_arm_m"] = v3(s.prior_m);
    j["prior_sigma_m"] = s.prior_sigma_m;
    j["lever_arm_m"] = v3(s.estimate.lever_arm_m);
    j["lever_arm_cov_m2"] = m3(s.estimate.lever_arm_cov_m2);
    j["lever_arm_sigma_m"] = v3(s.estimate.lever_arm_cov_m2.diagonal().cwiseSqrt());
    j["accel_bias_mps2"] = v3(s.estimate.bias_mps2);
    j["accel_bias_sigma_mps2"] = v3(s.estimate.bias_cov_m2ps4.diagonal().cwiseSqrt());
    j["discrepancy_sigmas"] = v3(s.discrepancy_sigmas);
    j["blocks_fused"] = s.counters.blocks_fused;
    j["samples_fused"] = s.counters.samples_fused;
    j["samples_in_broken_blocks"] = s.counters.samples_in_broken_blocks;
    j["information_floored"] = s.counters.information_floored;
    nlohmann::json rej = nlohmann::json::object();
    for (std::size_t i = 1; i < saave::kLeverArmRejectCount; ++i)
        rej[saave::lever_arm_reject_name(static_cast<saave::LeverArmReject>(i))] =
            s.counters.rejected[i];
    j["rejected_samples"] = rej;
    return j.dump(2) + "\n";
}

std::string csv_header() {
    return "t_ns,recv_ns,packet_counter,wx,wy,wz,cov_xx,cov_xy,cov_xz,cov_yx,cov_yy,cov_yz,"
           "cov_zx,cov_zy,cov_zz,sat_x,sat_y,sat_z\n";
}

std::string csv_row(const SmoothedSample& s) {
    // %.17g: every double round-trips (the evaluation reads these back).
    char buf[640];
    int n = std::snprintf(
        buf, sizeof buf, "%" PRId64 ",%" PRId64 ",%" PRId32, s.t_ns, s.recv_ns, s.packet_counter);
    std::string out(buf, static_cast<std::size_t>(n));
    for (double w : s.omega_radps) {
        n = std::snprintf(buf, sizeof buf, ",%.17g", w);
        out.append(buf, static_cast<std::size_t>(n));
    }
    for (double c : s.cov_rad2ps2) {
        n = std::snprintf(buf, sizeof buf, ",%.17g", c);
        out.append(buf, static_cast<std::size_t>(n));
    }
    for (bool b : s.saturated) out += b ? ",1" : ",0";
    out += '\n';
    return out;
}

}  // namespace tumble::rigsaave
