// rigsaave run as a user runs it, on LCM logs made here from a closed-form tumbling motion:
// the CSV and LCM outputs, the accuracy through a synthetic saturation, the config override
// and the one-line errors with their exit codes (0 ok, 2 usage, config or unreadable input).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../support/mti30_frame.hpp"
#include "lcm/channels.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/rig.hpp"
#include "rig/rig_lcm.hpp"
#include "rig/saave_state_t.hpp"

namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

const std::string kRigsaave = TUMBLE_BINARY_DIR "/tools/rigsaave/rigsaave";

// ---- the closed-form motion -------------------------------------------------------------
// At rest for 1 s (specific force +g), then a free-fall tumble about the fixed axis e (IMU
// frame) with speed s(u) = S·sin²(πu/T), u ∈ [0, T], then at rest again. With ω ∥ ω̇ ∥ e
// the specific force is exactly ω̇×t + ω×(ω×t) (paper Eq. 3), so Eq. 5 holds and every
// deviation of SAAVE from the truth is noise or smoothing.
constexpr double kRate_hz = 100.0;
constexpr double kRest_s = 1.0;
constexpr double kTumble_s = 1.5;
constexpr double kPeak_radps = 14.0;
constexpr double kSat_radps = 10.5;
constexpr int64_t kT0_ns = 1'000'000'000'000;  // the log's clock: 1000 s of uptime
const Vector3d kAxis = Vector3d(1.0, 0.25, 0.15).normalized();

struct Truth {
    double t_s;
    Vector3d omega, omega_dot;
};

Truth truth_at(double t_s) {
    const double u = t_s - kRest_s;
    if (u <= 0.0 || u >= kTumble_s) return {t_s, Vector3d::Zero(), Vector3d::Zero()};
    const double w = M_PI / kTumble_s;
    const double s = kPeak_radps * std::sin(w * u) * std::sin(w * u);
    const double ds = kPeak_radps * w * std::sin(2.0 * w * u);
    return {t_s, s * kAxis, ds * kAxis};
}

int64_t ns_at(int k) { return kT0_ns + static_cast<int64_t>(k) * 10'000'000; }

struct LogSpec {
    bool calibration = true;
    bool mti30 = true;
    double duration_s = 3.5;
    int spike_at = -1;   ///< this MTi-30 sample's t_ns 40 681 s ahead (a damaged byte)
    int damage_at = -1;  ///< this MTi-30 sample's gyro x changed after its frame was kept
};
LogSpec without_calibration() {
    LogSpec s;
    s.calibration = false;
    return s;
}
LogSpec without_mti30() {
    LogSpec s;
    s.mti30 = false;
    return s;
}

template <class T>
void put(lcm::LogFile& log, const std::string& channel, int64_t ns, const T& msg) {
    std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent e;
    e.eventnum = 0;
    e.timestamp = ns / 1000;
    e.channel = channel;
    e.datalen = static_cast<int32_t>(buf.size());
    e.data = buf.data();
    ASSERT_EQ(log.writeEvent(&e), 0);
}

