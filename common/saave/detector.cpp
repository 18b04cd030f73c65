#include "saave/detector.hpp"

#include <algorithm>
#include <cmath>

namespace tumble::saave {

Detection Detector::detect(const std::array<double, 3>& gyro_radps,
                           const std::array<bool, 3>& gyro_clip,
                           const std::array<double, 3>& accel_mps2,
                           const std::array<bool, 3>& accel_clip) const {
    Detection d;
    const double accel_limit = imu_.accel_range_mps2 - params_.accel_margin_mps2;
    for (std::size_t i = 0; i < 3; ++i) {
        const double gyro_limit = imu_.gyro_saturation_radps[i] - params_.gyro_margin_radps;
        d.gyro_saturated[i] = gyro_clip[i] || std::abs(gyro_radps[i]) >= gyro_limit;
        if (d.gyro_saturated[i]) ++d.saturated_count;
        d.accel_clipped =
            d.accel_clipped || accel_clip[i] || std::abs(accel_mps2[i]) >= accel_limit;
    }
    return d;
}

void EpisodeTracker::update(double t_s,
                            const Detection& detection,
                            const std::array<double, 3>& gyro_radps) {
    double peak = 0.0;
    for (std::uint8_t i = 0; i < 3; ++i) {
        const double abs_reading = std::abs(gyro_radps[i]);
        track(i, detection.gyro_saturated[i], t_s, abs_reading);
        if (detection.gyro_saturated[i]) peak = std::max(peak, abs_reading);
    }
    track(Episode::kAnyAxis, detection.saturated_count > 0, t_s, peak);
}

void EpisodeTracker::track(std::uint8_t axis,
                           bool saturated,
                           double t_s,
                           double abs_reading_radps) {
    Episode& e = open_[axis];
    if (!saturated) {
        if (e.samples > 0) close(axis);
        return;
    }
    ++sample_count_[axis];
    if (e.samples == 0) {
        e.axis = axis;
        e.start_s = t_s;
        e.peak_abs_reading_radps = 0.0;
    }
    e.end_s = t_s;
    ++e.samples;
    e.peak_abs_reading_radps = std::max(e.peak_abs_reading_radps, abs_reading_radps);
}

void EpisodeTracker::close(std::uint8_t axis) {
    Episode& e = open_[axis];
    ring_[ring_next_] = e;
    ring_next_ = (ring_next_ + 1) % kRingSize;
    ring_count_ = std::min(ring_count_ + 1, kRingSize);
    ++episode_count_[axis];
    if (callback_ != nullptr) callback_(user_, e);
    e = Episode{};
}

void EpisodeTracker::finish() {
    for (std::uint8_t i = 0; i < 4; ++i) {
        if (open_[i].samples > 0) close(i);
    }
}

const Episode& EpisodeTracker::recent(std::size_t i) const {
    // ring_next_ is one past the newest; callers keep i < recent_count().
    return ring_[(ring_next_ + kRingSize - 1 - (i % kRingSize)) % kRingSize];
}

}  // namespace tumble::saave
