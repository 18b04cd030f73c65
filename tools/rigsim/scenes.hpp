// The two suites' worlds and motions (docs/design.md "Simulated world"): TIGS-like (pushed down a
// rough ~30 deg hill with trees and a building, tumbling to rest) and HRMC-like (a furnished
// room, the rig pulled by two ropes along a prescribed smooth trajectory with rope jerks).
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "dynamics.hpp"
#include "world.hpp"

namespace tumble::rigsim {

struct TigsParams {
    double slope_deg = 30.0;        // hill inclination
    double slope_len_m = 8.0;       // length along the slope
    double fillet_m = 0.6;          // rounding of the hill's top and foot
    double rough_amp_m = 0.06;      // amplitude of the terrain's bumps
    double grass_amp_m = 0.01;      // per-sample roughness
    double valley_curv_pm = 0.015;  // shallow valley along the fall line, z += c y^2
    double push_N = 90.0;           // peak of the hand's push
    double push_s = 0.30;           // its duration
    double push_yaw_rad = 0.0;      // heading of the push and the rig's yaw at rest
    double start_static_s = 2.0;    // rest before the push
    double end_static_s = 2.0;      // rest kept after the rig comes to rest
    double max_s = 16.0;            // a run never lasts longer
    ContactParams contact;
    double physics_hz = 10000.0;
};

struct HrmcParams {
    double room_x_m = 16.0, room_y_m = 16.0, room_z_m = 8.0;  // 2048 m^3 (Table 1: 2.05e3)
    double start_static_s = 2.0;
    double end_static_s = 1.5;
    double duration_s = 15.0;
    double peak_w_radps = 5.0;  // the run's target peak angular speed
    double peak_a_mps2 = 40.0;  // the run's target peak kinematic acceleration
    int pattern = 0;            // 0 figure-eights, 1 zig-zags, 2 straight pulls, 3 mixed
    double physics_hz = 10000.0;
};

// draw > 0: a fresh draw of the same seed's parameters (make_tigs redraws a run that misses
// the paper's envelope, as the experimenters repeated a trial that did not tumble).
TigsParams tigs_params(uint64_t seed, int draw = 0);

// The envelope a TIGS run is kept for (paper §5.1, Table 1; docs/rigsim.md).
struct TigsEnvelope {
    double min_peak_w_radps = 12.0, max_peak_w_radps = 19.0;
    double mti30_clip_radps = 10.5;  // some axis of the MTi-30 must pass it (saturation)
    double min_displacement_m = 5.0, max_displacement_m = 10.0;
    int max_draws = 8;  // then the last draw is kept, whatever it did
};
HrmcParams hrmc_params(uint64_t seed);

// One parameter of the scene, as run.yaml's scene: block lists it (docs/rigsim.md).
struct SceneFact {
    std::string key;
    std::variant<double, int64_t, bool, std::string, std::vector<double>> value;
};
using SceneFacts = std::vector<SceneFact>;  // in the order written

struct Scenario {
    std::string suite;
    uint64_t seed = 0;
    RigParams rig;
    World world;
    double dt_s = 1e-4;
    std::vector<Kinematics> traj;  // physics-rate states from t = 0 (index k at k * dt)
    double t_push_s = 0.0;         // TIGS: start of the push; HRMC: start of the motion
    double t_rest_s = 0.0;         // when the rig came to rest for good
    int draws = 1;                 // TIGS: parameter draws made until one met the envelope
    SceneFacts description;        // run.yaml's scene: block
};

// Simulates the whole motion; duration_s > 0 cuts it short.
Scenario make_tigs(uint64_t seed, double duration_s, const TigsEnvelope& envelope = {});
Scenario make_hrmc(uint64_t seed, double duration_s);

// Pose of the rig frame in the world at time t (interpolated between physics steps).
Pose rig_pose_at(const Scenario& sc, double t_s);

}  // namespace tumble::rigsim