// Writes the log; returns the number of MTi-30 samples.
int write_log(const std::string& path, const LogSpec& spec = {}) {
    fs::remove(path);
    lcm::LogFile log(path, "w");
    const tumble::rigspec::Rig rig = tumble::rigspec::default_rig();
    if (spec.calibration)
        put(log, tumble::channels::kCalibration, kT0_ns, tumble::rigspec::to_message(rig, kT0_ns));
    const Vector3d t = *rig.lever_arm_imu_m("mti30");
    std::mt19937_64 rng(42);
    std::normal_distribution<double> gyro_noise(0.0, 5.2e-3), accel_noise(0.0, 5.9e-3);
    const int n = static_cast<int>(spec.duration_s * kRate_hz);
    for (int k = 0; k < n; ++k) {
        const int64_t t_ns = ns_at(k);
        const Truth tr = truth_at(static_cast<double>(k) / kRate_hz);
        const bool moving = tr.omega.norm() > 0.0;
        const Vector3d f = moving
                               ? Vector3d(tr.omega_dot.cross(t) + tr.omega.cross(tr.omega.cross(t)))
                               : Vector3d(0.0, 0.0, 9.80665);
        if (k % 25 == 0) {  // something else in the log: a lidar packet
            rig::lidar_packet_t p{};
            p.recv_ns = t_ns + 500'000;
            p.t_ns = t_ns;
            p.len = 8;
            p.data = {1, 2, 3, 4, 5, 6, 7, uint8_t(k)};
            put(log, tumble::channels::kRs16Msop, p.recv_ns, p);
        }
        rig::imu_sample_t m{};
        m.device = rig::imu_sample_t::DEVICE_MTI30;
        m.t_ns = t_ns;
        m.recv_ns = t_ns + 1'200'000;
        m.seq = k;
        m.packet_counter = (k + 100) & 0xFFFF;
        m.device_time_ns = static_cast<int64_t>(k) * 10'000'000;
        if (k == spec.spike_at) m.t_ns += 40'681'000'000'000LL;
        for (int a = 0; a < 3; ++a) {
            const double g = tr.omega[a] + gyro_noise(rng);
            m.gyro_radps[a] = std::clamp(g, -kSat_radps, kSat_radps);
            m.gyro_clip[a] = std::abs(g) >= kSat_radps;
            m.accel_mps2[a] = f[a] + accel_noise(rng);
        }
        tumble::testing::put_mti30_frame(m);
        if (k == spec.damage_at) m.gyro_radps[0] += 0.5;
        if (spec.mti30) put(log, tumble::channels::kImuMti30, m.recv_ns, m);
        rig::imu_sample_t v = m;  // the VN-100 sees the same motion, unclipped
        v.device = rig::imu_sample_t::DEVICE_VN100;
        for (int a = 0; a < 3; ++a) {
            v.gyro_radps[a] = tr.omega[a];
            v.gyro_clip[a] = 0;
        }
        v.recv_ns = t_ns + 1'500'000;
        put(log, tumble::channels::kImuVn100, v.recv_ns, v);
    }
    return spec.mti30 ? n : 0;
}

// ---- running the tool --------------------------------------------------------------------
struct ToolRun {
    int rc = -1;
    std::string err;
};

std::string read_text(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

ToolRun run(const std::string& args, const std::string& dir) {
    const std::string err_path = dir + "/stderr.txt";
    const std::string cmd = kRigsaave + " " + args + " > /dev/null 2> " + err_path;
    const int st = std::system(cmd.c_str());
    ToolRun r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.err = read_text(err_path);
    return r;
}

size_t lines(const std::string& s) {
    return static_cast<size_t>(std::count(s.begin(), s.end(), '\n'));
}

class RigsaaveTool : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = (fs::path(::testing::TempDir()) /
                ("rigsaave_" +
                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name())))
                   .string();
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        log_ = dir_ + "/run.lcm";
    }
    std::string dir_, log_;
};

struct CsvRow {
    int64_t t_ns;
    int32_t counter;
    Vector3d w, var;
    bool sat_x;
};

std::vector<CsvRow> read_csv(const std::string& path, std::string* header = nullptr) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    if (header) *header = line;
    std::vector<CsvRow> rows;
    while (std::getline(f, line)) {
        std::vector<double> v;
        std::stringstream ss(line);
        std::string cell;
        while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
        if (v.size() != 18) ADD_FAILURE() << "row with " << v.size() << " cells: " << line;
        if (v.size() != 18) continue;
        CsvRow r{};
        r.t_ns = std::stoll(line.substr(0, line.find(',')));
        r.counter = static_cast<int32_t>(v[2]);
        r.w = Vector3d(v[3], v[4], v[5]);
        r.var = Vector3d(v[6], v[10], v[14]);
        r.sat_x = v[15] != 0.0;
        rows.push_back(r);
    }
    return rows;
}

