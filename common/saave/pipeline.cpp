#include "saave/pipeline.hpp"

#include <cmath>

namespace tumble::saave {

SampleMeasurement make_measurement(double t_s,
                                   const EstimatorResult& result,
                                   const std::array<double, 3>& gyro_radps,
                                   const PipelineParams& params) {
    SampleMeasurement m;
    m.t_s = t_s;
    for (std::size_t i = 0; i < 3; ++i) {
        AxisMeasurement& a = m.axis[i];
        switch (result.source[i]) {
            case AxisSource::kGyro:
                a = {MeasurementKind::kValue,
                     result.omega_radps[i],
                     params.smoother.gyro_var_rad2ps2};
                break;
            case AxisSource::kEstimate:
                a = {MeasurementKind::kValue,
                     result.omega_radps[i],
                     params.estimator.options.per_sample_variance
                         ? result.var_rad2ps2[i]
                         : params.smoother.estimate_var_rad2ps2};
                break;
            case AxisSource::kRejected:
                if (params.lower_bound_when_rejected) {
                    const double bound = params.imu.gyro_saturation_radps[i];
                    a = {MeasurementKind::kLowerBound, gyro_radps[i] < 0.0 ? -bound : bound, 0.0};
                } else {
                    a = {};
                }
                break;
        }
    }
    return m;
}

const char* lever_arm_mode_name(LeverArmMode m) {
    switch (m) {
        case LeverArmMode::kFixed: return "fixed";
        case LeverArmMode::kAuto: return "auto";
    }
    return "unknown";
}

LeverArmParams lever_arm_filter_params(const PipelineParams& p) {
    LeverArmParams lp = p.lever_arm;
    lp.prior_sigma_m = p.imu.lever_arm_sigma_m;
    return lp;
}

Pipeline::Pipeline(const PipelineParams& params)
    : params_(params),
      detector_(params.imu, params.detector),
      estimator_(params.imu, params.estimator),
      filter_(params.smoother),
      lever_arm_(lever_arm_filter_params(params), prior_lever_arm_m()) {}

Eigen::Vector3d Pipeline::prior_lever_arm_m() const {
    const auto& t = params_.imu.lever_arm_imu_m;
    return {t[0], t[1], t[2]};
}

void Pipeline::reset() {
    estimator_.reset();
    filter_.reset();
    lever_arm_.reset(prior_lever_arm_m());
    episodes_ = EpisodeTracker{};
    counters_ = PipelineCounters{};
}

namespace {
bool all_finite(const PipelineInput& in) {
    bool ok = std::isfinite(in.t_s);
    for (std::size_t i = 0; i < 3; ++i) {
        ok = ok && std::isfinite(in.gyro_radps[i]) && std::isfinite(in.accel_mps2[i]);
    }
    return ok;
}
}  // namespace

PipelineStatus Pipeline::step(const PipelineInput& in, PipelineOutput& out) {
    if (!all_finite(in)) {
        ++counters_.nonfinite_inputs;
        return PipelineStatus::kNonFinite;
    }
    // Refuse a step back in time before anything stateful runs.
    if (filter_.initialized() && in.t_s < filter_.time_s()) {
        ++counters_.time_errors;
        return PipelineStatus::kTimeNotIncreasing;
    }
    const Detection det =
        detector_.detect(in.gyro_radps, in.gyro_clip, in.accel_mps2, in.accel_clip);
    episodes_.update(in.t_s, det, in.gyro_radps);

    EstimatorInput ein;
    ein.gyro_radps = corrected(params_.imu.gyro_correction, in.gyro_radps);
    ein.accel_mps2 = corrected(params_.imu.accel_correction, in.accel_mps2);
    ein.saturated = det.gyro_saturated;
    ein.accel_clipped = det.accel_clipped;
    out.lever_arm_updated = false;
    if (params_.lever_arm_mode == LeverArmMode::kAuto) {
        const LeverArmSample ls{
            in.t_s, ein.gyro_radps, ein.accel_mps2, det.saturated_count > 0, det.accel_clipped};
        if (lever_arm_.push(ls)) {
            const LeverArmState st = lever_arm_.state();
            estimator_.set_lever_arm(st.lever_arm_m, st.lever_arm_cov_m2);
            out.lever_arm_updated = true;
        }
    }
    const EstimatorResult res = estimator_.estimate(ein);

    filter_.step(make_measurement(in.t_s, res, ein.gyro_radps, params_));

    ++counters_.samples;
    if (det.saturated_count > 0) {
        ++counters_.saturated_samples;
        if (res.reason == RejectReason::kNone) ++counters_.estimates;
    }
    if (res.reason != RejectReason::kNone) {
        ++counters_.rejected[static_cast<std::size_t>(res.reason)];
    }

    const RateEstimate now = filter_.current();
    out.t_s = in.t_s;
    out.omega_radps = now.omega_radps;
    out.cov_rad2ps2 = now.cov_rad2ps2;
    out.raw_radps = res.omega_radps;
    out.saturated = res.saturated;
    out.source = res.source;
    out.reason = res.reason;
    out.estimate_var_rad2ps2 = res.var_rad2ps2;
    return PipelineStatus::kOk;
}

}  // namespace tumble::saave
