// Synthetic rig logs for the rigmap tests: a structured scene (synthetic_scene.hpp) ray-cast by
// an RS-16 model at every firing instant from a closed-form motion (so scans are skewed as on
// the real sensor), encoded into real MSOP/DIFOP datagrams with common/rs16, MTi-30 samples
// from the same motion, a calibration message; everything as LCM events in receive order.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "../support/mti30_frame.hpp"
#include "geometry/so3.hpp"
#include "lcm/channels.hpp"
#include "rig/calibration_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/rig.hpp"
#include "rig/rig_lcm.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"
#include "rs16/scan.hpp"
#include "synthetic_scene.hpp"

namespace tumble::testing {

struct SynthEvent {
    int64_t recv_ns = 0;
    std::string channel;
    std::vector<uint8_t> data;
};

/// Body (MTi-30) motion: static until t_move_s, then a constant body rate, a constant world
/// acceleration for accel_s and constant velocity after it. Times from the run start [s].
struct SynthMotion {
    double t_move_s = 1.0;
    Eigen::Vector3d omega_b_radps{0.15, -0.1, 0.6};
    Eigen::Vector3d accel_w_mps2{2.0, 0.6, 0.0};
    double accel_s = 0.5;
    Eigen::Vector3d p0_w_m{-2.0, -1.0, 1.2};
    double yaw0_rad = 0.4;