// Max and median |ω_x error| of the smoothed rate and of the clipped gyro over the samples the
// tool marks saturated on x.
struct SatErrors {
    size_t n = 0;
    double max_saave = 0.0, max_clipped = 0.0, median_saave = 0.0, median_clipped = 0.0;
    double max_sigma = 0.0;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

SatErrors saturated_errors(const std::vector<CsvRow>& rows) {
    SatErrors e;
    std::vector<double> es, ec;
    for (const CsvRow& r : rows) {
        if (!r.sat_x) continue;
        const double t_s = static_cast<double>(r.t_ns - kT0_ns) * 1e-9;
        const double truth = truth_at(t_s).omega.x();
        es.push_back(std::abs(r.w.x() - truth));
        ec.push_back(std::abs(std::min(truth, kSat_radps) - truth));  // the clipped reading
        e.max_sigma = std::max(e.max_sigma, std::sqrt(r.var.x()));
    }
    e.n = es.size();
    if (e.n == 0) return e;
    e.max_saave = *std::max_element(es.begin(), es.end());
    e.max_clipped = *std::max_element(ec.begin(), ec.end());
    e.median_saave = median(es);
    e.median_clipped = median(ec);
    return e;
}

// ---- tests --------------------------------------------------------------------------------

TEST_F(RigsaaveTool, CsvHasTheHeaderAndOneRowPerMti30Sample) {
    const int n = write_log(log_);
    const ToolRun r = run(log_ + " --out " + dir_ + "/out", dir_);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;  // the summary only: nothing to warn about
    std::string header;
    const std::vector<CsvRow> rows = read_csv(dir_ + "/out/saave.csv", &header);
    EXPECT_EQ(header,
              "t_ns,recv_ns,packet_counter,wx,wy,wz,cov_xx,cov_xy,cov_xz,cov_yx,cov_yy,cov_yz,"
              "cov_zx,cov_zy,cov_zz,sat_x,sat_y,sat_z");
    ASSERT_EQ(rows.size(), static_cast<size_t>(n));
    for (size_t k = 0; k < rows.size(); ++k) {
        EXPECT_EQ(rows[k].t_ns, ns_at(static_cast<int>(k)));  // the measurement instant
        EXPECT_EQ(rows[k].counter, static_cast<int32_t>((k + 100) & 0xFFFF));
    }
}

TEST_F(RigsaaveTool, LcmOutputHasEveryEventPlusOneSmoothedStatePerSample) {
    const int n = write_log(log_);
    ASSERT_EQ(run(log_ + " --out " + dir_ + "/out", dir_).rc, 0);
    lcm::LogFile in(log_, "r"), out(dir_ + "/out/saave.lcm", "r");
    ASSERT_TRUE(in.good());
    ASSERT_TRUE(out.good());
    struct Ev {
        std::string channel;
        int64_t ts;
        std::vector<uint8_t> data;
    };
    auto take = [](const lcm::LogEvent* e) {
        const auto* p = static_cast<const uint8_t*>(e->data);
        return Ev{e->channel, e->timestamp, std::vector<uint8_t>(p, p + e->datalen)};
    };
    std::vector<Ev> original, copied, smoothed_after_mti;
    while (const lcm::LogEvent* e = in.readNextEvent()) original.push_back(take(e));
    int smoothed = 0;
    std::string prev_channel;
    rig::imu_sample_t prev_mti{};
    while (const lcm::LogEvent* e = out.readNextEvent()) {
        if (e->channel == tumble::channels::kSaaveSmoothed) {
            ++smoothed;
            // Right after its own MTi-30 event, same instant and counter.
            ASSERT_EQ(prev_channel, tumble::channels::kImuMti30);
            rig::saave_state_t s{};
            ASSERT_EQ(s.decode(e->data, 0, e->datalen), e->datalen);
            EXPECT_EQ(s.t_ns, prev_mti.t_ns);
            EXPECT_EQ(s.recv_ns, prev_mti.recv_ns);
            EXPECT_EQ(s.packet_counter, prev_mti.packet_counter);
        } else {
            copied.push_back(take(e));
            if (e->channel == tumble::channels::kImuMti30) {
                ASSERT_EQ(prev_mti.decode(e->data, 0, e->datalen), e->datalen);
            }
        }
        prev_channel = e->channel;
    }
    EXPECT_EQ(smoothed, n);
    ASSERT_EQ(copied.size(), original.size());
    for (size_t i = 0; i < original.size(); ++i) {
        EXPECT_EQ(copied[i].channel, original[i].channel) << i;
        EXPECT_EQ(copied[i].ts, original[i].ts) << i;
        EXPECT_EQ(copied[i].data, original[i].data) << i;
    }
}

// The bound. The clipped gyro is wrong by up to S·e_x − 10.5 = 2.9 rad/s. Each SAAVE estimate
// has the first-order error of docs/saave.md, σ_x² = σ_a²/(4ω_x²|r|²) + (ω_y²+ω_z²)σ_g²/ω_x²:
// with σ_a = 5.9e-3, σ_g = 5.2e-3, ω_x ≥ 10.5, |r| ≥ 0.06 m (t's distance from e) and
// ω_y²+ω_z² ≤ 12 this is σ_x ≤ 4.9 mrad/s. The RTS smoother is a cubic smoothing spline in ω
// of bandwidth h = (σ_est²·Δt/q)^(1/4) = (3.65·0.01/1e6)^(1/4) = 14 ms; its curvature bias is
// of order h⁴·|ω''''| ≤ 3.6e-8·S·e_x·(2π/T)⁴/2 ≈ 8e-5 rad/s, negligible, and it averages a few
// estimates. So the error is a few σ_x at most: we allow 0.05 rad/s (10 σ_x) at every
// saturated sample and 0.02 rad/s for the median, against 2.9 and ~2 rad/s when clipped.
TEST_F(RigsaaveTool, SmoothedRateThroughSaturationIsCloserToTheTruthThanTheClippedGyro) {
    write_log(log_);
    ASSERT_EQ(run(log_ + " --out " + dir_ + "/out", dir_).rc, 0);
    const SatErrors e = saturated_errors(read_csv(dir_ + "/out/saave.csv"));
    ASSERT_GT(e.n, 30u);  // ~0.5 s above 10.5 rad/s at 100 Hz
    EXPECT_GT(e.max_clipped, 2.5);
    EXPECT_LT(e.max_saave, 0.05) << "clipped max " << e.max_clipped;
    EXPECT_LT(e.median_saave, 0.02) << "clipped median " << e.median_clipped;
    // The reported uncertainty covers the error: σ² of the estimates is 3.65, so the
    // posterior σ during saturation is ~1 rad/s and 3σ is far above the error.
    EXPECT_GT(3.0 * e.max_sigma, e.max_saave);
}

TEST_F(RigsaaveTool, ConfigOverridesTheLeverArm) {
    write_log(log_);
    const Vector3d t = *tumble::rigspec::default_rig().lever_arm_imu_m("mti30");
    // Twice the lever arm halves |ω|² of Eq. 5: the estimates sink to the saturation point.
    const std::string cfg = dir_ + "/double.toml";
    std::ofstream(cfg) << "# a wrong lever arm\n[saave]\nlever_arm_imu_m = [" << 2 * t.x() << ", "
                       << 2 * t.y() << ", " << 2 * t.z() << "]\n";
    const ToolRun r =
        run(log_ + " --out " + dir_ + "/wrong --lever-arm fixed --config " + cfg, dir_);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.err.find("from config lever_arm_imu_m, fixed"), std::string::npos) << r.err;
    ASSERT_EQ(run(log_ + " --out " + dir_ + "/right", dir_).rc, 0);
    const SatErrors wrong = saturated_errors(read_csv(dir_ + "/wrong/saave.csv"));
    const SatErrors right = saturated_errors(read_csv(dir_ + "/right/saave.csv"));
    // |ω| = S e_x up to 13.4: with |r| doubled the estimate is ~13.4/√2 < 10.5, floored; the
    // error is then ~ the clipped gyro's, far above the correct run's 0.05 (previous test).
    EXPECT_GT(wrong.max_saave, 2.0);
    EXPECT_LT(right.max_saave, 0.05);
    // With the lever arm estimated (the default) the same wrong prior is found out: the tool
    // warns that the data disagree with it by more than 3σ, and the error is far below the
    // fixed run's.
    const ToolRun a = run(log_ + " --out " + dir_ + "/auto --config " + cfg, dir_);
    ASSERT_EQ(a.rc, 0) << a.err;
    EXPECT_NE(a.err.find("sigma from the calibration"), std::string::npos) << a.err;
    const SatErrors found = saturated_errors(read_csv(dir_ + "/auto/saave.csv"));
    // About one fixed axis at a slowly varying rate M hardly changes, so t and the
    // accelerometer bias are told apart only partly: the error falls to about a quarter.
    EXPECT_LT(found.max_saave, 0.4 * wrong.max_saave);
    std::ifstream js(dir_ + "/auto/lever_arm.json");
    const std::string json((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
    EXPECT_NE(json.find("\"mode\": \"auto\""), std::string::npos) << json;

    // The centre of mass moved by +1 cm on x moves t by -1 cm on x (IMU axes = rig axes).
    const std::string com = dir_ + "/com.toml";
    const Vector3d c = tumble::rigspec::default_rig().com_rig_m + Vector3d(0.01, 0.0, 0.0);
    std::ofstream(com) << "[rig]\ncom_rig_m = [" << c.x() << ", " << c.y() << ", " << c.z()
                       << "]\n";
    const ToolRun rc = run(log_ + " --out " + dir_ + "/com --config " + com, dir_);
    ASSERT_EQ(rc.rc, 0) << rc.err;
    char want[64];
    std::snprintf(want,
                  sizeof want,
                  "[%.4f, %.4f, %.4f] m from config com_rig_m",
                  t.x() - 0.01,
                  t.y(),
                  t.z());
    EXPECT_NE(rc.err.find(want), std::string::npos) << rc.err << " wanted " << want;
    // --com says the same as [rig] com_rig_m, over the config's.
    char arg[96];
    std::snprintf(arg, sizeof arg, " --com %.6f,%.6f,%.6f", c.x(), c.y(), c.z());
    const ToolRun cl = run(log_ + " --out " + dir_ + "/comcli" + arg, dir_);
    ASSERT_EQ(cl.rc, 0) << cl.err;
    EXPECT_NE(cl.err.find(want), std::string::npos) << cl.err << " wanted " << want;
    EXPECT_EQ(run(log_ + " --out " + dir_ + "/bad --com 1,2", dir_).rc, 2);
    // The lever arm an earlier run found is the prior of the next (--lever-arm-prior): the run
    // with the wrong config above is given the "auto" run's lever_arm.json and comes out with
    // its lever arm as the prior.
    const ToolRun pr = run(log_ + " --out " + dir_ + "/prior --config " + cfg +
                               " --lever-arm-prior " + dir_ + "/auto/lever_arm.json",
                           dir_);
    ASSERT_EQ(pr.rc, 0) << pr.err;
    EXPECT_NE(pr.err.find("from --lever-arm-prior"), std::string::npos) << pr.err;
    EXPECT_EQ(pr.err.find("sigma from the calibration"), std::string::npos) << pr.err;
    std::ofstream(dir_ + "/broken.json") << "{\"lever_arm_m\": [1, 2]}";
    const ToolRun bj =
        run(log_ + " --out " + dir_ + "/bad --lever-arm-prior " + dir_ + "/broken.json", dir_);
    EXPECT_EQ(bj.rc, 2);
    EXPECT_NE(bj.err.find("'lever_arm_m' is not an array of 3 numbers"), std::string::npos)
        << bj.err;
    EXPECT_EQ(run(log_ + " --out " + dir_ + "/bad --lever-arm maybe", dir_).rc, 2);
}

TEST_F(RigsaaveTool, WithoutCalibrationTheConfigGivesTheRig) {
    write_log(log_, without_calibration());
    const ToolRun none = run(log_ + " --out " + dir_ + "/out", dir_);
    EXPECT_EQ(none.rc, 2);
    EXPECT_EQ(lines(none.err), 1u) << none.err;
    EXPECT_NE(none.err.find("no calibration message"), std::string::npos) << none.err;

    const Vector3d t = *tumble::rigspec::default_rig().lever_arm_imu_m("mti30");
    const std::string cfg = dir_ + "/rig.toml";
    std::ofstream(cfg) << "[saave]\nlever_arm_imu_m = [" << t.x() << ", " << t.y() << ", " << t.z()
                       << "]\n[rig.mti30]\ngyro_saturation_radps = 10.5\n";
    const ToolRun ok = run(log_ + " --out " + dir_ + "/out --config " + cfg, dir_);
    ASSERT_EQ(ok.rc, 0) << ok.err;
    EXPECT_LT(saturated_errors(read_csv(dir_ + "/out/saave.csv")).max_saave, 0.05);
}

TEST_F(RigsaaveTool, BadInputsGiveOneLineErrorsAndExitCodes) {
    write_log(log_);
    struct Case {
        std::string args;
        int rc;
        std::string says;
    };
    const std::string bad_cfg = dir_ + "/typo.toml";
    std::ofstream(bad_cfg) << "[saave]\nestimate_var_rad2ps2 = 0.274\nflight_gat = true\n";
    const std::string bad_val = dir_ + "/value.toml";
    std::ofstream(bad_val) << "[saave]\nestimate_var_rad2ps2 = \"big\"\n";
    const std::string junk = dir_ + "/junk.lcm";
    std::ofstream(junk) << "this is not an LCM log, just some text of a reasonable length\n";
    const std::string no_mti = dir_ + "/no_mti.lcm";
    write_log(no_mti, without_mti30());
    const std::vector<Case> cases = {
        // Parse errors: CLI11's message, one line.
        {"", 2, "LOG is required"},
        {log_, 2, "--out is required"},
        {log_ + " --out", 2, "--out: 1 required DIR missing"},
        {log_ + " --out " + dir_ + "/o --frobnicate", 2, "not expected: --frobnicate"},
        {log_ + " " + log_ + " --out " + dir_ + "/o", 2, "not expected: " + log_},
        // Bad input is a usage error too (util/exit_codes.hpp).
        {dir_ + "/missing.lcm --out " + dir_ + "/o", 2, "missing.lcm: cannot open"},
        {junk + " --out " + dir_ + "/o", 2, "not an LCM log"},
        {no_mti + " --out " + dir_ + "/o", 2, "no MTi-30 samples on channel IMU_MTI30"},
        {log_ + " --out " + dir_ + "/o --config " + dir_ + "/none.toml", 2, "cannot read config"},
        {log_ + " --out " + dir_ + "/o --config " + bad_cfg,
         2,
         bad_cfg + ":3: unknown key 'saave.flight_gat'"},
        {log_ + " --out " + dir_ + "/o --config " + bad_val,
         2,
         bad_val + ":2: key 'saave.estimate_var_rad2ps2': expected a number"},
    };
    for (const Case& c : cases) {
        const ToolRun r = run(c.args, dir_);
        EXPECT_EQ(r.rc, c.rc) << c.args << "\n" << r.err;
        EXPECT_EQ(lines(r.err), 1u) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find("rigsaave: "), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
    }
    const ToolRun help = run("--help", dir_);
    EXPECT_EQ(help.rc, 0);
}

TEST_F(RigsaaveTool, TruncatedLogWarnsAndUsesWhatWasRead) {
    const int n = write_log(log_);
    const auto size = fs::file_size(log_);
    fs::resize_file(log_, size * 2 / 3 - 7);  // cut inside an event
    const ToolRun r = run(log_ + " --out " + dir_ + "/out", dir_);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.err.find("warning: " + log_ + ": truncated after byte"), std::string::npos)
        << r.err;
    const std::vector<CsvRow> rows = read_csv(dir_ + "/out/saave.csv");
    // Events are about the same size, so roughly 2/3 of the samples survive.
    EXPECT_GT(rows.size(), static_cast<size_t>(n) / 2);
    EXPECT_LT(rows.size(), static_cast<size_t>(n));
    // The LCM output ends at the last complete event: every copied event decodes.
    lcm::LogFile out(dir_ + "/out/saave.lcm", "r");
    size_t smoothed = 0;
    while (const lcm::LogEvent* e = out.readNextEvent())
        if (e->channel == tumble::channels::kSaaveSmoothed) ++smoothed;
    EXPECT_EQ(smoothed, rows.size());
}

TEST_F(RigsaaveTool, TimeSpikeAndDamageCostOneSampleEach) {
    // One sample's time 40 681 s ahead, another's gyro changed after rigd: those two alone are
    // dropped, the run says degraded, and every other sample (the saturation episode too) is
    // smoothed.
    LogSpec spec;
    spec.spike_at = 120;
    spec.damage_at = 200;
    const int n = write_log(log_, spec);
    const ToolRun r = run(log_ + " --out " + dir_ + "/out", dir_);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.err.find("degraded: 2 MTi-30 samples dropped (0 out of time order, 1 with a time "
                         "far ahead of the stream's, 0 non-finite, 1 damaged"),
              std::string::npos)
        << r.err;
    const std::vector<CsvRow> rows = read_csv(dir_ + "/out/saave.csv");
    ASSERT_EQ(rows.size(), static_cast<size_t>(n - 2));
    for (size_t k = 0; k < rows.size(); ++k)
        EXPECT_EQ(rows[k].t_ns, ns_at(static_cast<int>(k < 120 ? k : k < 199 ? k + 1 : k + 2)));
    const std::vector<CsvRow> clean_rows = [&] {
        write_log(log_);
        EXPECT_EQ(run(log_ + " --out " + dir_ + "/clean", dir_).rc, 0);
        return read_csv(dir_ + "/clean/saave.csv");
    }();
    std::size_t sat = 0, sat_clean = 0;
    for (const CsvRow& c : rows) sat += c.sat_x ? 1 : 0;
    for (const CsvRow& c : clean_rows) sat_clean += c.sat_x ? 1 : 0;
    EXPECT_GT(sat_clean, 0U);
    EXPECT_EQ(sat, sat_clean);
}

}  // namespace
