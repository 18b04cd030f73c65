// rigsim's IMU models against finite differences of the true trajectory (HRMC-like motion:
// smooth, up to ~6 rad/s and ~50 m/s^2), until they clip.
#include <gtest/gtest.h>

#include <cmath>

#include "imu_model.hpp"
#include "scenes.hpp"

using namespace tumble::rigsim;

namespace {

// Pose of an IMU in the world at physics index k.
Pose imu_pose(const Scenario& sc, size_t k, const Pose& T_rig_imu) {
    const Kinematics& K = sc.traj[k];
    const Pose T_w_rig{K.s.q, K.s.p_m - K.s.q * sc.rig.com_rig_m};
    return T_w_rig * T_rig_imu;
}

struct Fd {
    Vec3 w, f;
};

// Angular rate and specific force in the IMU frame by central differences of the poses.
Fd finite_difference(const Scenario& sc, size_t k, const Pose& T_rig_imu) {
    const double h = sc.dt_s;
    const Pose a = imu_pose(sc, k - 1, T_rig_imu), b = imu_pose(sc, k, T_rig_imu),
               c = imu_pose(sc, k + 1, T_rig_imu);
    Fd out;
    out.w = tumble::geometry::log_quat(a.q.conjugate() * c.q) / (2 * h);
    const Vec3 acc = (a.t - 2 * b.t + c.t) / (h * h);
    out.f = b.q.conjugate() * (acc - gravity_world());
    return out;
}

struct Compare {
    double max_w_err = 0, max_f_err = 0, max_jerk = 0, max_dw = 0;
    int clipped = 0, compared = 0;
    bool clipped_value_ok = true;
};

Compare compare(const Scenario& sc, const ImuSpec& spec, const Pose& T_rig_imu) {
    ImuModel m(spec, T_rig_imu, 1.0 / sc.dt_s, 1, 1);
    m.set_ideal(true);
    std::vector<ImuOutput> outs;
    std::vector<Fd> fd(sc.traj.size());
    for (size_t k = 1; k + 1 < sc.traj.size(); ++k) {
        Vec3 w, f;
        imu_truth(sc.traj[k], sc.rig, T_rig_imu, &w, &f);
        m.push(sc.traj[k].t_s, w, f, &outs);
        fd[k] = finite_difference(sc, k, T_rig_imu);
    }
    Compare c;
    for (size_t k = 2; k + 1 < sc.traj.size(); ++k) {
        c.max_jerk = std::max(c.max_jerk, (fd[k].f - fd[k - 1].f).norm() / sc.dt_s);
        c.max_dw = std::max(c.max_dw, (fd[k].w - fd[k - 1].w).norm() / sc.dt_s);
    }
    for (const ImuOutput& o : outs) {
        // mean of the finite differences over the output's window (t_center +- half period)
        const double half = 0.5 / spec.rate_hz;
        const double f0 = std::ceil((o.t_center_s - half) / sc.dt_s) + 1;
        const double f1 = std::floor((o.t_center_s + half) / sc.dt_s);
        if (f0 < 2 || f1 + 2 >= static_cast<double>(sc.traj.size())) continue;
        const size_t k0 = static_cast<size_t>(f0), k1 = static_cast<size_t>(f1);
        Vec3 w = Vec3::Zero(), f = Vec3::Zero();
        for (size_t k = k0; k <= k1; ++k) {
            w += fd[k].w;
            f += fd[k].f;
        }
        w /= static_cast<double>(k1 - k0 + 1);
        f /= static_cast<double>(k1 - k0 + 1);
        bool clip = false;
        for (int a = 0; a < 3; ++a) clip = clip || o.gyro_clip[a];
        if (clip) {
            ++c.clipped;
            for (int a = 0; a < 3; ++a)
                if (o.gyro_clip[a] && std::abs(o.gyro_radps[a]) > spec.gyro_clip_radps + 1e-12)
                    c.clipped_value_ok = false;
            continue;
        }
        ++c.compared;
        c.max_w_err = std::max(c.max_w_err, (o.gyro_radps - w).norm());
        c.max_f_err = std::max(c.max_f_err, (o.accel_mps2 - f).norm());
    }
    return c;
}

}  // namespace

