#include "imu_model.hpp"

#include <cmath>

namespace tumble::rigsim {

ImuSpec ImuSpec::mti30(double gyro_clip_radps) {
    ImuSpec s;  // xbus.md §1.6; the clip point is configuration (paper §5: 10.5 rad/s)
    s.name = "mti30";
    s.gyro_clip_radps = gyro_clip_radps;
    // 0.006 deg/s/g (calibrated, xbus.md §1.6) = 1.07e-5 rad/s per m/s^2.
    s.gyro_g_sensitivity = 0.006 * M_PI / 180.0 / 9.80665;
    return s;
}

ImuSpec ImuSpec::vn100() {
    ImuSpec s;  // vn100.md §2.5 ranges (not confirmed there); noise from the VN-100 datasheet
    s.name = "vn100";
    s.gyro_clip_radps = 34.9;
    s.accel_clip_mps2 = 16.0 * 9.80665;
    s.gyro_noise_density = 0.0035 * M_PI / 180.0;
    s.accel_noise_density = 0.14e-3 * 9.80665;
    s.gyro_bias_sigma_radps = 1.5e-3;
    s.accel_bias_sigma_mps2 = 0.03;
    s.gyro_bias_walk = 5e-6;
    s.accel_bias_walk = 2e-5;
    s.gyro_bw_hz = 256.0;
    s.accel_bw_hz = 256.0;
    return s;
}

void imu_truth(
    const Kinematics& k, const RigParams& rig, const Pose& T_rig_imu, Vec3* w_imu, Vec3* f_imu) {
    const Vec3 r = T_rig_imu.t - rig.com_rig_m;  // COM -> IMU, rig frame
    const Vec3& w = k.s.w_radps;
    const Vec3 a_rig_frame = k.dw_radps2.cross(r) + w.cross(w.cross(r));
    const Vec3 a_world = k.a_mps2 + k.s.q * a_rig_frame;
    const Quat q_w_imu = k.s.q * T_rig_imu.q;
    *f_imu = q_w_imu.conjugate() * (a_world - gravity_world());
    *w_imu = T_rig_imu.q.conjugate() * w;
}

void Biquad::design(double fc_hz, double fs_hz) {
    // Butterworth by the bilinear transform with pre-warping.
    const double K = std::tan(M_PI * fc_hz / fs_hz), r2 = std::sqrt(2.0);
    const double norm = 1.0 / (1.0 + r2 * K + K * K);
    b0_ = K * K * norm;
    b1_ = 2.0 * b0_;
    b2_ = b0_;
    a1_ = 2.0 * (K * K - 1.0) * norm;
    a2_ = (1.0 - r2 * K + K * K) * norm;
    gd_ = r2 / (2.0 * M_PI * fc_hz);  // low-frequency group delay of the analogue prototype
}

void Biquad::reset(double x) {
    z1_ = x * (1.0 - b0_);
    z2_ = x * (b2_ - a2_);
}

ImuModel::ImuModel(
    const ImuSpec& spec, const Pose& T_rig_imu, double physics_hz, uint64_t seed, uint64_t stream)
    : spec_(spec), T_rig_imu_(T_rig_imu), dt_(1.0 / physics_hz), rng_(seed, stream) {
    drift_ = spec.clock_drift_ppm_sigma * 1e-6 * rng_.normal();
    boot_s_ = rng_.uniform(20.0, 60.0);  // the device booted this long before t = 0
    for (int a = 0; a < 3; ++a) {
        bg_[a] = spec.gyro_bias_sigma_radps * rng_.normal();
        ba_[a] = spec.accel_bias_sigma_mps2 * rng_.normal();
        fg_[a].design(spec.gyro_bw_hz, physics_hz);
        fa_[a].design(spec.accel_bw_hz, physics_hz);
    }
    // The unit's g-sensitivity from a stream of its own, so that the other draws stay as they
    // were (stream + 1000: the IMU streams are small numbers).
    Rng gs(seed, stream + 1000);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) g_sens_(r, c) = spec.gyro_g_sensitivity * gs.uniform(-1.0, 1.0);
    lsb_g_ = spec.gyro_lsb_radps > 0 ? spec.gyro_lsb_radps : 2.0 * spec.gyro_clip_radps / 65536.0;
    lsb_a_ = spec.accel_lsb_mps2 > 0 ? spec.accel_lsb_mps2 : 2.0 * spec.accel_clip_mps2 / 65536.0;
    // First output period ends at the next multiple of the period in device time.
    const double period = 1.0 / spec.rate_hz;
    const double dev0 = device_time(0.0);
    const double first_dev = std::ceil(dev0 / period) * period;
    next_out_s_ = first_dev / (1.0 + drift_) - boot_s_;
    index_ = static_cast<int64_t>(std::llround(first_dev / period));
}

void ImuModel::push(double t_s,
                    const Vec3& w_true,
                    const Vec3& f_true,
                    std::vector<ImuOutput>* out) {
    if (t_s > next_out_s_ && n_ > 0) {
        ImuOutput o;
        o.index = index_;
        o.t_end_s = next_out_s_;
        o.t_center_s = t_sum_ / n_;
        o.device_time_s = device_time(o.t_center_s);
        o.gyro_radps = g_sum_ / n_;
        o.accel_mps2 = a_sum_ / n_;
        for (int a = 0; a < 3; ++a) {
            o.gyro_clip[a] = gclip_[a];
            o.accel_clip[a] = aclip_[a];
            gclip_[a] = aclip_[a] = false;
        }
        out->push_back(o);
        ++index_;
        next_out_s_ = (static_cast<double>(index_) / spec_.rate_hz) / (1.0 + drift_) - boot_s_;
        n_ = 0;
        t_sum_ = 0.0;
        g_sum_.setZero();
        a_sum_.setZero();
    }
    const double sq = std::sqrt(1.0 / dt_);
    Vec3 g = w_true, f = f_true;
    if (!ideal_) {
        g += g_sens_ * f_true;
        for (int a = 0; a < 3; ++a) {
            bg_[a] += spec_.gyro_bias_walk * std::sqrt(dt_) * rng_.normal();
            ba_[a] += spec_.accel_bias_walk * std::sqrt(dt_) * rng_.normal();
            g[a] += bg_[a] + spec_.gyro_noise_density * sq * rng_.normal();
            f[a] += ba_[a] + spec_.accel_noise_density * sq * rng_.normal();
        }
    }
    if (!started_) {
        for (int a = 0; a < 3; ++a) {
            fg_[a].reset(g[a]);
            fa_[a].reset(f[a]);
        }
        started_ = true;
    }
    for (int a = 0; a < 3; ++a) {
        double gv = fg_[a].step(g[a]), av = fa_[a].step(f[a]);
        if (std::abs(gv) >= spec_.gyro_clip_radps) {
            gv = std::copysign(spec_.gyro_clip_radps, gv);
            gclip_[a] = true;
        }
        if (std::abs(av) >= spec_.accel_clip_mps2) {
            av = std::copysign(spec_.accel_clip_mps2, av);
            aclip_[a] = true;
        }
        if (!ideal_) {
            gv = std::round(gv / lsb_g_) * lsb_g_;
            av = std::round(av / lsb_a_) * lsb_a_;
        }
        g_sum_[a] += gv;
        a_sum_[a] += av;
    }
    t_sum_ += t_s;
    ++n_;
}

}  // namespace tumble::rigsim
