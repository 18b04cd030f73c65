#pragma once
// SAAVE's lever arm from the data (docs/saave.md "Lever arm from the data"). In free flight the
// rig turns about its centre of mass, so an accelerometer at t (COM → IMU, IMU frame) reads
//   ã = M·t + b_a + n,   M = [ω̇]× + [ω]×²                                   (paper Eq. 3)
// With the gyro unsaturated ω is read and ω̇ is its central difference, so t and the
// accelerometer bias b_a are a linear least-squares problem. The filter gates blocks of
// samples by their own fit (a contact force does not fit M·t + b with constant t and b, and
// the gate uses neither the calibration's t nor the filter's), then fuses each accepted
// block into a 6-state Kalman filter [t, b_a] with random-walk process noise (the COM moves
// when a battery does). Real-time safe: fixed-size Eigen, no allocation, status returned.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>

namespace tumble::saave {

/// Why a block of samples gave the filter nothing (counted per class).
enum class LeverArmReject : std::uint8_t {
    kNone = 0,
    kSaturated = 1,     // a gyro axis clipped at the sample or a neighbour: ω or ω̇ unknown
    kAccelClipped = 2,  // ã is not the specific force
    kSlow = 3,          // |ω| below min_rate_radps: M·t is below the noise (no information)
    kTimeGap = 4,       // neighbours too far apart for a central difference
    kResidual = 5,      // the block does not fit M·t + b: contact, impact or a model error
    kNonFinite = 6,
    kNearContact = 7,  // a block that fits, next to one that does not (a contact's edges)
};
inline constexpr std::size_t kLeverArmRejectCount = 8;
const char* lever_arm_reject_name(LeverArmReject r);

struct LeverArmParams {
    /// Prior on t per axis [m] (1σ): the calibration's COM σ and the IMU position's.
    double prior_sigma_m = 0.01;
    /// Prior on the accelerometer bias per axis [m/s²]. MTi-30 datasheet: in-run bias
    /// stability 15 µg, but a turn-on and temperature offset of several mg is common for
    /// MEMS accelerometers of its class; 0.1 m/s² (10 mg) covers it.
    double bias_prior_sigma_mps2 = 0.1;
    /// Random walk of t [m/√s]: 1 mm in about two minutes. A battery or a cable that moves
    /// shifts the COM by millimetres; the filter follows within a few flights.
    double lever_arm_walk_m_per_sqrts = 1e-4;
    /// Random walk of b_a [m/s²/√s]: MEMS bias instability over minutes.
    double bias_walk_mps2_per_sqrts = 1e-4;
    /// Accelerometer white noise per sample [m/s²] (MTi-30: 60 µg/√Hz at 100 Hz).
    double accel_sigma_mps2 = 5.9e-3;
    /// Gyro white noise per sample [rad/s] (MTi-30: 0.03 °/s/√Hz at 100 Hz).
    double gyro_sigma_radps = 5.2e-3;
    /// Forces at the COM the model leaves out in flight, per axis [m/s²]: air drag on the
    /// cage, 0.22 m/s² at 5 m/s (docs/rigsim.md "Air drag"), the MTi-30 g-sensitivity and the
    /// central difference's truncation. It sets the residual gate and the noise floor.
    double unmodelled_sigma_mps2 = 0.25;
    /// A block spans this long from its first sample to its last [s]: the unit the residual
    /// gate judges (10 samples at 100 Hz, 37 at 400 Hz; at most kMaxBlockSamples). Time, not
    /// a count, so a faster IMU gives the gate the same 0.1 s of motion to judge and spends
    /// its per-block work over more samples. A block that fits is fused only when the next
    /// one fits too (or is not adjacent): the edges of a contact, a take-off or a landing, are
    /// dropped with it.
    double block_span_s = 0.09;
    /// A sample slower than this carries less than the noise: |ω|²·|t| < 0.1 m/s² at 1 rad/s.
    double min_rate_radps = 2.0;
    /// A block is accepted when its own fit's residual variance per equation is at most this
    /// many times the expected one (white noise + unmodelled_sigma²): noise and drag give
    /// about 1, a contact force of about g turning with the body hundreds.
    double max_residual_ratio = 4.0;
    /// And no single sample's residual beyond this many times its expected variance (χ² with 3
    /// degrees of freedom exceeds 21 with probability 1e-4: 21/3 = 7). A contact that starts
    /// inside a block is one or two samples the block's fit can partly absorb.
    double max_sample_residual_ratio = 7.0;
    /// Neighbours of a central difference at most this far apart [s].
    double max_gap_s = 0.05;
    /// The block's own fit is regularised by |t| ≲ this [m] and |b| ≲ bias_prior_sigma so a
    /// steady spin (M constant, t and b not separable) still gives a residual.
    double fit_lever_arm_scale_m = 0.5;
};

/// One IMU sample for the filter: unsaturated axes read, corrected, IMU frame.
struct LeverArmSample {
    double t_s = 0.0;
    std::array<double, 3> gyro_radps{};
    std::array<double, 3> accel_mps2{};
    bool gyro_saturated = false;  // any axis (from the Detector)
    bool accel_clipped = false;
};

struct LeverArmState {
    Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d lever_arm_cov_m2 = Eigen::Matrix3d::Identity();
    Eigen::Vector3d bias_mps2 = Eigen::Vector3d::Zero();
    Eigen::Matrix3d bias_cov_m2ps4 = Eigen::Matrix3d::Identity();
    double t_s = 0.0;  // time of the last fused block (0 before any)
};

struct LeverArmCounters {
    std::uint64_t samples = 0;
    std::uint64_t blocks_fused = 0;
    std::uint64_t samples_fused = 0;
    std::uint64_t samples_in_broken_blocks = 0;  // in a block a rejected sample cut short
    std::uint64_t information_floored = 0;       // fusions that had to floor an eigenvalue
    std::array<std::uint64_t, kLeverArmRejectCount> rejected{};  // samples, by reason
};

class LeverArmFilter {
  public:
    using Vector6 = Eigen::Matrix<double, 6, 1>;
    using Matrix6 = Eigen::Matrix<double, 6, 6>;
    static constexpr std::uint32_t kMaxBlockSamples = 64;

