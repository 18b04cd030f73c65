// Scan-to-map ICP as in libpointmatcher (paper §4.3, docs/method.md "libpointmatcher" and the
// prototype's configuration): match the reading to the map (nearest neighbours within
// max_dist_m), weight the matches (variable trimmed distance, optionally times the quadratic
// time weight (t_i/T)^2 of paper §5.2), minimise point-to-plane, check convergence
// (Differential, Counter, Bound). docs/icp.md lists every parameter.
//
// The Data Stretcher hook (for host/stretch/, Stretch-ICP paper §4.3-4.4)
// -----------------------------------------------------------------------
// Classical ICP moves the reading rigidly: at iteration i the reading is placed in the map as
//     p_map = T_i p,   T_i = Lambda_i T_init,   Lambda_i = dT_i ... dT_1,
// where dT_k is the minimiser's correction of iteration k, applied on the left (map frame).
// Stretch-ICP replaces that placement by a re-deskew: the stretched intra-scan trajectory, whose
// end pose is T_i (paper's stretching factor: start fixed, end = Lambda_i applied to the
// predicted end pose T_init), places each point at its own time. register_scan() accepts a
// ReadingUpdate callback that does exactly this placement:
//
//     bool update(const IterationState& s, std::span<Eigen::Vector3d> points_map);
//
// - It is called once before the first matching (s.iteration = 0, s.correction = identity,
//   s.T_map_reading = T_init) and once after every minimiser step (s.iteration = i >= 1, with the
//   new estimate), including the last one, so points_map always matches the returned estimate.
// - It must fill points_map[j] (size = reading size, same order as Reading::points) with
//   reading point j expressed in the map frame. Reading::points are not read by ICP when a
//   callback is given (except t_s for the time weights), so they may be the raw, skewed points.
// - s.correction is Lambda_i (the composed corrections), s.T_map_reading is T_i; for the
//   stretcher T_init is the predicted end pose T̆_{t+s} in the map frame, T_i the stretched
//   end pose Lambda_i T̆_{t+s}. s.last_dT is the latest correction dT_i.
// - Returning false aborts the registration (reason kUpdateFailed), e.g. when the factor graph
//   does not converge; the result then holds the last estimate.
// Without a callback the rigid placement above is used (ICP-SLAM, the baseline).
// The convergence checks see dT_i and Lambda_i in both cases, as in the prototype.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "filters/point.hpp"
#include "icp/point_to_plane.hpp"
#include "icp/var_trimmed.hpp"
#include "map/voxel_map.hpp"

namespace tumble::icp {

struct MatcherParams {
    std::size_t knn = 1;      ///< matches per reading point (prototype: 8; see docs/icp.md)
    double max_dist_m = 1.0;  ///< matches farther than this are discarded (prototype: 1)
};

struct CheckerParams {
    double min_diff_rot_rad = 0.001;  ///< Differential: mean |angle(dT)| over smooth_length
    double min_diff_trans_m = 0.01;   ///< Differential: mean |t(dT)| over smooth_length
    std::size_t smooth_length = 2;
    std::size_t max_iterations = 40;  ///< Counter
    double max_rotation_rad = 1.1;    ///< Bound on |angle(Lambda)|
    double max_translation_m = 15.0;  ///< Bound on |t(Lambda)|
};

struct IcpParams {
    MatcherParams matcher;
    VarTrimmedParams trim;
    bool quadratic_time_weights = false;  ///< w_i *= (t_i/T)^2 (Stretch-ICP only, paper §5.2)
    CheckerParams checks;
    double min_eigen_ratio = 1e-3;  ///< rank test of the scaled normal equations (docs/icp.md)
    std::size_t min_matches = 12;   ///< fewer inlier matches than this stops (kTooFewMatches)
};

enum class StopReason : std::uint8_t {
    kConverged,      ///< Differential checker satisfied
    kMaxIterations,  ///< Counter reached; estimate returned but not converged
    kBoundExceeded,  ///< Bound checker: the correction grew implausibly large
    kTooFewMatches,  ///< fewer than min_matches inliers (or no finite match at all)
    kEmptyReading,
    kEmptyMap,
    kUpdateFailed,  ///< the ReadingUpdate callback returned false
};

const char* to_string(StopReason r);

struct IterationState {
    std::size_t iteration = 0;
    Eigen::Isometry3d T_map_reading = Eigen::Isometry3d::Identity();  ///< T_i
    Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();     ///< Lambda_i
    Eigen::Isometry3d last_dT = Eigen::Isometry3d::Identity();        ///< dT_i
};

using ReadingUpdate =
    std::function<bool(const IterationState& state, std::span<Eigen::Vector3d> points_map)>;

struct Reading {
    std::span<const filters::LidarPoint> points;  ///< sensor frame (rigid placement) + t_s
    double duration_s = 0.0;  ///< T of (t_i/T)^2; <= 0: the largest t_s of the reading
};

struct IcpResult {
    Eigen::Isometry3d T_map_reading = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();  ///< Lambda = T T_init^-1
    std::size_t iterations = 0;                                    ///< minimiser steps taken
    bool converged = false;
    StopReason reason = StopReason::kEmptyReading;
    double trim_ratio = 0.0;    ///< VarTrimmedDist's kept fraction, last iteration
    double inlier_ratio = 0.0;  ///< inlier matches / (reading points * knn), last iteration
    std::size_t inliers = 0;
    double rms_residual_m = 0.0;   ///< weighted RMS point-to-plane residual, last iteration
    int min_rank = 6;              ///< lowest rank of the normal equations over the iterations
    double min_eigen_ratio = 1.0;  ///< lowest smallest/largest eigenvalue ratio (scaled system)
    // Thread CPU time per stage over the whole registration [s] (the cost figures of
    // docs/rigmap.md): nearest-neighbour matching; outlier trimming, the normal equations and
    // their solve; placing the reading (rigid transform, or the ReadingUpdate callback: the
    // Data Stretcher's solve and re-deskew).
    double time_match_s = 0.0;
    double time_minimise_s = 0.0;
    double time_place_s = 0.0;
    bool rank_deficient() const { return min_rank < 6; }
};

class Icp {
  public:
    explicit Icp(const IcpParams& params = {});

    /// Registers `reading` to `map` from T_init (T_map_reading guess). `update` is the
    /// Data Stretcher hook (see the file comment); empty = rigid placement.
    IcpResult register_scan(const Reading& reading,
                            const map::VoxelMap& map,
                            const Eigen::Isometry3d& T_init,
                            const ReadingUpdate& update = {});

    /// The reading as placed at the returned estimate (map frame), for merging into the map.
    std::span<const Eigen::Vector3d> points_map() const { return points_map_; }

    const IcpParams& params() const { return params_; }

  private:
    struct Match {
        const map::MapPoint* q = nullptr;
        std::uint32_t reading_index = 0;
        double dist2_m2 = 0.0;
    };
    void match(const map::VoxelMap& map);
    void time_weights(const Reading& reading);

    IcpParams params_;
    std::vector<Eigen::Vector3d> points_map_;
    std::vector<Match> matches_;
    std::vector<double> dist2_;
    std::vector<double> trim_scratch_;
    std::vector<double> time_w_;
    std::vector<map::Neighbour> knn_;
};

}  // namespace tumble::icp
