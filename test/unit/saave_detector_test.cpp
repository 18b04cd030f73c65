// SAAVE saturation detector and episode tracker (docs/design.md "SAAVE").
#include <gtest/gtest.h>

#include <vector>

#include "saave/detector.hpp"

namespace tumble::saave {
namespace {

const std::array<bool, 3> kNoFlags{false, false, false};
const std::array<double, 3> kAccelZero{0.0, 0.0, 0.0};

TEST(SaaveDetector, ThresholdMarginAndFlags) {
    const Detector det(ImuParams{}, DetectorParams{});  // 10.5 rad/s, margin 0.05
    EXPECT_EQ(det.detect({10.44, -10.44, 0.0}, kNoFlags, kAccelZero, kNoFlags).saturated_count, 0);
    const Detection d = det.detect({10.45, -10.46, 3.0}, kNoFlags, kAccelZero, kNoFlags);
    EXPECT_TRUE(d.gyro_saturated[0]);
    EXPECT_TRUE(d.gyro_saturated[1]);
    EXPECT_FALSE(d.gyro_saturated[2]);
    EXPECT_EQ(d.saturated_count, 2);
    // The device's flag alone is enough (a clipped reading can sit anywhere on some parts).
    const Detection f = det.detect({0.0, 0.0, 1.0}, {false, false, true}, kAccelZero, kNoFlags);
    EXPECT_TRUE(f.gyro_saturated[2]);
    EXPECT_FALSE(f.accel_clipped);
}

TEST(SaaveDetector, PerAxisSaturationPoints) {
    ImuParams imu;
    imu.gyro_saturation_radps = {10.5, 34.9, 10.5};
    const Detector det(imu, DetectorParams{});
    const Detection d = det.detect({1.0, 20.0, 1.0}, kNoFlags, kAccelZero, kNoFlags);
    EXPECT_EQ(d.saturated_count, 0);
}

TEST(SaaveDetector, AccelerometerClippingByRangeOrFlag) {
    const Detector det(ImuParams{}, DetectorParams{});  // 200 m/s², margin 0.5
    EXPECT_FALSE(det.detect({0, 0, 0}, kNoFlags, {199.4, -20.0, 0.0}, kNoFlags).accel_clipped);
    EXPECT_TRUE(det.detect({0, 0, 0}, kNoFlags, {0.0, -199.5, 0.0}, kNoFlags).accel_clipped);
    EXPECT_TRUE(det.detect({0, 0, 0}, kNoFlags, kAccelZero, {true, false, false}).accel_clipped);
}

struct Seen {
    std::vector<Episode> episodes;
};
void record(void* user, const Episode& e) { static_cast<Seen*>(user)->episodes.push_back(e); }

TEST(SaaveEpisodes, StartEndCountsRingAndCallback) {
    const Detector det(ImuParams{}, DetectorParams{});
    EpisodeTracker tr;
    Seen seen;
    tr.set_callback(&record, &seen);
    // x saturated at samples 2-4, y at 3-6; any-axis episode 2-6; another x episode at 9.
    for (int k = 0; k < 12; ++k) {
        const double t = 0.01 * k;
        std::array<double, 3> g{1.0, 1.0, 1.0};
        if (k >= 2 && k <= 4) g[0] = -10.5 - 0.01 * k;
        if (k >= 3 && k <= 6) g[1] = 10.5;
        if (k == 9) g[0] = 10.6;
        tr.update(t, det.detect(g, kNoFlags, kAccelZero, kNoFlags), g);
    }
    EXPECT_FALSE(tr.open(0));
    EXPECT_EQ(tr.episodes(0), 2U);
    EXPECT_EQ(tr.episodes(1), 1U);
    EXPECT_EQ(tr.episodes(2), 0U);
    EXPECT_EQ(tr.episodes(Episode::kAnyAxis), 2U);
    EXPECT_EQ(tr.saturated_samples(0), 4U);
    EXPECT_EQ(tr.saturated_samples(1), 4U);
    EXPECT_EQ(tr.saturated_samples(Episode::kAnyAxis), 6U);
    ASSERT_EQ(seen.episodes.size(), 5U);
    const Episode& x1 = seen.episodes[0];  // closed at sample 5
    EXPECT_EQ(x1.axis, 0);
    EXPECT_DOUBLE_EQ(x1.start_s, 0.02);
    EXPECT_DOUBLE_EQ(x1.end_s, 0.04);
    EXPECT_EQ(x1.samples, 3U);
    EXPECT_DOUBLE_EQ(x1.peak_abs_reading_radps, 10.54);
    const Episode& y = seen.episodes[1];
    EXPECT_EQ(y.axis, 1);
    EXPECT_DOUBLE_EQ(y.start_s, 0.03);
    EXPECT_DOUBLE_EQ(y.end_s, 0.06);
    const Episode& any = seen.episodes[2];
    EXPECT_EQ(any.axis, Episode::kAnyAxis);
    EXPECT_DOUBLE_EQ(any.start_s, 0.02);
    EXPECT_DOUBLE_EQ(any.end_s, 0.06);
    EXPECT_EQ(any.samples, 5U);
    // The ring: newest first.
    ASSERT_EQ(tr.recent_count(), 5U);
    EXPECT_EQ(tr.recent(0).axis, Episode::kAnyAxis);
    EXPECT_DOUBLE_EQ(tr.recent(0).start_s, 0.09);
    EXPECT_EQ(tr.recent(4).axis, 0);
    EXPECT_DOUBLE_EQ(tr.recent(4).start_s, 0.02);
}

TEST(SaaveEpisodes, FinishClosesAndTheRingKeepsTheLastSixteen) {
    const Detector det(ImuParams{}, DetectorParams{});
    EpisodeTracker tr;
    for (int k = 0; k < 60; ++k) {
        std::array<double, 3> g{k % 2 == 0 ? 11.0 : 0.0, 0.0, 0.0};  // 30 one-sample episodes
        tr.update(0.01 * k, det.detect(g, kNoFlags, kAccelZero, kNoFlags), g);
    }
    tr.update(0.6, det.detect({11.0, 0, 0}, kNoFlags, kAccelZero, kNoFlags), {11.0, 0, 0});
    EXPECT_TRUE(tr.open(0));
    tr.finish();
    EXPECT_FALSE(tr.open(0));
    EXPECT_EQ(tr.episodes(0), 31U);
    EXPECT_EQ(tr.recent_count(), EpisodeTracker::kRingSize);
    EXPECT_DOUBLE_EQ(tr.recent(0).start_s, 0.6);  // the any-axis one, closed after axis 0
    EXPECT_EQ(tr.recent(0).axis, Episode::kAnyAxis);
    EXPECT_EQ(tr.recent(0).samples, 1U);
}

}  // namespace
}  // namespace tumble::saave
