#include "icp/icp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "icp/cpu_time.hpp"

namespace tumble::icp {

const char* to_string(StopReason r) {
    switch (r) {
        case StopReason::kConverged: return "converged";
        case StopReason::kMaxIterations: return "max_iterations";
        case StopReason::kBoundExceeded: return "bound_exceeded";
        case StopReason::kTooFewMatches: return "too_few_matches";
        case StopReason::kEmptyReading: return "empty_reading";
        case StopReason::kEmptyMap: return "empty_map";
        case StopReason::kUpdateFailed: return "update_failed";
    }
    return "unknown";
}

namespace {

double angle_of(const Eigen::Isometry3d& T) { return Eigen::AngleAxisd(T.linear()).angle(); }

// libpointmatcher's Differential checker: stop when the mean rotation and translation of the
// last smooth_length corrections are both below their thresholds.
class DifferentialChecker {
  public:
    explicit DifferentialChecker(const CheckerParams& p) : p_(p) {}
    bool converged(const Eigen::Isometry3d& dT) {
        rot_.push_back(angle_of(dT));
        trans_.push_back(dT.translation().norm());
        const std::size_t n = std::max<std::size_t>(p_.smooth_length, 1);
        if (rot_.size() < n) return false;
        double r = 0.0;
        double t = 0.0;
        for (std::size_t i = rot_.size() - n; i < rot_.size(); ++i) {
            r += rot_[i];
            t += trans_[i];
        }
        const double nd = static_cast<double>(n);
        return r / nd < p_.min_diff_rot_rad && t / nd < p_.min_diff_trans_m;
    }

  private:
    const CheckerParams& p_;
    std::vector<double> rot_;
    std::vector<double> trans_;
};

}  // namespace

Icp::Icp(const IcpParams& params) : params_(params) {
    knn_.resize(std::max<std::size_t>(params_.matcher.knn, 1));
}

void Icp::match(const map::VoxelMap& map) {
    matches_.clear();
    dist2_.clear();
    const double max_dist = params_.matcher.max_dist_m;
    const auto add = [this](const map::Neighbour& nb, std::size_t j) {
        if (!nb.point->has_normal()) return;  // no plane to project on
        matches_.push_back(Match{nb.point, static_cast<std::uint32_t>(j), nb.dist2_m2});
        dist2_.push_back(nb.dist2_m2);
    };
    for (std::size_t j = 0; j < points_map_.size(); ++j) {
        if (knn_.size() == 1) {
            map::Neighbour nb;
            if (map.nearest(points_map_[j], max_dist, nb)) add(nb, j);
            continue;
        }
        const std::size_t n = map.knn(points_map_[j], max_dist, knn_);
        for (std::size_t m = 0; m < n; ++m) add(knn_[m], j);
    }
}

void Icp::time_weights(const Reading& reading) {
    time_w_.assign(reading.points.size(), 1.0);
    if (!params_.quadratic_time_weights) return;
    double T = reading.duration_s;
    if (!(T > 0.0)) {
        T = 0.0;
        for (const auto& pt : reading.points) T = std::max(T, pt.t_s);
    }
    if (!(T > 0.0)) return;  // all points at t = 0: no time information, equal weights
    for (std::size_t j = 0; j < reading.points.size(); ++j) {
        const double f = std::clamp(reading.points[j].t_s / T, 0.0, 1.0);
        time_w_[j] = f * f;  // paper §5.2: w_i = (t_i / T)^2
    }
}

IcpResult Icp::register_scan(const Reading& reading,
                             const map::VoxelMap& map,
                             const Eigen::Isometry3d& T_init,
                             const ReadingUpdate& update) {
    IcpResult res;
    res.T_map_reading = T_init;
    const std::size_t n = reading.points.size();
    points_map_.resize(n);
    if (n == 0) return res;
    if (map.size() == 0) {
        res.reason = StopReason::kEmptyMap;
        return res;
    }
    time_weights(reading);

    IterationState state;
    state.T_map_reading = T_init;
    const auto place = [&]() -> bool {
        const double t0 = thread_cpu_s();
        bool ok = true;
        if (update) {
            ok = update(state, points_map_);
        } else {
            for (std::size_t j = 0; j < n; ++j)
                points_map_[j] = state.T_map_reading * reading.points[j].p_m;
        }
        res.time_place_s += thread_cpu_s() - t0;
        return ok;
    };
    if (!place()) {
        res.reason = StopReason::kUpdateFailed;
        return res;
    }

    DifferentialChecker differential(params_.checks);
    PlaneSystem sys;
    TrimResult trim;
    // Trimming, the normal equations and their solve; false (with res.reason) stops the ICP.
    const auto minimise = [&](PlaneStep& step) -> bool {
        if (!var_trimmed_threshold(dist2_, params_.trim, trim_scratch_, trim)) {
            res.reason = StopReason::kTooFewMatches;
            return false;
        }
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (const auto& q : points_map_) centroid += q;
        sys.clear(centroid / static_cast<double>(n));
        std::size_t inliers = 0;
        for (const Match& m : matches_) {
            if (!(m.dist2_m2 <= trim.threshold_dist2_m2)) continue;
            ++inliers;
            const double w = time_w_[m.reading_index];
            if (w > 0.0) sys.add(points_map_[m.reading_index], m.q->p_m, m.q->normal, w);
        }
        res.trim_ratio = trim.ratio;
        res.inliers = inliers;
        res.inlier_ratio = static_cast<double>(inliers) / static_cast<double>(n * knn_.size());
        res.rms_residual_m =
            sys.weight_sum > 0.0 ? std::sqrt(sys.weighted_r2_m2 / sys.weight_sum) : 0.0;
        if (inliers < params_.min_matches) {
            res.reason = StopReason::kTooFewMatches;
            return false;
        }
        step = solve_point_to_plane(sys, params_.min_eigen_ratio);
        res.min_rank = std::min(res.min_rank, step.rank);
        res.min_eigen_ratio = std::min(res.min_eigen_ratio, step.min_eigen_ratio);
        if (!step.ok) {
            res.reason = StopReason::kTooFewMatches;
            return false;
        }
        return true;
    };
    for (std::size_t it = 1; it <= params_.checks.max_iterations; ++it) {
        const double t_match = thread_cpu_s();
        match(map);
        const double t_min = thread_cpu_s();
        res.time_match_s += t_min - t_match;
        PlaneStep step;
        const bool ok = minimise(step);
        res.time_minimise_s += thread_cpu_s() - t_min;
        if (!ok) return res;
        state.iteration = it;
        state.last_dT = step.dT;
        state.correction = step.dT * state.correction;
        state.T_map_reading = step.dT * state.T_map_reading;
        res.iterations = it;
        res.T_map_reading = state.T_map_reading;
        res.correction = state.correction;
        if (!place()) {
            res.reason = StopReason::kUpdateFailed;
            return res;
        }
        if (angle_of(state.correction) > params_.checks.max_rotation_rad ||
            state.correction.translation().norm() > params_.checks.max_translation_m) {
            res.reason = StopReason::kBoundExceeded;
            return res;
        }
        if (differential.converged(step.dT)) {
            res.converged = true;
            res.reason = StopReason::kConverged;
            return res;
        }
    }
    res.reason = StopReason::kMaxIterations;
    return res;
}

}  // namespace tumble::icp
