// IMU value models of the MTi-30 (docs/protocols/xbus.md §1.6) and VN-100 (docs/protocols/vn100.md
// §2.5), run at the physics rate:
//   truth + bias (turn-on + random walk) + white noise (density * sqrt(f_physics))
//   -> 2nd-order Butterworth low-pass (the device's bandwidth) -> per-axis clip (flag)
//   -> quantisation (LSB) -> boxcar mean over each output period -> output sample.
// The boxcar makes the output's white-noise variance N^2 * f_out, the figure docs/design.md uses
// for SAAVE (2.74e-5 rad^2/s^2 for the MTi-30 at 100 Hz). The output's device time marks the
// centre of its averaging window; the low-pass adds its group delay on top (docs/rigsim.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dynamics.hpp"
#include "rng.hpp"

namespace tumble::rigsim {

struct ImuSpec {
    std::string name;
    double rate_hz = 100.0;
    double gyro_clip_radps = 10.5;
    double accel_clip_mps2 = 200.0;
    double gyro_noise_density = 5.236e-4;   // [rad/s/sqrt(Hz)]
    double accel_noise_density = 5.886e-4;  // [m/s^2/sqrt(Hz)]
    double gyro_bias_sigma_radps = 2e-3;    // turn-on bias, per axis [rad/s]
    double accel_bias_sigma_mps2 = 0.02;    // [m/s^2]
    double gyro_bias_walk = 8.7e-6;         // [rad/s/sqrt(s)]
    double accel_bias_walk = 1.5e-5;        // [m/s^2/sqrt(s)]
    double gyro_bw_hz = 415.0;
    double accel_bw_hz = 375.0;
    double gyro_lsb_radps = 0.0;  // 0: derived as 2 * clip / 65536
    double accel_lsb_mps2 = 0.0;
    double clock_drift_ppm_sigma = 20.0;  // device oscillator vs CLOCK_MONOTONIC
    // Gyro g-sensitivity: a rate error proportional to the specific force, [rad/s per m/s^2].
    // Each unit's 3x3 matrix is drawn with entries uniform in +-this (docs/rigsim.md "IMUs").
    double gyro_g_sensitivity = 0.0;

    static ImuSpec mti30(double gyro_clip_radps = 10.5);
    static ImuSpec vn100();
};

struct ImuOutput {
    int64_t index = 0;
    double t_center_s = 0.0;     // simulation time of the averaging window's centre
    double t_end_s = 0.0;        // end of the window: the device starts sending after this
    double device_time_s = 0.0;  // device clock at the centre [s since device boot]
    Vec3 gyro_radps = Vec3::Zero();
    Vec3 accel_mps2 = Vec3::Zero();
    bool gyro_clip[3] = {false, false, false};
    bool accel_clip[3] = {false, false, false};
};

// True angular velocity (IMU frame) and specific force (IMU frame, R_w_imu^T (a - g)) at an
// IMU mounted at T_rig_imu, with the lever-arm terms of its offset from the COM.
void imu_truth(
    const Kinematics& k, const RigParams& rig, const Pose& T_rig_imu, Vec3* w_imu, Vec3* f_imu);

class Biquad {
  public:
    void design(double fc_hz, double fs_hz);
    void reset(double x);
    double step(double x) {
        const double y = b0_ * x + z1_;
        z1_ = b1_ * x - a1_ * y + z2_;
        z2_ = b2_ * x - a2_ * y;
        return y;
    }
    double group_delay_s() const { return gd_; }

  private:
    double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0, z1_ = 0, z2_ = 0, gd_ = 0;
};

class ImuModel {
  public:
    ImuModel(const ImuSpec& spec,
             const Pose& T_rig_imu,
             double physics_hz,
             uint64_t seed,
             uint64_t stream);
    // Feeds one physics-rate truth sample; appends an output when a period completes.
    void push(double t_s, const Vec3& w_true, const Vec3& f_true, std::vector<ImuOutput>* out);
    // Noise-free, bias-free model (the tests compare it with the truth).
    void set_ideal(bool ideal) { ideal_ = ideal; }
    const ImuSpec& spec() const { return spec_; }
    const Pose& T_rig_imu() const { return T_rig_imu_; }
    double drift() const { return drift_; }
    double device_time(double t_s) const { return (t_s + boot_s_) * (1.0 + drift_); }

  private:
    ImuSpec spec_;
    Pose T_rig_imu_;
    double dt_;
    Rng rng_;
    bool ideal_ = false;
    bool started_ = false;
    double drift_ = 0.0, boot_s_ = 0.0;
    Vec3 bg_, ba_;
    Mat3 g_sens_ = Mat3::Zero();  // this unit's g-sensitivity [rad/s per m/s^2]
    Biquad fg_[3], fa_[3];
    double lsb_g_, lsb_a_;
    // accumulation of the current output period
    int64_t index_ = 0;
    double next_out_s_ = 0.0;
    int n_ = 0;
    double t_sum_ = 0.0;
    Vec3 g_sum_ = Vec3::Zero(), a_sum_ = Vec3::Zero();
    bool gclip_[3] = {false, false, false}, aclip_[3] = {false, false, false};
};

}  // namespace tumble::rigsim