TEST(Imu, SpecificForceAndRateAgreeWithFiniteDifferences) {
    const Scenario sc = make_hrmc(3, 8.0);
    for (const bool mti : {true, false}) {
        const ImuSpec spec = mti ? ImuSpec::mti30() : ImuSpec::vn100();
        const Pose T = mti ? sc.rig.T_rig_mti30 : sc.rig.T_rig_vn100;
        const Compare c = compare(sc, spec, T);
        ASSERT_GT(c.compared, 500);
        // The model's only departure from the truth is its bandwidth filter: a lag of its
        // group delay (~0.54 ms at 415 Hz, ~0.88 ms at 256 Hz), so the error is bounded by
        // delay x the largest rate of change; x1.5 for the filter's gain ripple, plus the
        // finite differences' own O(h^2) error.
        const double gd_g = std::sqrt(2.0) / (2 * M_PI * spec.gyro_bw_hz);
        const double gd_a = std::sqrt(2.0) / (2 * M_PI * spec.accel_bw_hz);
        EXPECT_LT(c.max_w_err, 1.5 * gd_g * c.max_dw + 1e-3) << spec.name;
        EXPECT_LT(c.max_f_err, 1.5 * gd_a * c.max_jerk + 1e-2) << spec.name;
        EXPECT_GT(c.max_f_err, 0.0);
    }
}

TEST(Imu, ClipsAtTheConfiguredPointAndFlagsIt) {
    const Scenario sc = make_hrmc(3, 8.0);
    const ImuSpec spec = ImuSpec::mti30(2.0);  // far below the run's peaks
    const Compare c = compare(sc, spec, sc.rig.T_rig_mti30);
    EXPECT_GT(c.clipped, 10);
    EXPECT_TRUE(c.clipped_value_ok);
    // the unclipped samples still agree (same bound as above)
    const double gd = std::sqrt(2.0) / (2 * M_PI * spec.gyro_bw_hz);
    EXPECT_LT(c.max_w_err, 1.5 * gd * c.max_dw + 1e-3);
}

TEST(Imu, WhiteNoiseVarianceIsDensitySquaredTimesRate) {
    // At rest: output variance N^2 f_out (the figure SAAVE uses, docs/design.md).
    const ImuSpec spec = ImuSpec::mti30();
    ImuModel m(spec, Pose{}, 10000.0, 5, 1);
    std::vector<ImuOutput> outs;
    for (int k = 0; k < 10000 * 60; ++k)
        m.push(static_cast<double>(k) * 1e-4, Vec3::Zero(), Vec3(0, 0, kGravity), &outs);
    double mean = 0, var = 0;
    for (const auto& o : outs) mean += o.gyro_radps.x();
    mean /= static_cast<double>(outs.size());
    for (const auto& o : outs) var += std::pow(o.gyro_radps.x() - mean, 2);
    var /= static_cast<double>(outs.size() - 1);
    const double expect = std::pow(spec.gyro_noise_density, 2) * spec.rate_hz;  // 2.74e-5
    // 6000 samples: the variance estimate's relative sd is sqrt(2/6000) = 1.8 %; 10 % margin
    // (the bandwidth filter passes slightly less than the whole boxcar band).
    EXPECT_NEAR(var / expect, 1.0, 0.10);
    EXPECT_NEAR(static_cast<double>(outs.size()), 6000.0, 2.0);
}

TEST(Imu, GSensitivityIsARateErrorProportionalToSpecificForce) {
    // Noise and bias off: the gyro reads the unit's g-sensitivity matrix times the specific
    // force, within the datasheet magnitude per entry (xbus.md §1.6: 0.006 deg/s/g), and
    // changes sign with the force.
    ImuSpec spec = ImuSpec::mti30();
    spec.gyro_noise_density = spec.accel_noise_density = 0.0;
    spec.gyro_bias_sigma_radps = spec.accel_bias_sigma_mps2 = 0.0;
    spec.gyro_bias_walk = spec.accel_bias_walk = 0.0;
    spec.gyro_lsb_radps = 1e-9;  // quantisation below the effect
    const auto mean_gyro = [&](const Vec3& f) {
        ImuModel m(spec, Pose{}, 10000.0, 5, 1);
        std::vector<ImuOutput> outs;
        for (int k = 0; k < 10000; ++k)
            m.push(static_cast<double>(k) * 1e-4, Vec3::Zero(), f, &outs);
        Vec3 sum = Vec3::Zero();
        for (size_t i = 10; i < outs.size(); ++i) sum += outs[i].gyro_radps;
        return Vec3(sum / static_cast<double>(outs.size() - 10));
    };
    const Vec3 up = mean_gyro(Vec3(0, 0, 100.0)), down = mean_gyro(Vec3(0, 0, -100.0));
    EXPECT_GT(up.norm(), 0.1 * spec.gyro_g_sensitivity * 100.0);
    EXPECT_LE(up.cwiseAbs().maxCoeff(), spec.gyro_g_sensitivity * 100.0 * (1.0 + 1e-6));
    EXPECT_LT((up + down).norm(), 1e-9);
    EXPECT_NEAR(spec.gyro_g_sensitivity, 1.068e-5, 1e-8);
}
