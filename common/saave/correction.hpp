// An IMU's scale-factor and misalignment correction (the rig file's gyro_correction and
// accel_correction, docs/rig.md): corrected = C * measured, C row-major. It is applied after
// the saturation check, which belongs to the raw axes; an identity C gives the measured
// values back bit for bit (no rounding through a product with 1 and 0).
#pragma once

#include <array>

namespace tumble::saave {

using Correction = std::array<double, 9>;

inline constexpr Correction kIdentityCorrection{1, 0, 0, 0, 1, 0, 0, 0, 1};

inline std::array<double, 3> corrected(const Correction& C, const std::array<double, 3>& v) {
    if (C == kIdentityCorrection) return v;
    std::array<double, 3> out{};
    for (std::size_t r = 0; r < 3; ++r)
        out[r] = C[3 * r] * v[0] + C[3 * r + 1] * v[1] + C[3 * r + 2] * v[2];
    return out;
}

}  // namespace tumble::saave
