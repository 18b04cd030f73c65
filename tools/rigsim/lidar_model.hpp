// RS-16 model: every laser ray-cast at its own firing instant (docs/protocols/rs16.md §2.1: 55.5 µs
// per firing sequence, 2.8 µs per laser, 24 sequences per MSOP packet) from the true pose at that
// instant, in the XYZ convention of docs/protocols/rs16.md §1.5 inverted: laser l at azimuth a
// (clockwise seen from above) and elevation w leaves the optical centre Rx (cos a, -sin a, 0) along
// (cos w cos a, -cos w sin a, sin w) in the lidar frame; the packet carries the distance from
// that centre. The rig's cage bars are in view.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "rng.hpp"
#include "scenes.hpp"

namespace tumble::rigsim {

struct LidarParams {
    double rpm = 600.0;
    double max_range_m = 150.0;         // no return beyond (paper §5: up to 150 m)
    double min_range_m = 0.2;           // closer surfaces give no return
    double noise_halfwidth_m = 0.02;    // uniform range noise in +-2 cm (paper §5: "+-2 cm")
    double dropout = 0.002;             // probability that a return is lost
    double range_resolution_m = 0.005;  // 0.5 cm firmware (docs/protocols/rs16.md §1.3)
    double clock_drift_ppm_sigma = 30.0;
    double optical_rx_m = 0.03825;  // docs/protocols/rs16.md §1.5
    // The vertical angle of each laser (RoboSense's laser order, docs/protocols/rs16.md §3): the
    // angles measured for the RS-16 of the paper lab's rig, which its DIFOP carries
    // (docs/rigsim.md "Lidar angles"), within 0.04 deg of the nominal -15..-1, 15..1.
    std::array<double, 16> elevation_deg{-15.0328,
                                         -13.0106,
                                         -11.0239,
                                         -9.0100,
                                         -7.0086,
                                         -5.0255,
                                         -3.0303,
                                         -1.0276,
                                         14.9860,
                                         12.9970,
                                         10.9756,
                                         8.9960,
                                         6.9945,
                                         4.9758,
                                         2.9803,
                                         0.9775};
};

inline constexpr double kSeqS = 55.5e-6;        // firing sequence (docs/protocols/rs16.md §2.1)
inline constexpr double kLaserS = 2.8e-6;       // between lasers
inline constexpr double kPacketS = 24 * kSeqS;  // 1.332 ms

// One MSOP packet's worth of firings, in physical units.
struct LidarPacket {
    int64_t index = 0;
    double t_first_s = 0.0;                            // simulation time of the first firing
    double azimuth0_deg = 0.0;                         // azimuth of the first firing, [0, 360)
    int64_t header_utc_ns = 0;                         // sensor clock at the first firing
    std::array<std::array<double, 16>, 24> range_m{};  // 0: no return
    std::array<std::array<uint8_t, 16>, 24> intensity{};
};

class LidarModel {
  public:
    LidarModel(const LidarParams& p, const Scenario& sc, uint64_t seed);
    // Firing instant of laser l in sequence s of packet n (simulation time).
    double firing_time(int64_t n, int s, int l) const {
        return t0_s_ + (static_cast<double>(n) * 24 + s) * kSeqS + l * kLaserS;
    }
    double azimuth_deg(double t_s) const;
    // Casts packet n; false when its last firing is past the end of the trajectory.
    bool packet(int64_t n, LidarPacket* out);
    int64_t utc_ns(double t_s) const;
    double block_step_cdeg() const { return 36000.0 * p_.rpm / 60.0 * 2.0 * kSeqS; }
    const LidarParams& params() const { return p_; }
    // Ray (origin, unit direction) of a laser at an azimuth, in the lidar frame.
    void ray_lidar(int l, double az_deg, Vec3* o, Vec3* d) const;
    int64_t rays_cast() const { return rays_; }

  private:
    LidarParams p_;
    const Scenario& sc_;
    Rng rng_;
    std::vector<Bar> bars_;
    double t0_s_ = 0.0, az0_deg_ = 0.0, drift_ = 0.0;
    int64_t utc0_ns_ = 0;
    std::array<double, 16> ce_{}, se_{};
    int64_t rays_ = 0;
};

}  // namespace tumble::rigsim
