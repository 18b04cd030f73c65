#include "lidar_model.hpp"

#include <algorithm>
#include <cmath>

namespace tumble::rigsim {

LidarModel::LidarModel(const LidarParams& p, const Scenario& sc, uint64_t seed)
    : p_(p), sc_(sc), rng_(seed, 7), bars_(cage_bars(sc.rig)) {
    t0_s_ = rng_.uniform(0.0, kPacketS);
    az0_deg_ = rng_.uniform(0.0, 360.0);
    drift_ = p.clock_drift_ppm_sigma * 1e-6 * rng_.normal();
    // No GPS: the sensor's clock free-runs from its power-up default (docs/protocols/rs16.md
    // §1.1.1); here a fixed date plus the seconds since power-up.
    utc0_ns_ = 1704067200LL * 1000000000LL + static_cast<int64_t>(rng_.uniform(30.0, 90.0) * 1e9);
    for (size_t l = 0; l < 16; ++l) {
        ce_[l] = std::cos(p.elevation_deg[l] * M_PI / 180.0);
        se_[l] = std::sin(p.elevation_deg[l] * M_PI / 180.0);
    }
}

double LidarModel::azimuth_deg(double t_s) const {
    const double a = az0_deg_ + 360.0 * p_.rpm / 60.0 * t_s;
    return a - 360.0 * std::floor(a / 360.0);
}

int64_t LidarModel::utc_ns(double t_s) const {
    return utc0_ns_ + static_cast<int64_t>(std::llround(t_s * (1.0 + drift_) * 1e9));
}

void LidarModel::ray_lidar(int l, double az_deg, Vec3* o, Vec3* d) const {
    const double a = az_deg * M_PI / 180.0, ca = std::cos(a), sa = std::sin(a);
    const size_t i = static_cast<size_t>(l);
    *o = Vec3(p_.optical_rx_m * ca, -p_.optical_rx_m * sa, 0.0);
    *d = Vec3(ce_[i] * ca, -ce_[i] * sa, se_[i]);
}

bool LidarModel::packet(int64_t n, LidarPacket* out) {
    const double t_end = sc_.traj.back().t_s;
    if (firing_time(n, 23, 15) > t_end) return false;
    out->index = n;
    out->t_first_s = firing_time(n, 0, 0);
    out->azimuth0_deg = azimuth_deg(out->t_first_s);
    out->header_utc_ns = utc_ns(out->t_first_s);
    const Pose& T_rig_lidar = sc_.rig.T_rig_lidar;
    for (int s = 0; s < 24; ++s) {
        for (int l = 0; l < 16; ++l) {
            const double t = firing_time(n, s, l);
            Vec3 o, d;
            ray_lidar(l, azimuth_deg(t), &o, &d);
            const Vec3 o_rig = T_rig_lidar * o, d_rig = T_rig_lidar.q * d;
            double r = p_.max_range_m;
            bool hit = false, cage = false;
            double tb = 0.0;
            if (ray_bars(bars_, o_rig, d_rig, r, &tb)) {
                r = tb;
                hit = cage = true;
            }
            const Pose T_w_rig = rig_pose_at(sc_, t);
            double tw = 0.0;
            if (sc_.world.raycast(T_w_rig * o_rig, T_w_rig.q * d_rig, r, &tw)) {
                r = tw;
                hit = true;
                cage = false;
            }
            ++rays_;
            const double noise = rng_.uniform(-p_.noise_halfwidth_m, p_.noise_halfwidth_m);
            const bool lost = rng_.uniform() < p_.dropout;
            const size_t si = static_cast<size_t>(s), li = static_cast<size_t>(l);
            if (!hit || lost || r < p_.min_range_m) {
                out->range_m[si][li] = 0.0;
                out->intensity[si][li] = 0;
                continue;
            }
            out->range_m[si][li] = std::max(p_.min_range_m, r + noise);
            out->intensity[si][li] =
                cage ? 200 : static_cast<uint8_t>(std::clamp(120.0 - 0.6 * r, 5.0, 120.0));
        }
    }
    return true;
}

}  // namespace tumble::rigsim
