// Passive synchronisation of a device clock to CLOCK_MONOTONIC (docs/design.md "One clock";
// Olson, "A passive solution to the sensor synchronization problem", IROS 2010).
//
// Every sample gives o = recv_mono - device_time = offset + drift * device_time + latency,
// with latency >= 0 and jittery (serial, USB, scheduling). Its minimum over time is the
// offset plus the smallest latency, so the filter tracks the lower envelope of o: the
// minimum of o per segment of device time, and the line under those minima (a small
// linear program: the line below every minimum with the least total gap, which is the
// lower-hull edge under their centre). Its slope is the drift. Jitter disappears; the
// constant latency floor of the device (documented per device) is a parameter subtracted at
// the end. No I/O; fixed storage; no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace tumble::time {

struct PassiveSyncParams {
    // Length of one minimum-tracking segment, device time. Longer segments give lower minima
    // (more samples each) but react more slowly to drift changes.
    int64_t segment_ns = 1'000'000'000;
    // Smallest constant part of the transport latency (e.g. an RS-16 packet leaves the
    // sensor 1.332 ms after its first firing): subtracted from the envelope at the end.
    int64_t latency_floor_ns = 0;
    // Crystal drift bound; a fitted slope beyond it is clamped (typical crystals: 20-50 ppm).
    double max_drift_ppm = 200.0;
    // A sample this far below the envelope (impossible for a latency) or this far above it
    // (far beyond any latency) means the device clock reset or jumped: re-initialise.
    int64_t reset_below_ns = 5'000'000;
    int64_t reset_above_ns = 1'000'000'000;
    // Once the line stands on two segment minima, a sample this far below it is no better
    // latency (a segment's minimum lies tens of microseconds above the floor, and the line's
    // drift error adds < 0.1 ms over a segment): a damaged device time, or a clock step.
    int64_t outlier_below_ns = 1'000'000;
    // A sample that would reset or move the filter that way is a suspect: it is used neither
    // for the envelope nor, by the caller, for a device-clock time (kSuspect) until this many
    // samples after it agree with it (a clock step: the filter restarts, kReset; a latency
    // floor that fell by more than outlier_below_ns: the last is taken, kOk); a sample that
    // agrees with the old envelope proves the suspects outliers (counted, dropped). The delay
    // is bounded by this many samples; what the caller publishes does not wait for it.
    int confirm = 2;
};

// Device time as a continuous count although the device counter wraps (e.g. Xsens
// SampleTimeFine wraps at 864 000 000 ticks of 100 us, one day; docs/protocols/xbus.md §1.4). A
// backwards step of less than half the modulus is not a wrap: the value is returned as it is (the
// sync filter then sees the device clock go back and re-initialises).
class Unwrapper {
  public:
    explicit Unwrapper(uint64_t modulus) : modulus_(modulus) {}
    int64_t unwrap(uint64_t raw);
    int64_t wraps() const { return wraps_; }
    void reset() { started_ = false; }

  private:
    uint64_t modulus_;
    bool started_ = false;
    uint64_t last_raw_ = 0;
    int64_t epoch_ = 0;
    int64_t wraps_ = 0;
};

enum class SyncUpdate : uint8_t {
    kOk,
    kInitialised,  // first sample, or first after a reset
    kReset,        // the device clock jumped: state dropped, restarted from this sample
    kSuspect,      // far from the envelope and not yet confirmed: not used (see confirm)
};

class PassiveSync {
  public:
    static constexpr std::size_t kSegments = 16;

    explicit PassiveSync(const PassiveSyncParams& params = {}) : params_(params) {}

    // One received sample: device time (ns, continuous) and its receive stamp (mono ns).
    SyncUpdate add(int64_t device_ns, int64_t recv_mono_ns);

    // The physical instant (mono ns) of a device time: the envelope minus the latency floor.
    int64_t to_mono(int64_t device_ns) const;

    bool valid() const { return initialised_; }
    // mono = device * (1 + drift) + offset, as reported in rig/clock_map_t.
    double drift_ppm() const { return slope_ * 1e6; }
    double offset_ns_at(int64_t device_ns) const;
    int64_t resets() const { return resets_; }
    // Suspect samples that the samples after them proved outliers (a spike in either time).
    int64_t outliers() const { return outliers_; }
    int64_t samples() const { return samples_; }
    // Receive stamp minus the envelope for the last sample: the latency above the minimum.
    int64_t last_excess_ns() const { return last_excess_ns_; }

  private:
    struct Point {
        double t = 0.0;  // device time relative to ref_device_ns_ [ns]
        double o = 0.0;  // recv - device, relative to ref_offset_ns_ [ns]
    };

    void restart(int64_t device_ns, int64_t recv_mono_ns);
    bool suspect(double residual, int64_t device_ns) const;
    SyncUpdate on_suspect(int64_t device_ns, int64_t recv_mono_ns, bool low);
    void close_segment();
    void fit();
    double envelope(double t) const { return intercept_ + slope_ * t; }

    PassiveSyncParams params_;
    bool initialised_ = false;
    int64_t ref_device_ns_ = 0;
    int64_t ref_offset_ns_ = 0;
    int64_t last_device_ns_ = 0;
    // Closed segment minima, a ring of kSegments; the open segment's running minimum.
    std::array<Point, kSegments> minima_{};
    std::size_t count_ = 0;
    std::size_t head_ = 0;
    Point open_min_{};
    double open_start_t_ = 0.0;
    double intercept_ = 0.0;
    double slope_ = 0.0;
    int64_t resets_ = 0;
    int64_t outliers_ = 0;
    int64_t samples_ = 0;
    // The run of suspects: how many, the first one's offset, the last one's device time.
    int suspects_ = 0;
    int64_t suspect_offset_ns_ = 0;
    int64_t suspect_last_device_ns_ = 0;
    bool suspect_low_ = false;  // the run began below the envelope, within a latency of it
    int64_t last_excess_ns_ = 0;
};

}  // namespace tumble::time
