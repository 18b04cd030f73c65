#pragma once
// Saturation detector and episode tracker (docs/design.md "SAAVE"; paper §3.1: "a saturation is
// detected using a threshold on gyroscope measurements"). Real-time safe: no allocation.

#include <array>
#include <cstddef>
#include <cstdint>

#include "saave/params.hpp"

namespace tumble::saave {

struct Detection {
    std::array<bool, 3> gyro_saturated{false, false, false};
    bool accel_clipped = false;
    std::uint8_t saturated_count = 0;
};

/// Per axis: saturated when the device flags clipping or |ω̃| ≥ saturation point − margin.
/// Accelerometer: clipped when any axis is flagged or |ã_i| ≥ range − margin.
class Detector {
  public:
    Detector(const ImuParams& imu, const DetectorParams& params) : imu_(imu), params_(params) {}

    Detection detect(const std::array<double, 3>& gyro_radps,
                     const std::array<bool, 3>& gyro_clip,
                     const std::array<double, 3>& accel_mps2,
                     const std::array<bool, 3>& accel_clip) const;

  private:
    ImuParams imu_;
    DetectorParams params_;
};

/// One saturation episode: consecutive saturated samples of one axis (axis 0-2) or of any
/// axis (kAnyAxis). start_s and end_s are the times of its first and last saturated samples.
struct Episode {
    static constexpr std::uint8_t kAnyAxis = 3;
    std::uint8_t axis = 0;
    double start_s = 0.0;
    double end_s = 0.0;
    std::uint32_t samples = 0;
    double peak_abs_reading_radps = 0.0;
};

/// Tracks episodes per axis and for any axis. A closed episode goes to an optional callback
/// (plain function pointer: no std::function allocation) and into a ring of the last
/// kRingSize episodes.
class EpisodeTracker {
  public:
    static constexpr std::size_t kRingSize = 16;
    using Callback = void (*)(void* user, const Episode& episode);

    void set_callback(Callback callback, void* user) {
        callback_ = callback;
        user_ = user;
    }

    /// Feed one sample (in time order).
    void update(double t_s, const Detection& detection, const std::array<double, 3>& gyro_radps);
    /// Close every open episode (end of a run).
    void finish();

    bool open(std::uint8_t axis) const { return open_[axis].samples > 0; }
    /// Closed episodes per axis (index 3: any axis).
    std::uint64_t episodes(std::uint8_t axis) const { return episode_count_[axis]; }
    /// Saturated samples per axis (index 3: samples with any axis saturated).
    std::uint64_t saturated_samples(std::uint8_t axis) const { return sample_count_[axis]; }
    /// Number of episodes held in the ring (≤ kRingSize).
    std::size_t recent_count() const { return ring_count_; }
    /// i = 0 is the most recently closed episode.
    const Episode& recent(std::size_t i) const;

  private:
    void close(std::uint8_t axis);
    void track(std::uint8_t axis, bool saturated, double t_s, double abs_reading_radps);

    std::array<Episode, 4> open_{};
    std::array<std::uint64_t, 4> episode_count_{};
    std::array<std::uint64_t, 4> sample_count_{};
    std::array<Episode, kRingSize> ring_{};
    std::size_t ring_next_ = 0;
    std::size_t ring_count_ = 0;
    Callback callback_ = nullptr;
    void* user_ = nullptr;
};

}  // namespace tumble::saave
