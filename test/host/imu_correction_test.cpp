// An IMU's scale-and-misalignment correction (saave/correction.hpp, the rig file's
// gyro_correction and accel_correction): applied to the values, never to the saturation check,
// to samples pushed before the buffer knew it too, and an identity changes no bit.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "pipeline/imu_buffer.hpp"
#include "saave/correction.hpp"
#include "saave/pipeline.hpp"

namespace {

using namespace tumble;

TEST(ImuCorrection, IdentityKeepsEveryBitAndAMatrixIsAProduct) {
    const std::array<double, 3> v{-0.0, 1.0 / 3.0, -7.25e-300};
    const auto same = saave::corrected(saave::kIdentityCorrection, v);
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(std::signbit(same[i]), std::signbit(v[i]));
        EXPECT_EQ(same[i], v[i]);
    }
    const saave::Correction C{1.01, 0.002, -0.001, 0.0, 0.99, 0.003, 0.004, 0.0, 1.0};
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> M(C.data());
    const Eigen::Vector3d x(0.3, -2.0, 5.0);
    const auto y = saave::corrected(C, {x[0], x[1], x[2]});
    const Eigen::Vector3d want = M * x;
    for (std::size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(y[i], want[static_cast<int>(i)]);
}

pipeline::RawImu sample(double t_s, const Eigen::Vector3d& gyro) {
    pipeline::RawImu s;
    s.t_s = t_s;
    s.gyro_radps = gyro;
    s.accel_mps2 = Eigen::Vector3d(0.0, 0.0, 9.81);
    return s;
}

TEST(ImuCorrection, BufferCorrectsEarlierAndLaterSamples) {
    pipeline::ImuBufferParams p;
    p.saave = false;
    p.gyro_correction = {1.02, 0, 0, 0, 1, 0, 0, 0, 1};  // +2 % scale on x
    pipeline::ImuBuffer buf;  // as the mapper has it before the calibration arrives
    const Eigen::Vector3d still(0.01, 0.0, 0.0);
    int k = 0;
    for (; k < 50; ++k) ASSERT_EQ(buf.push(sample(0.01 * k, still)), pipeline::ImuStatus::kOk);
    buf.set_params(p);
    for (; k < 150; ++k) ASSERT_EQ(buf.push(sample(0.01 * k, still)), pipeline::ImuStatus::kOk);
    const Eigen::Vector3d turning(2.0, 0.0, 0.0);
    for (; k < 200; ++k) ASSERT_EQ(buf.push(sample(0.01 * k, turning)), pipeline::ImuStatus::kOk);
    ASSERT_TRUE(buf.try_init(true));
    // The bias is the corrected still rate, on the samples from before set_params too.
    EXPECT_NEAR(buf.init()->gyro_bias_radps.x(), 1.02 * 0.01, 1e-12);
    std::vector<imu::ImuSample> out;
    buf.samples_for(1.6, 1.8, out);
    ASSERT_FALSE(out.empty());
    for (const auto& s : out) EXPECT_NEAR(s.omega_radps.x(), 1.02 * 2.0 - 1.02 * 0.01, 1e-12);
}

TEST(ImuCorrection, SaturationIsJudgedOnTheRawAxes) {
    // A gyro reading just below the 10.5 rad/s clip that a 2 % scale would lift above it.
    saave::PipelineParams p;
    p.imu.lever_arm_imu_m = {-0.022, -0.085, 0.055};
    p.imu.gyro_correction = {1.02, 0, 0, 0, 1, 0, 0, 0, 1};
    saave::Pipeline pipe(p);
    saave::PipelineInput in;
    in.t_s = 1.0;
    in.gyro_radps = {10.3, 0.0, 0.0};
    in.accel_mps2 = {0.0, 0.0, 9.81};
    saave::PipelineOutput out;
    ASSERT_EQ(pipe.step(in, out), saave::PipelineStatus::kOk);
    EXPECT_FALSE(out.saturated[0]);
    EXPECT_EQ(pipe.counters().saturated_samples, 0u);
    in.t_s = 1.01;
    in.gyro_radps = {10.5, 0.0, 0.0};
    ASSERT_EQ(pipe.step(in, out), saave::PipelineStatus::kOk);
    EXPECT_EQ(pipe.counters().saturated_samples, 1u);
}

}  // namespace
