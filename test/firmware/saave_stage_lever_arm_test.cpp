// rigd's SAAVE stage publishes the lever-arm filter's state (rig.lever_arm_t on
// SAAVE_LEVER_ARM) through its publisher into rigd's own log, read back from the log file: on a
// free-flight tumble of a torque-free asymmetric rigid body whose IMU sits 1 cm off the
// configured lever arm, the estimate finds the true t and the discrepancy flags the wrong
// axis. The stage's per-sample path, the lever-arm publish included, allocates nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <string>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "../support/torque_free.hpp"
#include "daemon/log_writer.hpp"
#include "daemon/publisher.hpp"
#include "daemon/saave_stage.hpp"
#include "lcm/channels.hpp"
#include "rig/lever_arm_t.hpp"
#include "rig/saave_state_t.hpp"
#include "saave/params.hpp"

namespace {

using namespace tumble;
namespace fs = std::filesystem;

// The calibration's lever arm (the prototype rig's, docs/saave.md) and the rig's true one,
// 1 cm off on x. The rotation stays near the body's z axis (below), so x and y are the axes
// perpendicular to it, where the centripetal term ω×(ω×t) carries t most strongly.
const Eigen::Vector3d kConfigured_m(-0.022, -0.085, 0.055);
const Eigen::Vector3d kTrue_m(-0.012, -0.085, 0.055);
// The calibration claims 2 mm per axis: a 1 cm error is then 5 of its sigmas, which the data
// must be able to show (under the filter's default 1 cm prior no 1 cm error could reach 3).
constexpr double kPriorSigma_m = 0.002;
const Eigen::Vector3d kBias_mps2(0.03, -0.02, 0.04);

constexpr int64_t kStart_ns = 5'000'000'000;
constexpr int64_t kPeriod_ns = 10'000'000;  // 100 Hz
constexpr int kSamples = 3000;              // 30 s of flight

struct Motion {
    Eigen::Vector3d omega, omega_dot;
};

// Torque-free rigid body (test/support/torque_free.hpp), inertia diag(0.05, 0.07, 0.09) kg m²,
// ω0 = (6, 3, 8) rad/s, RK4 at 1 kHz, 100 Hz kept. With 2E·I3 > |L|² > 2E·I2 the body turns
// about its major (z) axis and ω wobbles on all three axes, so every component of t is in
// M = [ω̇]× + [ω]×².
std::vector<Motion> free_tumble() {
    std::vector<Motion> out;
    for (const test::RigidBodyRate& r : test::torque_free_rates(
             {6.0, 3.0, 8.0}, {0.05, 0.07, 0.09}, static_cast<std::size_t>(kSamples), 100.0, 10))
        out.push_back({r.omega_radps, r.omega_dot_radps2});
    return out;
}

// The MTi-30 samples of that flight as its device hands them to the stage: gyro ω, accelerometer
// ω̇×t + ω×(ω×t) + bias (free flight: nothing else acts at the centre of mass), both with the
// MTi-30's white noise at 100 Hz.
std::vector<devices::Mti30Sample> mti_samples() {
    const std::vector<Motion> motion = free_tumble();
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double sa = std::sqrt(
        saave::discrete_variance_from_density(saave::kMti30AccelDensity_mps2_sqrthz, 100));
    const double sg = std::sqrt(
        saave::discrete_variance_from_density(saave::kMti30GyroDensity_radps_sqrthz, 100));
    std::vector<devices::Mti30Sample> v;
    v.reserve(motion.size());
    for (size_t k = 0; k < motion.size(); ++k) {
        const Motion& m = motion[k];
        const Eigen::Vector3d a =
            m.omega_dot.cross(kTrue_m) + m.omega.cross(m.omega.cross(kTrue_m)) + kBias_mps2;
        devices::Mti30Sample s;
        s.sample.has_rate_of_turn = s.sample.has_acceleration = true;
        s.sample.packet_counter = static_cast<uint16_t>(k);
        for (int i = 0; i < 3; ++i) {
            s.sample.rate_of_turn_radps[static_cast<size_t>(i)] = m.omega[i] + sg * n01(rng);
            s.sample.acceleration_mps2[static_cast<size_t>(i)] = a[i] + sa * n01(rng);
        }
        s.recv_ns = kStart_ns + static_cast<int64_t>(k) * kPeriod_ns + 2'000'000;
        v.push_back(s);
    }
    return v;
}

int64_t sample_t_ns(size_t k) { return kStart_ns + static_cast<int64_t>(k) * kPeriod_ns; }

saave::PipelineParams stage_params() {
    saave::PipelineParams p;
    p.imu.lever_arm_imu_m = {kConfigured_m.x(), kConfigured_m.y(), kConfigured_m.z()};
    p.imu.lever_arm_sigma_m = kPriorSigma_m;
    // |ω| reaches 10.4 rad/s, close to the MTi-30's 10.5 less the detector's margin: the point
    // is set far above it so no sample counts as saturated and every one is the lever-arm
    // filter's (it needs ω and ω̇ read, not estimated).
    p.imu.gyro_saturation_radps = {30.0, 30.0, 30.0};
    EXPECT_EQ(p.lever_arm_mode, saave::LeverArmMode::kAuto) << "the default";
    return p;
}

// The device the stage asks whether the stream is healthy (only with CAN on): never opened.
struct NoLine : devices::Mti30Io {
    bool write(std::span<const uint8_t>) override { return true; }
    bool set_baud(uint32_t) override { return true; }
    void on_sample(const devices::Mti30Sample&) override {}
};

// What the IMU channel does around its own publish (daemon/imu_channel.cpp on_sample).
void feed(rigd::SaaveStage& stage, const devices::Mti30Sample& s, int64_t t_ns) {
    if (stage.before_publish(s, t_ns)) stage.after_publish(s.recv_ns);
}

struct Logged {
    int64_t timestamp_us;
    rig::lever_arm_t msg;
};

TEST(SaaveStageLeverArm, WrongCalibrationFoundAndFlaggedInRigdsLog) {
    const fs::path dir =
        fs::temp_directory_path() / ("saave-lever-arm-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::vector<devices::Mti30Sample> samples = mti_samples();
    uint64_t stage_published = 0, stage_lever_arm = 0;
    {
        rigd::LogWriter log({.dir = dir.string()});
        ASSERT_TRUE(log.start()) << log.error();
        rigd::Publisher pub(nullptr, &log);
        NoLine line;
        const devices::Mti30Device mti(devices::Mti30Params{}, line);
        rigd::SaaveStage stage(stage_params(), pub, nullptr, mti);
        for (size_t k = 0; k < samples.size(); ++k) feed(stage, samples[k], sample_t_ns(k));
        log.stop();
        EXPECT_EQ(pub.counters().log_dropped, 0u);
        stage_published = stage.published();
        stage_lever_arm = stage.lever_arm_published();
    }

    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path().string());
    ASSERT_EQ(files.size(), 1u);
    lcm::LogFile file(files[0], "r");
    ASSERT_TRUE(file.good());
    std::vector<Logged> lever;
    std::vector<int64_t> state_t_ns;
    int64_t last_state_stamp_us = 0;
    while (const lcm::LogEvent* ev = file.readNextEvent()) {
        if (ev->channel == channels::kSaaveMti30) {
            rig::saave_state_t s{};
            ASSERT_EQ(s.decode(ev->data, 0, ev->datalen), ev->datalen);
            state_t_ns.push_back(s.t_ns);
            last_state_stamp_us = ev->timestamp;
        } else if (ev->channel == channels::kSaaveLeverArm) {
            Logged l{ev->timestamp, {}};
            ASSERT_EQ(l.msg.decode(ev->data, 0, ev->datalen), ev->datalen);
            // Right after the SAAVE state of the sample whose step fused the block, stamped as
            // it; its time is a sample's own, one the stage has already put out.
            EXPECT_EQ(l.timestamp_us, last_state_stamp_us);
            ASSERT_FALSE(state_t_ns.empty());
            EXPECT_LT(l.msg.t_ns, state_t_ns.back());
            EXPECT_TRUE(std::binary_search(state_t_ns.begin(), state_t_ns.end(), l.msg.t_ns))
                << l.msg.t_ns;
            lever.push_back(l);
        }
    }
    const size_t states = state_t_ns.size();
    fs::remove_all(dir);
    EXPECT_EQ(states, samples.size());
    EXPECT_EQ(states, stage_published);
    ASSERT_GT(lever.size(), 100u) << "a block of 10 samples fused about every 0.1 s";
    EXPECT_EQ(lever.size(), stage_lever_arm);

    const rig::lever_arm_t& last = lever.back().msg;
    EXPECT_EQ(int{last.source}, int{rig::lever_arm_t::SOURCE_CAUSAL});
    EXPECT_EQ(static_cast<size_t>(last.blocks_fused), lever.size());
    EXPECT_GT(last.samples_fused, kSamples * 9 / 10);
    // Free flight, nothing clipped, no gap, fast enough throughout: no sample is refused.
    for (int i = 0; i < 8; ++i) EXPECT_EQ(last.rejected[i], 0) << "reason " << i;
    EXPECT_DOUBLE_EQ(last.prior_sigma_m, kPriorSigma_m);
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(last.prior_lever_arm_m[i], kConfigured_m[i]);
    for (size_t k = 1; k < lever.size(); ++k) {
        EXPECT_GT(lever[k].msg.t_ns, lever[k - 1].msg.t_ns);
        EXPECT_EQ(lever[k].msg.blocks_fused, lever[k - 1].msg.blocks_fused + 1);
    }

    Eigen::Vector3d t, sigma;
    for (int i = 0; i < 3; ++i) {
        t[i] = last.lever_arm_m[i];
        sigma[i] = std::sqrt(last.lever_arm_cov_m2[4 * i]);
        // Row-major and symmetric (to rounding: the filter's update is not bit-symmetric).
        for (int j = 0; j < 3; ++j)
            EXPECT_NEAR(last.lever_arm_cov_m2[3 * i + j],
                        last.lever_arm_cov_m2[3 * j + i],
                        1e-9 * (last.lever_arm_cov_m2[4 * i] + last.lever_arm_cov_m2[4 * j]));
    }
    const Eigen::Vector3d err = t - kTrue_m;
    std::printf(
        "lever arm after %zu blocks: t = (%.4f, %.4f, %.4f) m, error (%.2f, %.2f, %.2f) mm, "
        "sigma (%.2f, %.2f, %.2f) mm; discrepancy (%.1f, %.1f, %.1f) sigma; bias (%.3f, %.3f, "
        "%.3f) +- (%.3f, %.3f, %.3f) m/s^2\n",
        lever.size(),
        t.x(),
        t.y(),
        t.z(),
        1e3 * err.x(),
        1e3 * err.y(),
        1e3 * err.z(),
        1e3 * sigma.x(),
        1e3 * sigma.y(),
        1e3 * sigma.z(),
        last.discrepancy_sigmas[0],
        last.discrepancy_sigmas[1],
        last.discrepancy_sigmas[2],
        last.bias_mps2[0],
        last.bias_mps2[1],
        last.bias_mps2[2],
        std::sqrt(last.bias_cov_m2ps4[0]),
        std::sqrt(last.bias_cov_m2ps4[4]),
        std::sqrt(last.bias_cov_m2ps4[8]));
    // x and y, perpendicular to the rotation. On x the estimate keeps some of the prior's pull
    // (0.7 mm, the same for every noise seed): a spin about z makes t_x read −ω_z²·t_x, a
    // constant in the body frame like the x bias, and only the wobble tells the two apart.
    for (int i = 0; i < 2; ++i) {
        EXPECT_LT(std::abs(err[i]), 3.0 * sigma[i]) << "axis " << i;
        EXPECT_LT(std::abs(err[i]), 0.002) << "axis " << i;
    }
    // z, along the rotation: held to its own sigmas.
    EXPECT_LT(std::abs(err.z()), 3.0 * sigma.z());
    EXPECT_GT(last.discrepancy_sigmas[0], 3.0) << "the 1 cm error on x is flagged";
    EXPECT_LT(last.discrepancy_sigmas[1], 3.0) << "y is as calibrated";
    EXPECT_LT(last.discrepancy_sigmas[2], 3.0) << "z is as calibrated";
    for (int i = 0; i < 3; ++i) {
        EXPECT_LT(std::abs(last.bias_mps2[i] - kBias_mps2[i]),
                  3.0 * std::sqrt(last.bias_cov_m2ps4[4 * i]))
            << "bias axis " << i;
    }
}

// The per-sample path (pipeline, SAAVE_MTI30, SAAVE_LEVER_ARM) into a sink that keeps nothing:
// once the publisher's buffer has grown to the largest message, no sample allocates.
struct CountingSink final : rigd::LogSink {
    uint64_t states = 0, lever_arm = 0;
    bool submit(std::string_view channel, int64_t, std::span<const uint8_t>) override {
        if (channel == channels::kSaaveMti30) ++states;
        if (channel == channels::kSaaveLeverArm) ++lever_arm;
        return true;
    }
};

TEST(SaaveStageLeverArm, PublishingTheLeverArmAllocatesNothing) {
    const std::vector<devices::Mti30Sample> samples = mti_samples();
    CountingSink sink;
    rigd::Publisher pub(nullptr, &sink);
    NoLine line;
    const devices::Mti30Device mti(devices::Mti30Params{}, line);
    rigd::SaaveStage stage(stage_params(), pub, nullptr, mti);
    size_t k = 0;
    for (; k < samples.size() && sink.lever_arm == 0; ++k) feed(stage, samples[k], sample_t_ns(k));
    ASSERT_EQ(sink.lever_arm, 1u);
    const uint64_t before = tumble::test::allocations();
    for (; k < samples.size(); ++k) feed(stage, samples[k], sample_t_ns(k));
    const uint64_t allocs = tumble::test::allocations() - before;
    EXPECT_EQ(allocs, 0u);
    EXPECT_GT(sink.lever_arm, 100u);
    EXPECT_EQ(sink.lever_arm, stage.lever_arm_published());
    EXPECT_EQ(sink.states, samples.size());
}

}  // namespace
