// rigeval_saave --lever-arm-study: SAAVE with its lever arm fixed or estimated from the data
// (docs/saave-evaluation.md "Lever arm from the data"), with the calibration's COM as logged,
// moved by ±1.5 cm along each rig axis, and drawn off with σ = 1 and 2 cm; the rate error
// against the simulator's truth, the coverage and NEES of the smoother's 3σ band, and the
// estimated lever arm against the truth of run.yaml.
#include "saave_lever_study.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "config/writer.hpp"
#include "saave/pipeline.hpp"

namespace tumble::rigeval {

namespace {

// The true lever arm COM → MTi-30 in the MTi-30 frame, from run.yaml's rig and extrinsics.
Eigen::Vector3d true_lever_arm(const std::string& dir) {
    const YAML::Node y = YAML::LoadFile(dir + "/run.yaml");
    const auto v3 = [](const YAML::Node& n) {
        return Eigen::Vector3d(n[0].as<double>(), n[1].as<double>(), n[2].as<double>());
    };
    const Eigen::Vector3d com = v3(y["rig"]["com_rig_m"]);
    const Eigen::Vector3d p = v3(y["extrinsics"]["mti30"]["p_m"]);
    const YAML::Node q = y["extrinsics"]["mti30"]["q_wxyz"];
    const Eigen::Quaterniond R(
        q[0].as<double>(), q[1].as<double>(), q[2].as<double>(), q[3].as<double>());
    return R.normalized().conjugate() * (p - com);
}

// The run's dominant rotation axis in the MTi-30 frame: the principal eigenvector of
// Σ ω ωᵀ |ω|² over the true rates (a block's information on t grows as |ω|⁴).
Eigen::Vector3d dominant_axis(const Series& truth) {
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& w : truth.value) S += w * w.transpose() * w.squaredNorm();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);
    return eig.eigenvectors().col(2);
}

struct Config {
    std::string name;
    std::string mode;  // "paper", "fixed", "auto", "pooled"
    int shift_axis = -1;
    double shift_m = 0.0;
    double draw_sigma_m = 0.0;  // > 0: the COM drawn off with this σ per axis
};

constexpr std::initializer_list<const char*> kModes = {
    "paper", "fixed", "auto", "auto+b", "pooled", "pooled+b"};

std::vector<Config> configs() {
    std::vector<Config> c;
    for (const char* m : kModes) c.push_back({std::string(m), m});
    for (int axis = 0; axis < 3; ++axis)
        for (const double d : {-0.015, 0.015})
            for (const char* m : kModes) {
                char b[64];
                std::snprintf(b, sizeof b, "%s COM %c%+.1f cm", m, "xyz"[axis], 100.0 * d);
                c.push_back({b, m, axis, d});
            }
    for (const double s : {0.01, 0.02})
        for (const char* m : kModes) {
            char b[64];
            std::snprintf(b, sizeof b, "%s COM drawn sigma %.0f cm", m, 100.0 * s);
            c.push_back({b, m, -1, 0.0, s});
        }
    return c;
}

// `pooled`: the lever arm and its σ that the other runs' data gave (a rig's earlier logs).
struct PooledPrior {
    Eigen::Vector3d t_m;
    double sigma_m;
};

std::string config_text(const Config& c, const Eigen::Vector3d& com, const PooledPrior* pooled) {
    config::Writer w;
    if (c.shift_axis >= 0 || c.draw_sigma_m > 0.0) w.set("rig.com_rig_m", com.data(), 3);
    if (c.mode == "paper") {
        w.set("saave.lever_arm", std::string("fixed"));
        w.set("saave.per_sample_variance", false);
    } else {
        w.set("saave.lever_arm", c.mode == "fixed" ? std::string("fixed") : std::string("auto"));
    }
    // The COM is stated off: say so, as a user who knows the COM to σ would.
    if (c.draw_sigma_m > 0.0) w.set("saave.lever_arm_sigma_m", c.draw_sigma_m);
    if (c.shift_axis >= 0) w.set("saave.lever_arm_sigma_m", std::abs(c.shift_m));
    // Option (b) only where the set-up's name says so (the tool's default has it on).
    w.set("saave.flight_gate",
          c.mode.size() > 2 && c.mode.compare(c.mode.size() - 2, 2, "+b") == 0);
    if (pooled != nullptr) {
        w.set("saave.lever_arm_imu_m", pooled->t_m.data(), 3);
        w.set("saave.lever_arm_sigma_m", pooled->sigma_m);
    }
    return w.str();
}

