// Regressions: Stretch-ICP against the ICP baseline on rigsim runs through the real rigsim and
// rigmap binaries (skipped when they are not built): a short hard run (tigs seed 3, 4 s), where
// Stretch-ICP used to diverge (0.9-17 m start-to-end), and a whole tumble from rest to rest
// (tigs seed 4), where the open-loop velocity once made it drift metres at rest.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Pose {
    double t = 0.0;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

std::vector<Pose> read_tum(const fs::path& path) {
    std::vector<Pose> out;
    std::ifstream f(path);
    std::string line;
    while (std::getline(f, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream s(line);
        Pose x;
        double qx = 0, qy = 0, qz = 0, qw = 1;
        s >> x.t >> x.p.x() >> x.p.y() >> x.p.z() >> qx >> qy >> qz >> qw;
        x.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
        out.push_back(x);
    }
    return out;
}

Pose truth_at(const std::vector<Pose>& tr, double t) {
    std::size_t i = 0;
    while (i + 2 < tr.size() && tr[i + 1].t <= t) ++i;
    const double u = std::clamp((t - tr[i].t) / (tr[i + 1].t - tr[i].t), 0.0, 1.0);
    return {t, (1.0 - u) * tr[i].p + u * tr[i + 1].p, tr[i].q.slerp(u, tr[i + 1].q)};
}

struct Error {
    double trans_m = 0.0, rot_rad = 0.0;
};

// docs/slam-evaluation.md: E = (T_true(t0)^-1 T_true(t1))^-1 (T_est(t0)^-1 T_est(t1)).
Error start_to_end(const std::vector<Pose>& est, const std::vector<Pose>& truth) {
    const Pose& a = est.front();
    const Pose& b = est.back();
    const Pose ta = truth_at(truth, a.t), tb = truth_at(truth, b.t);
    const Eigen::Vector3d dp_e = a.q.conjugate() * (b.p - a.p);
    const Eigen::Vector3d dp_t = ta.q.conjugate() * (tb.p - ta.p);
    const Eigen::Quaterniond dq_e = a.q.conjugate() * b.q, dq_t = ta.q.conjugate() * tb.q;
    return {(dp_e - dp_t).norm(), Eigen::AngleAxisd(dq_t.conjugate() * dq_e).angle()};
}

int run(const std::string& cmd) { return std::system((cmd + " > /dev/null 2>&1").c_str()); }

TEST(StretchRigsim, StretchIsNoWorseThanIcpAndContinuousOnAHardRun) {
    const std::string bin = TUMBLE_BINARY_DIR;
    const std::string rigsim = bin + "/tools/rigsim/rigsim", rigmap = bin + "/host/app/rigmap";
    if (!fs::exists(rigsim) || !fs::exists(rigmap)) GTEST_SKIP() << "rigsim or rigmap not built";
    const fs::path dir =
        fs::temp_directory_path() / ("stretch_rigsim_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    // The exact calibration: these regressions judge the registration, not the calibration
    // (with the measured one, docs/slam-evaluation.md "Calibration as measured").
    ASSERT_EQ(run(rigsim + " tigs --seed 3 --duration 4 --lcm --calibration exact --out " +
                  (dir / "run").string()),
              0);
    const std::vector<Pose> truth = read_tum(dir / "run" / "truth.tum");
    ASSERT_GT(truth.size(), 1000u);
    Error err[2];
    const char* methods[2] = {"icp", "stretch"};
    for (int m = 0; m < 2; ++m) {
        const fs::path out = dir / methods[m];
        ASSERT_EQ(run(rigmap + " " + (dir / "run" / "run.lcm").string() + " --quiet --out " +
                      out.string() + " --registration " + methods[m]),
                  0);
        const std::vector<Pose> est = read_tum(out / "trajectory.tum");
        ASSERT_GT(est.size(), 100u);
        err[m] = start_to_end(est, truth);
        std::printf("%-8s start-to-end %.3f m %.2f deg\n",
                    methods[m],
                    err[m].trans_m,
                    err[m].rot_rad * 180.0 / M_PI);
        if (m == 1) {
            // Continuity: each scan's first state repeats the previous last state's time and
            // pose (trajectory.tum is written with 9 decimals: 1e-6 m, 1e-6 in quaternion).
            for (std::size_t i = 1; i < est.size(); ++i) {
                if (std::abs(est[i].t - est[i - 1].t) > 1e-9) continue;
                EXPECT_LT((est[i].p - est[i - 1].p).norm(), 1e-6) << "jump at " << est[i].t;
                EXPECT_LT(est[i].q.angularDistance(est[i - 1].q), 1e-5) << "jump at " << est[i].t;
            }
        }
    }
    // Margin: measured 0.137 m / 0.19 deg (stretch) against 0.062 m / 0.17 deg (icp) on this
    // run, both of ~7 m travelled; before the fix stretch made 0.9 m. 0.1 m and 1 degree leave
    // room for rigsim's retuning and the map's nondeterminism across builds, and would still
    // catch a divergence.
    EXPECT_LT(err[1].trans_m, err[0].trans_m + 0.1);
    EXPECT_LT(err[1].rot_rad, err[0].rot_rad + 1.0 * M_PI / 180.0);
    fs::remove_all(dir);
}

// Speeds over the two state-to-state intervals that meet at each scan's first state, against
// the truth over the same intervals (docs/slam-evaluation.md "boundary"): the larger error.
std::vector<double> boundary_linear_errors(const std::vector<Pose>& est,
                                           const std::vector<Pose>& truth) {
    std::vector<double> out;
    for (std::size_t i = 2; i + 1 < est.size(); ++i) {
        // i: a scan's first state, i - 1 the previous scan's last at the same time; as the
        // evaluation does, the interval before the boundary ends at the new scan's start pose.
        if (std::abs(est[i].t - est[i - 1].t) > 1e-9) continue;
        const Pose& a = est[i - 2];
        const Pose& b = est[i];
        const Pose& c = est[i + 1];
        if (b.t - a.t <= 0.0 || c.t - b.t <= 0.0) continue;
        const auto speed = [](const Pose& x, const Pose& y) {
            return (y.p - x.p).norm() / (y.t - x.t);
        };
        const double e1 = std::abs(speed(a, b) - speed(truth_at(truth, a.t), truth_at(truth, b.t)));
        const double e2 = std::abs(speed(b, c) - speed(truth_at(truth, b.t), truth_at(truth, c.t)));
        out.push_back(std::max(e1, e2));
    }
    return out;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

TEST(StretchRigsim, WholeTumbleEndsNearTheTruthWithSmoothBoundaries) {
    const std::string bin = TUMBLE_BINARY_DIR;
    const std::string rigsim = bin + "/tools/rigsim/rigsim", rigmap = bin + "/host/app/rigmap";
    if (!fs::exists(rigsim) || !fs::exists(rigmap)) GTEST_SKIP() << "rigsim or rigmap not built";
    const fs::path dir =
        fs::temp_directory_path() / ("stretch_whole_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    ASSERT_EQ(
        run(rigsim + " tigs --seed 4 --lcm --calibration exact --out " + (dir / "run").string()),
        0);
    const std::vector<Pose> truth = read_tum(dir / "run" / "truth.tum");
    ASSERT_GT(truth.size(), 9000u);  // >= 10 s at 1 kHz: the whole run, rest to rest
    const char* methods[2] = {"icp", "stretch"};
    Error err[2];
    double boundary[2] = {0.0, 0.0};
    for (int m = 0; m < 2; ++m) {
        const fs::path out = dir / methods[m];
        ASSERT_EQ(
            run(rigmap + " " + (dir / "run" / "run.lcm").string() + " --quiet --saave on --out " +
                out.string() + " --registration " + methods[m]),
            0);
        const std::vector<Pose> est = read_tum(out / "trajectory.tum");
        ASSERT_GT(est.size(), 900u);
        err[m] = start_to_end(est, truth);
        boundary[m] = median(boundary_linear_errors(est, truth));
        std::printf(
            "saave-%-8s start-to-end %.3f m %.2f deg, boundary linear speed error %.3f m/s\n",
            methods[m],
            err[m].trans_m,
            err[m].rot_rad * 180.0 / M_PI,
            boundary[m]);
    }
    // Measured on this run: saave-stretch 0.017 m 0.04 deg, boundary 0.041 m/s; saave-icp
    // 0.015 m 0.04 deg, 0.544 m/s. Before the velocity feedback, whole runs drifted 4.4-7 m at
    // rest. The bounds leave room for rigsim's retuning and still catch a drift or a lost
    // continuity: 0.15 m and 1 degree over ~10 m travelled, and a boundary error a third of
    // the baseline's at most.
    EXPECT_LT(err[1].trans_m, 0.15);
    EXPECT_LT(err[1].rot_rad, 1.0 * M_PI / 180.0);
    EXPECT_LT(err[1].trans_m, err[0].trans_m + 0.1);
    EXPECT_LT(boundary[1], 0.2);
    EXPECT_LT(boundary[1], boundary[0] / 3.0);
    fs::remove_all(dir);
}

}  // namespace
