// The mapper's IMU side (docs/rigmap.md): the sample buffer with its checks (time order,
// non-finite values, gaps), gravity and gyro bias from the static start of the run, SAAVE
// (paper §3: detector, estimator, then the RTS smoother of docs/design.md "SAAVE" over a window
// around each scan), and the bias-corrected samples the preintegration takes. No I/O.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "imu/samples.hpp"
#include "saave/detector.hpp"
#include "saave/estimator.hpp"
#include "saave/params.hpp"
#include "saave/smoother.hpp"

namespace tumble::pipeline {

struct RawImu {
    double t_s = 0.0;  ///< measurement instant, CLOCK_MONOTONIC [s]
    /// As measured when pushed; once the buffer has its parameters, corrected by the IMU's
    /// scale-and-misalignment correction (ImuBufferParams), the raw values kept below.
    Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
    std::array<bool, 3> gyro_clip{false, false, false};
    std::array<bool, 3> accel_clip{false, false, false};
    /// The raw axes, for the saturation check (saturation is a property of the raw axes).
    Eigen::Vector3d gyro_meas_radps = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_meas_mps2 = Eigen::Vector3d::Zero();
    bool corrected = false;
};

/// The instant of an imu_sample_t: t_ns when set, else recv_ns minus the serial latency floor
/// (the frame's bytes on the wire at `baud_bps`, 10 bits a byte, as rigd subtracts it).
int64_t imu_sample_time_ns(int64_t t_ns, int64_t recv_ns, int32_t raw_len, int32_t baud_bps);

struct StaticParams {
    double max_gyro_radps = 0.1;      ///< |omega| above this is motion (bias < 0.02 on the MTi-30)
    double max_accel_dev_mps2 = 0.8;  ///< ||f| - median| above this is motion
    double min_duration_s = 0.5;      ///< shorter static start: warned, best effort
    double max_duration_s = 2.0;      ///< the average uses at most this much
    double settle_s = 0.1;            ///< dropped before the first moving sample (onset)
    double search_s = 5.0;            ///< the static interval is looked for this long
};

struct StaticInit {
    double t_begin_s = 0.0, t_end_s = 0.0;  ///< the interval averaged
    std::size_t samples = 0;
    Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
    Eigen::Vector3d mean_accel_imu_mps2 = Eigen::Vector3d::Zero();  ///< -g in the IMU frame
    double accel_norm_std_mps2 = 0.0;
    bool found_static = true;  ///< false: the run starts moving (fallback average)
    /// World-from-IMU rotation with the measured specific force along +z (yaw free).
    Eigen::Quaterniond q_w_imu() const;
    /// Gravity in the gravity-aligned world frame, magnitude as measured [m/s^2].
    Eigen::Vector3d g_w_mps2() const {
        return Eigen::Vector3d(0.0, 0.0, -mean_accel_imu_mps2.norm());
    }
};

enum class ImuStatus : uint8_t { kOk, kNonFinite, kTimeBackwards, kGap };

struct ImuBufferParams {
    StaticParams stat;
    double gap_factor = 3.0;  ///< a step above gap_factor / rate_hz is a gap (warned, kept)
    double rate_hz = 100.0;
    bool saave = true;
    saave::PipelineParams saave_params;
    double saave_lead_s = 1.0;  ///< RTS window starts this long before a scan
    double saave_lag_s = 0.3;   ///< and ends this long after it (the smoother's look-ahead)
    double gyro_psd_rad2ps = 2.7416e-7;  ///< datasheet density, when SAAVE is off
    /// The mapping IMU's scale factor and misalignment (the rig's gyro_correction and
    /// accel_correction), applied to every sample after the saturation check.
    saave::Correction gyro_correction = saave::kIdentityCorrection;
    saave::Correction accel_correction = saave::kIdentityCorrection;
};

class ImuBuffer {
  public:
    explicit ImuBuffer(const ImuBufferParams& params = {});
    /// The samples held so far are corrected with these parameters' corrections, and every
    /// sample pushed from now on (before the first call samples are kept as measured).
    void set_params(const ImuBufferParams& params);
    const ImuBufferParams& params() const { return params_; }

    /// Appends one sample (kGap: appended, but a gap precedes it; others: refused).
    ImuStatus push(const RawImu& s, double* gap_s = nullptr);

    /// Tries to settle gravity and bias; true once done (then stays). Decides when a still run
    /// of min_duration_s ends (motion) or reaches max_duration_s, or when search_s has passed
    /// without one (then the first min_duration_s, flagged); `final_call` forces a decision.
    bool try_init(bool final_call);
    const std::optional<StaticInit>& init() const { return init_; }

    std::size_t size() const { return raw_.size(); }
    bool empty() const { return raw_.empty(); }
    double first_time_s() const { return raw_.front().t_s; }
    double last_time_s() const { return raw_.back().t_s; }
    /// Data needed to process a scan ending at t_end_s is in (the smoother's look-ahead).
    bool covers(double t_end_s) const;

    /// Bias-corrected samples (SAAVE rates and covariances when on) from the one held at t_a_s
    /// to the first after t_b_s. Requires init(). `out` is overwritten.
    void samples_for(double t_a_s, double t_b_s, std::vector<imu::ImuSample>& out);

    /// Drops raw samples older than t_s minus the SAAVE lead (memory stays bounded).
    void forget_before(double t_s);

    uint64_t saave_estimates() const { return saave_estimates_; }
    uint64_t saave_saturated() const { return saave_saturated_; }

  private:
    bool settle(std::size_t begin, std::size_t end, bool found);
    void run_estimator();  // SAAVE detector + estimator over the new samples (causal, in order)
    std::size_t index_at_or_before(double t_s) const;

    ImuBufferParams params_;
    bool configured_ = false;
    void correct_pending();
    std::vector<RawImu> raw_;
    std::vector<saave::SampleMeasurement> meas_;  // per raw sample once estimated
    std::optional<StaticInit> init_;
    std::optional<saave::Detector> detector_;
    std::optional<saave::Estimator> estimator_;
    std::size_t estimated_ = 0;  // raw_ index up to which meas_ is filled
    uint64_t saave_estimates_ = 0;
    uint64_t saave_saturated_ = 0;
};

}  // namespace tumble::pipeline
