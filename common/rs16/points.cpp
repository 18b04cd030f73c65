#include "rs16/points.hpp"

#include <cmath>
#include <numbers>

namespace tumble::rs16 {

SensorModel make_sensor_model(const DecodeParams& p, const Difop* difop) {
    SensorModel m;
    m.min_range_m = p.min_range_m;
    m.max_range_m = p.max_range_m;
    if (difop) {
        m.angles = vertical_angles(*difop);
        m.range_resolution_m = range_resolution_m(*difop);
        m.mode = return_mode(*difop);
        m.rpm = difop_rpm(*difop);
        m.fov_start_cdeg = difop->fov_start_cdeg;
        m.fov_end_cdeg = difop->fov_end_cdeg;
    }
    if (p.resolution == RangeResolution::k5mm) m.range_resolution_m = 0.005;
    if (p.resolution == RangeResolution::k10mm) m.range_resolution_m = 0.01;
    if (p.return_mode) m.mode = *p.return_mode;
    return m;
}

int block_az_duration_cdeg(double rpm) {
    return static_cast<int>(std::lround(36000.0 * (rpm / 60.0) * 55.5e-6));
}

int fov_blind_range_cdeg(uint16_t fov_start_cdeg, uint16_t fov_end_cdeg) {
    const int d = (int{fov_start_cdeg} - int{fov_end_cdeg}) % 36000;
    return d < 0 ? d + 36000 : d;
}

int64_t firing_offset_ns(size_t rec) {
    return static_cast<int64_t>(rec / kLasers) * kSequenceNs +
           static_cast<int64_t>(rec % kLasers) * kLaserStepNs;
}

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Per-block azimuth step and time step (§2.2): measured Δ to the next block, the nominal Δ on
// the last block, and the blind-zone rule when Δ > 1°.
struct BlockSteps {
    std::array<int, kBlocks> az_delta_cdeg{};
    std::array<int64_t, kBlocks> t_start_ns{};
    uint8_t blind = 0;
};

BlockSteps block_steps(const MsopRaw& raw, const SensorModel& m) {
    BlockSteps s;
    const bool dual = is_dual(m.mode);
    const int nominal = block_az_duration_cdeg(m.rpm) * (dual ? 1 : 2);
    const int64_t block_ns = dual ? kSequenceNs : 2 * kSequenceNs;
    const double rps = m.rpm > 0.0 ? m.rpm / 60.0 : 10.0;  // a model built by hand may say 0
    const int blind_cdeg = fov_blind_range_cdeg(m.fov_start_cdeg, m.fov_end_cdeg);
    int64_t t = 0;
    for (size_t b = 0; b < kBlocks; ++b) {
        s.t_start_ns[b] = t;
        int64_t step_ns = block_ns;
        if (b + 1 == kBlocks) {
            s.az_delta_cdeg[b] = nominal;
        } else {
            int d = int{raw.azimuth_cdeg[b + 1]} - int{raw.azimuth_cdeg[b]};
            if (d < 0) d += 36000;
            if (d > 100) {
                // Blind zone: the lidar skipped the FOV gap; time passes by the configured gap,
                // or by the measured jump when the DIFOP says the FOV is a full circle.
                const int gap = blind_cdeg > 0 ? blind_cdeg : d;
                step_ns = std::llround(static_cast<double>(gap) / (36000.0 * rps) * 1e9);
                d = nominal;
                ++s.blind;
            }
            s.az_delta_cdeg[b] = d;
        }
        t += step_ns;
    }
    return s;
}

}  // namespace

void convert_msop(const MsopRaw& raw, const SensorModel& m, MsopPoints& out) {
    out.header_utc_ns = ymd_to_utc_ns(raw.header_time);
    out.temperature_c = temperature_c(raw.temp_lo, raw.temp_hi);
    out.mode = m.mode;
    const bool dual = is_dual(m.mode);
    const BlockSteps steps = block_steps(raw, m);
    out.blind_blocks = steps.blind;
    // Azimuth fraction of the block span covered at each record's firing time (§2.2).
    const double span_ns = static_cast<double>(dual ? kSequenceNs : 2 * kSequenceNs);
    uint16_t n_valid = 0;
    for (size_t b = 0; b < kBlocks; ++b) {
        const double az0 = raw.azimuth_cdeg[b];
        const double delta = steps.az_delta_cdeg[b];
        for (size_t r = 0; r < kRecordsPerBlock; ++r) {
            Point& pt = out.points[b * kRecordsPerBlock + r];
            const size_t laser = r % kLasers;
            const int64_t in_block_ns = dual ? firing_offset_ns(laser) : firing_offset_ns(r);
            double az = az0 + delta * static_cast<double>(in_block_ns) / span_ns;
            if (az >= 36000.0) az -= 36000.0;
            pt.azimuth_deg = az * 0.01;
            pt.time_offset_ns = steps.t_start_ns[b] + in_block_ns;
            pt.laser = static_cast<uint8_t>(laser);
            pt.ring = m.angles.ring[laser];
            pt.intensity = raw.intensity[b][r];
            pt.return_index = dual && r >= kLasers ? 1 : 0;
            pt.range_m = static_cast<double>(raw.distance_raw[b][r]) * m.range_resolution_m +
                         m.range_offset_m[laser];
            pt.valid = raw.distance_raw[b][r] != 0 && pt.range_m >= m.min_range_m &&
                       pt.range_m <= m.max_range_m;
            const double alpha = pt.azimuth_deg * kDegToRad;
            const double ca = std::cos(alpha), sa = std::sin(alpha);
            const double horiz = pt.range_m * m.angles.cos_elev[laser] + kRx_m;  // §1.5
            pt.x_m = horiz * ca;
            pt.y_m = -horiz * sa;
            pt.z_m = pt.range_m * m.angles.sin_elev[laser] + kRz_m;
            n_valid = static_cast<uint16_t>(n_valid + (pt.valid ? 1 : 0));
        }
    }
    out.n_valid = n_valid;
}

}  // namespace tumble::rs16