    double tau(double t) const { return std::max(0.0, t - t_move_s); }
    Eigen::Quaterniond q_w_b(double t) const {
        return Eigen::Quaterniond(Eigen::AngleAxisd(yaw0_rad, Eigen::Vector3d::UnitZ())) *
               geometry::exp_quat(omega_b_radps * tau(t));
    }
    Eigen::Vector3d p_w_b(double t) const {
        const double u = tau(t), ua = std::min(u, accel_s);
        return p0_w_m + 0.5 * accel_w_mps2 * ua * ua + accel_w_mps2 * accel_s * (u - ua);
    }
    Eigen::Vector3d a_w(double t) const {
        const double u = t - t_move_s;
        return (u >= 0.0 && u < accel_s) ? accel_w_mps2 : Eigen::Vector3d::Zero();
    }
    Eigen::Vector3d omega_b(double t) const {
        return t >= t_move_s ? omega_b_radps : Eigen::Vector3d::Zero();
    }
};

struct SynthOptions {
    double duration_s = 3.0;
    double imu_rate_hz = 100.0;
    bool lidar_t_ns = true;  ///< set lidar_packet_t.t_ns (else only recv_ns)
    bool imu_t_ns = true;
    double range_noise_m = 0.0;
    unsigned seed = 7;
    bool calibration = true;
    bool difop = true;
    /// Accelerometer bias added after the static start (an imperfect IMU) [m/s^2].
    Eigen::Vector3d accel_bias_after_start_mps2 = Eigen::Vector3d::Zero();
    /// Hook to damage the stream: called on every event before it is stored; false drops it.
    std::function<bool(SynthEvent&)> edit;
};

inline constexpr int64_t kSynthStartNs = 1'000'000'000'000LL;  // 1000 s of CLOCK_MONOTONIC
inline constexpr int64_t kSynthUtcOffsetNs = 1'700'000'000'000'000'000LL;  // lidar clock

/// The synthetic rig: default_rig() with the MTi-30 turned 90 deg about z (a real extrinsic).
inline rigspec::Rig synth_rig() {
    rigspec::Rig r = rigspec::default_rig();
    for (auto& s : r.sensors)
        if (s.name == "mti30")
            s.q_rig_sensor = Eigen::Quaterniond(
                Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
    return r;
}

template <class Msg>
SynthEvent make_event(int64_t recv_ns, const std::string& channel, const Msg& m) {
    SynthEvent e;
    e.recv_ns = recv_ns;
    e.channel = channel;
    e.data.resize(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(e.data.data(), 0, static_cast<int>(e.data.size()));
    return e;
}

struct SynthLog {
    std::vector<SynthEvent> events;
    rigspec::Rig rig;
    SynthMotion motion;
    Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
    /// True lidar pose in the synthetic world at run time t [s].
    Eigen::Isometry3d T_w_lidar(double t) const {
        Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
        T_w_b.linear() = motion.q_w_b(t).toRotationMatrix();
        T_w_b.translation() = motion.p_w_b(t);
        return T_w_b * T_imu_lidar;
    }
    static double run_time(double mono_s) {
        return mono_s - static_cast<double>(kSynthStartNs) * 1e-9;
    }
};

inline void add_imu(SynthLog& log, const SynthOptions& o) {
    const SynthMotion& mo = log.motion;
    const double dt = 1.0 / o.imu_rate_hz;
    const Eigen::Vector3d g(0.0, 0.0, -9.80665);
    const auto n = static_cast<int64_t>(o.duration_s * o.imu_rate_hz);
    for (int64_t k = 0; k <= n; ++k) {
        const double t = static_cast<double>(k) * dt;
        rig::imu_sample_t m{};
        m.device = int8_t{rig::imu_sample_t::DEVICE_MTI30};
        const int64_t t_ns = kSynthStartNs + static_cast<int64_t>(std::llround(t * 1e9));
        m.t_ns = o.imu_t_ns ? t_ns : 0;
        m.device_time_ns = static_cast<int64_t>(k) * 10'000'000;
        m.seq = k;
        m.packet_counter = static_cast<int32_t>(k & 0xFFFF);
        // The sample held over [t, t + dt): the rate is constant there; the specific force
        // is taken at the midpoint attitude, which makes the preintegration's midpoint rule
        // exact for a constant rate and a constant world acceleration (docs/stretch.md).
        const Eigen::Vector3d w = mo.omega_b(t);
        const Eigen::Vector3d f = mo.q_w_b(t + 0.5 * dt).conjugate() * (mo.a_w(t) - g);
        Eigen::Vector3d fb = f;
        if (t >= mo.t_move_s) fb += o.accel_bias_after_start_mps2;
        for (int a = 0; a < 3; ++a) {
            m.gyro_radps[a] = w[a];
            m.accel_mps2[a] = fb[a];
        }
        put_mti30_frame(m);
        // Received after the frame's bytes at 115200 baud (the recv-only floor), or later.
        m.recv_ns =
            t_ns + (o.imu_t_ns ? 5'000'000 : static_cast<int64_t>(m.raw_len * 10.0 / 115200 * 1e9));
        log.events.push_back(make_event(m.recv_ns, channels::kImuMti30, m));
    }
}

inline void add_lidar(SynthLog& log, const SynthOptions& o, const Scene& scene) {
    const rs16::SensorModel model = rs16::make_sensor_model(rs16::DecodeParams{});
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<double> noise(-o.range_noise_m, o.range_noise_m);
    const int64_t packet_ns = rs16::packet_duration_ns(rs16::ReturnMode::kStrongest);
    const auto packets = static_cast<int64_t>(o.duration_s * 1e9 / static_cast<double>(packet_ns));
    rs16::MsopPoints p10{}, p20{};
    std::array<uint8_t, rs16::kPacketBytes> buf{};
    for (int64_t n = 0; n < packets; ++n) {
        const int64_t t_first_ns = kSynthStartNs + 2'000'000 + n * packet_ns;
        rs16::MsopBuildInput in;
        in.header_utc_ns = t_first_ns + kSynthUtcOffsetNs;
        in.start_azimuth_cdeg = std::fmod(static_cast<double>(n) * 12.0 * 40.0 + 5.0, 36000.0);
        in.block_step_cdeg = 40.0;
        // Probe the sensor geometry at 10 m and 20 m: the point is affine in the range.
        for (auto& f : in.range_m) f.fill(10.0);
        rs16::convert_msop(rs16::build_msop(in), model, p10);
        for (auto& f : in.range_m) f.fill(20.0);
        rs16::convert_msop(rs16::build_msop(in), model, p20);
        for (std::size_t b = 0; b < rs16::kBlocks; ++b) {
            for (std::size_t r = 0; r < rs16::kRecordsPerBlock; ++r) {
                const rs16::Point& a = p10.points[b * 32 + r];
                const rs16::Point& c = p20.points[b * 32 + r];
                const Eigen::Vector3d d_l =
                    (Eigen::Vector3d(c.x_m, c.y_m, c.z_m) - Eigen::Vector3d(a.x_m, a.y_m, a.z_m)) /
                    10.0;
                const Eigen::Vector3d o_l = Eigen::Vector3d(a.x_m, a.y_m, a.z_m) - 10.0 * d_l;
                const double t =
                    static_cast<double>(t_first_ns - kSynthStartNs + a.time_offset_ns) * 1e-9;
                const Eigen::Isometry3d T = log.T_w_lidar(t);
                const double dn = d_l.norm();
                const double s = scene.cast(T * o_l, T.linear() * d_l / dn);
                double range = s / dn;
                if (!(range < 100.0))
                    range = 0.0;
                else
                    range += noise(rng);
                in.range_m[2 * b + r / 16][r % 16] = range;
                in.intensity[2 * b + r / 16][r % 16] = 100;
            }
        }
        rs16::encode_msop(rs16::build_msop(in), buf);
        rig::lidar_packet_t m{};
        m.recv_ns = t_first_ns + packet_ns + (o.lidar_t_ns ? 150'000 : 0);
        m.recv_user_ns = m.recv_ns + 15'000;
        m.device_time_ns = in.header_utc_ns / 1000 * 1000;
        m.t_ns = o.lidar_t_ns ? t_first_ns : 0;
        m.seq = n;
        m.src_port = 6699;
        m.dst_port = 6699;
        m.len = static_cast<int32_t>(buf.size());
        m.data.assign(buf.begin(), buf.end());
        log.events.push_back(make_event(m.recv_ns, channels::kRs16Msop, m));
    }
    if (o.difop) {
        rs16::Difop d;
        d.return_mode_byte = 1;
        d.top_frm = {0x06, 0x23, 0x06, 0x06, 0xA0};  // not a 1 cm code: 5 mm (rs16.md §1.3)
        d.bot_frm = {0x08, 0x02, 0x09, 0x01, 0xF0};
        rs16::encode_difop(d, buf);
        rig::lidar_packet_t m{};
        m.recv_ns = kSynthStartNs + 1'000'000;
        m.len = static_cast<int32_t>(buf.size());
        m.data.assign(buf.begin(), buf.end());
        m.src_port = 7788;
        m.dst_port = 7788;
        log.events.push_back(make_event(m.recv_ns, channels::kRs16Difop, m));
    }
}

/// The whole log, calibration first, then every event by receive time.
inline SynthLog make_synth_log(const SynthOptions& o = {},
                               const SynthMotion& motion = {},
                               const Scene& scene = yard_scene()) {
    SynthLog log;
    log.rig = synth_rig();
    log.motion = motion;
    log.T_imu_lidar = log.rig.T_lidar_sensor("mti30")->inverse();
    add_imu(log, o);
    add_lidar(log, o, scene);
    std::stable_sort(
        log.events.begin(), log.events.end(), [](const SynthEvent& a, const SynthEvent& b) {
            return a.recv_ns < b.recv_ns;
        });
    if (o.calibration) {
        log.events.insert(log.events.begin(),
                          make_event(kSynthStartNs,
                                     channels::kCalibration,
                                     rigspec::to_message(log.rig, kSynthStartNs)));
    }
    if (o.edit) {
        std::vector<SynthEvent> kept;
        for (SynthEvent& e : log.events)
            if (o.edit(e)) kept.push_back(std::move(e));
        log.events = std::move(kept);
    }
    return log;
}

}  // namespace tumble::testing
