// SAAVE over a whole MTi-30 stream: detector → estimator (paper §3.1) → RTS smoother
// (docs/design.md "SAAVE": the host runs the full smoother), and the CSV rows of the result.
#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "rigsaave.hpp"
#include "saave/detector.hpp"
#include "saave/pipeline.hpp"
#include "saave/smoother.hpp"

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

SmoothResult smooth_stream(const std::vector<rig::imu_sample_t>& mti30,
                           const saave::PipelineParams& params) {
    SmoothResult r;
    SmoothCounters& n = r.counters;
    const saave::Detector detector(params.imu, params.detector);
    saave::Estimator estimator(params.imu, params.estimator);
    saave::RtsSmoother rts(params.smoother);
    rts.reserve(mti30.size());
    r.samples.reserve(mti30.size());
    bool have_prev = false;
    std::int64_t prev_ns = 0;
    for (std::size_t k = 0; k < mti30.size(); ++k) {
        const rig::imu_sample_t& m = mti30[k];
        if (!finite(m)) {
            ++n.dropped_nonfinite;
            continue;
        }
        std::int64_t t_ns = m.t_ns;
        if (t_ns == 0) {
            t_ns = m.recv_ns;
            ++n.recv_time_used;
        }
        // Strictly increasing: an equal instant would be a second update of the same knot,
        // which a duplicated frame is not.
        if (have_prev && t_ns <= prev_ns) {
            ++n.dropped_time;
            continue;
        }
        have_prev = true;
        prev_ns = t_ns;

        const std::array<double, 3> gyro = arr3(m.gyro_radps), accel = arr3(m.accel_mps2);
        const saave::Detection det =
            detector.detect(gyro, flags3(m.gyro_clip), accel, flags3(m.accel_clip));
        saave::EstimatorInput in;
        in.gyro_radps = gyro;
        in.accel_mps2 = accel;
        in.saturated = det.gyro_saturated;
        in.accel_clipped = det.accel_clipped;
        const saave::EstimatorResult res = estimator.estimate(in);
        // t in seconds on the log's clock; double keeps 0.2 ns at 1e6 s (docs/saave.md).
        const double t_s = static_cast<double>(t_ns) * 1e-9;
        rts.add(saave::make_measurement(t_s, res, gyro, params));

        SmoothedSample s;
        s.t_ns = t_ns;
        s.recv_ns = m.recv_ns;
        s.packet_counter = m.packet_counter;
        s.input_index = k;
        s.raw_radps = res.omega_radps;
        s.gyro_radps = gyro;
        s.saturated = det.gyro_saturated;
        s.source = res.source;
        s.reason = res.reason;
        r.samples.push_back(s);
        ++n.samples;
        if (det.saturated_count > 0) {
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