    LeverArmFilter(const LeverArmParams& params, const Eigen::Vector3d& prior_lever_arm_m);

    /// One sample, in time order (either direction: a backward pass over a log works the same
    /// way). Returns true when a block was fused by this call.
    bool push(const LeverArmSample& s);

    LeverArmState state() const;
    const Vector6& mean() const { return x_; }
    const Matrix6& cov() const { return P_; }
    const LeverArmCounters& counters() const { return counters_; }
    const LeverArmParams& params() const { return params_; }
    /// Fuses the block held back for its neighbour's verdict (at the end of a log). Returns
    /// true when there was one.
    bool flush();
    void reset(const Eigen::Vector3d& prior_lever_arm_m);

  private:
    struct Held {
        double t_s;
        Eigen::Vector3d w, a;
        bool sat, clip;
    };
    LeverArmReject judge(const Held& prev, const Held& mid, const Held& next) const;
    void add_equation(const Eigen::Matrix3d& M, const Eigen::Vector3d& z, double t_s);
    struct Block {
        Matrix6 A = Matrix6::Zero();  // corrected normal matrix
        Vector6 b = Vector6::Zero();
        double fuse_var = 0.0;
        double t_first_s = 0.0, t_last_s = 0.0;
        std::uint32_t n = 0;
    };
    void clear_block();
    bool close_block();
    bool fits(const Matrix6& A, const Vector6& b_eq, double eq_var, double* ssr) const;
    void fuse(const Block& blk);
    void drop_pending();
    double white_variance(bool for_fusion) const;
    void corrected_normal_equations(Matrix6& A, Vector6& b) const;

    LeverArmParams params_;
    Vector6 x_ = Vector6::Zero();
    Matrix6 P_ = Matrix6::Identity();
    double last_fused_t_s_ = 0.0;
    bool have_time_ = false;
    // The last three samples: the middle one gets its central difference.
    std::array<Held, 3> ring_{};
    std::size_t held_ = 0;
    // The open block's normal equations (unweighted): Σ HᵀH, Σ Hᵀz, Σ zᵀz, with H = [M I].
    Matrix6 blk_A_ = Matrix6::Zero();
    Vector6 blk_b_ = Vector6::Zero();
    double blk_zz_ = 0.0;
    std::uint32_t blk_n_ = 0;
    double blk_t_s_ = 0.0;
    double blk_t0_s_ = 0.0;
    std::array<Eigen::Matrix3d, kMaxBlockSamples> blk_M_{};
    std::array<Eigen::Vector3d, kMaxBlockSamples> blk_z_{};
    Block pending_;
    bool has_pending_ = false;
    bool after_misfit_ = false;  // the next block that fits is a contact's edge
    double blk_gyro_var_ = 0.0;  // Σ per-axis variance of the gyro noise through [ω]×²t
    double blk_wdot_sq_ = 0.0;   // Σ|ω̇|² as measured
    Eigen::Matrix3d blk_ww_ = Eigen::Matrix3d::Zero();    // Σ ωωᵀ (the gyro noise's Gram)
    Eigen::Vector3d blk_wsum_ = Eigen::Vector3d::Zero();  // Σ ω (the block's mean axis)
    double blk_wdot_var_ = 0.0;  // Σ 2σ_ω̇² (errors-in-variables correction of Σ MᵀM)
    LeverArmCounters counters_;
};

/// M = [ω̇]× + [ω]×², the map from t to the specific force of rotation about the COM (Eq. 3).
Eigen::Matrix3d rotation_specific_force_map(const Eigen::Vector3d& omega_radps,
                                            const Eigen::Vector3d& omega_dot_radps2);

/// The check against the calibration's lever arm: the filter started from `prior` with per-axis
/// σ `prior_sigma_m`, so under the calibration being right the difference has covariance
/// prior − posterior (≥ 0). Returns per axis |Δ|/σ_Δ (0 where σ_Δ is negligible: no data).
Eigen::Vector3d lever_arm_discrepancy_sigmas(const Eigen::Vector3d& prior_m,
                                             double prior_sigma_m,
                                             const LeverArmState& posterior);

}  // namespace tumble::saave