struct Pool {
    std::vector<double> without, with;
    std::size_t axes = 0, covered = 0;
    double nees_sum = 0.0;
    std::size_t axes_clear = 0, covered_clear = 0;  // away from impacts (diagnostic)
    double nees_clear_sum = 0.0;
    std::vector<double> sigma;
    // Lever arm (auto only): per run.
    std::vector<double> perp_err_mm;
    std::size_t components = 0, components_within_3sigma = 0;
};

}  // namespace

int lever_arm_study(const std::vector<EvalRun>& runs, bool json) {
    const std::vector<Config> cs = configs();
    std::vector<Pool> pools(cs.size());
    std::vector<std::vector<saave::LeverArmSample>> samples;
    for (const EvalRun& run : runs) {
        const rigsaave::Setup s0 = rigsaave::make_setup(
            run.log.calibration ? &*run.log.calibration : nullptr, "", "(study)");
        samples.push_back(rigsaave::lever_arm_samples(run.log.mti30, s0.params));
    }
    for (std::size_t ri = 0; ri < runs.size(); ++ri) {
        const EvalRun& run = runs[ri];
        if (run.truth.size() == 0) throw std::runtime_error(run.name + ": no truth_omega.csv");
        const Eigen::Vector3d t_true = true_lever_arm(run.dir);
        const Eigen::Vector3d e_dom = dominant_axis(run.truth);
        // One COM draw per run and σ, the same for every mode (fixed seed: the run's index).
        std::mt19937 rng(static_cast<unsigned>(1000 + ri));
        std::normal_distribution<double> unit(0.0, 1.0);
        const Eigen::Vector3d draw(unit(rng), unit(rng), unit(rng));
        for (std::size_t ci = 0; ci < cs.size(); ++ci) {
            const Config& c = cs[ci];
            Eigen::Vector3d com = run.com_rig_m;
            if (c.shift_axis >= 0) com[c.shift_axis] += c.shift_m;
            if (c.draw_sigma_m > 0.0) com += c.draw_sigma_m * draw;
            const rig::calibration_t* cal = run.log.calibration ? &*run.log.calibration : nullptr;
            rigsaave::Setup setup =
                rigsaave::make_setup(cal, config_text(c, com, nullptr), "(study)");
            if (c.mode.rfind("pooled", 0) == 0) {
                // One filter through every other run's log, from this run's prior: what the
                // rig's earlier logs say of its lever arm.
                const auto& t0 = setup.params.imu.lever_arm_imu_m;
                saave::LeverArmFilter f(saave::lever_arm_filter_params(setup.params),
                                        Eigen::Vector3d(t0[0], t0[1], t0[2]));
                for (std::size_t rj = 0; rj < runs.size(); ++rj) {
                    if (rj == ri) continue;
                    for (const saave::LeverArmSample& ls : samples[rj]) f.push(ls);
                    f.flush();
                }
                const saave::LeverArmState st = f.state();
                const PooledPrior pp{st.lever_arm_m,
                                     std::sqrt(st.lever_arm_cov_m2.diagonal().maxCoeff())};
                setup = rigsaave::make_setup(cal, config_text(c, com, &pp), "(study)");
            }
            const rigsaave::SmoothResult sm = rigsaave::smooth_stream(run.log.mti30, setup.params);
            Pool& p = pools[ci];
            for (const rigsaave::SmoothedSample& s : sm.samples) {
                if (!(s.saturated[0] || s.saturated[1] || s.saturated[2])) continue;
                const auto tr = interpolate(run.truth, s.t_ns, 5'000'000);
                if (!tr) continue;
                const Eigen::Vector3d gyro(s.gyro_radps[0], s.gyro_radps[1], s.gyro_radps[2]);
                const Eigen::Vector3d est(s.omega_radps[0], s.omega_radps[1], s.omega_radps[2]);
                p.without.push_back(speed_error(gyro, *tr));
                p.with.push_back(speed_error(est, *tr));
                for (int i = 0; i < 3; ++i) {
                    if (!s.saturated[static_cast<std::size_t>(i)]) continue;
                    const double var = s.cov_rad2ps2[static_cast<std::size_t>(4 * i)];
                    const double err = est[i] - (*tr)[i];
                    ++p.axes;
                    if (std::abs(err) <= 3.0 * std::sqrt(var)) ++p.covered;
                    p.nees_sum += err * err / var;
                    if (!near_any(run.impact_t_ns, s.t_ns, kImpactWindow_ns)) {
                        ++p.axes_clear;
                        if (std::abs(err) <= 3.0 * std::sqrt(var)) ++p.covered_clear;
                        p.nees_clear_sum += err * err / var;
                    }
                    p.sigma.push_back(std::sqrt(var));
                }
            }
            if (c.mode.rfind("pooled", 0) == 0 ||
                (c.mode.rfind("auto", 0) == 0 && sm.lever_arm.counters.blocks_fused > 0)) {
                const Eigen::Vector3d d = sm.lever_arm.estimate.lever_arm_m - t_true;
                p.perp_err_mm.push_back(1e3 * (d - d.dot(e_dom) * e_dom).norm());
                for (int i = 0; i < 3; ++i) {
                    ++p.components;
                    if (std::abs(d[i]) <=
                        3.0 * std::sqrt(sm.lever_arm.estimate.lever_arm_cov_m2(i, i)))
                        ++p.components_within_3sigma;
                }
            }
        }
        std::fprintf(stderr,
                     "rigeval_saave: lever-arm study %zu/%zu %s\n",
                     ri + 1,
                     runs.size(),
                     run.name.c_str());
    }

    Json out = Json::array();
    if (!json)
        std::printf("%-34s %6s %8s %8s %7s %8s %6s %8s %9s %9s\n",
                    "set-up",
                    "sat",
                    "without",
                    "with",
                    "red.%",
                    "cover3s",
                    "NEES",
                    "med.sig",
                    "t_perp_mm",
                    "t_in_3s");
    for (std::size_t ci = 0; ci < cs.size(); ++ci) {
        Pool& p = pools[ci];
        const double mw = median(p.without), mm = median(p.with);
        const double red = reduction_pct(mw, mm);
        const double cover =
            p.axes ? static_cast<double>(p.covered) / static_cast<double>(p.axes) : std::nan("");
        const double nees = p.axes ? p.nees_sum / static_cast<double>(p.axes) : std::nan("");
        const double msig = median(p.sigma);
        const double perp = p.perp_err_mm.empty() ? std::nan("") : median(p.perp_err_mm);
        const double perp_max = p.perp_err_mm.empty()
                                    ? std::nan("")
                                    : *std::max_element(p.perp_err_mm.begin(), p.perp_err_mm.end());
        const double in3 = p.components ? static_cast<double>(p.components_within_3sigma) /
                                              static_cast<double>(p.components)
                                        : std::nan("");
        if (json) {
            Json j;
            j["set_up"] = cs[ci].name;
            j["saturated_samples"] = static_cast<std::uint64_t>(p.with.size());
            j["median_error_without_radps"] = mw;
            j["median_error_with_radps"] = mm;
            j["reduction_pct"] = red;
            j["coverage_3sigma"] = cover;
            j["nees"] = nees;
            j["coverage_3sigma_away_from_impacts"] =
                p.axes_clear
                    ? static_cast<double>(p.covered_clear) / static_cast<double>(p.axes_clear)
                    : std::nan("");
            j["nees_away_from_impacts"] =
                p.axes_clear ? p.nees_clear_sum / static_cast<double>(p.axes_clear) : std::nan("");
            j["saturated_axes_away_from_impacts"] = static_cast<std::uint64_t>(p.axes_clear);
            j["median_sigma_radps"] = msig;
            j["lever_arm_perp_error_median_mm"] = perp;
            j["lever_arm_perp_error_max_mm"] = perp_max;
            j["lever_arm_components_within_3sigma"] = in3;
            j["runs_with_lever_arm_estimate"] = static_cast<std::uint64_t>(p.perp_err_mm.size());
            out.push_back(j);
        } else {
            std::printf("%-34s %6zu %8.3f %8.3f %7.1f %8.3f %6.2f %8.3f %4.1f/%4.1f %9.2f\n",
                        cs[ci].name.c_str(),
                        p.with.size(),
                        mw,
                        mm,
                        red,
                        cover,
                        nees,
                        msig,
                        perp,
                        perp_max,
                        in3);
        }
    }
    if (json) std::printf("%s\n", out.dump(2).c_str());
    return 0;
}

}  // namespace tumble::rigeval
