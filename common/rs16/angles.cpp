#include "rs16/angles.hpp"

#include <cmath>
#include <numbers>

namespace tumble::rs16 {

std::array<uint8_t, kLasers> rings_from_elevation(const std::array<double, kLasers>& deg) {
    std::array<uint8_t, kLasers> ring{};
    for (size_t i = 0; i < kLasers; ++i) {
        unsigned below = 0;
        for (size_t j = 0; j < kLasers; ++j) {
            if (deg[j] < deg[i] || (deg[j] == deg[i] && j < i)) ++below;
        }
        ring[i] = static_cast<uint8_t>(below);
    }
    return ring;
}

VerticalAngles make_vertical_angles(const std::array<double, kLasers>& elevation_deg,
                                    bool calibrated) {
    VerticalAngles v;
    v.elevation_deg = elevation_deg;
    v.calibrated = calibrated;
    for (size_t i = 0; i < kLasers; ++i) {
        const double rad = elevation_deg[i] * std::numbers::pi / 180.0;
        v.cos_elev[i] = std::cos(rad);
        v.sin_elev[i] = std::sin(rad);
    }
    v.ring = rings_from_elevation(elevation_deg);
    return v;
}

VerticalAngles nominal_vertical_angles() {
    std::array<double, kLasers> deg{};
    for (size_t i = 0; i < 8; ++i) {
        deg[i] = -15.0 + 2.0 * static_cast<double>(i);     // ids 0..7 point down
        deg[i + 8] = 15.0 - 2.0 * static_cast<double>(i);  // ids 8..15 point up
    }
    return make_vertical_angles(deg, false);
}

}  // namespace tumble::rs16
