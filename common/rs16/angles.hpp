// Vertical angles and ring order of the 16 lasers (docs/protocols/rs16.md §3).
#pragma once

#include <array>
#include <cstdint>

#include "rs16/constants.hpp"

namespace tumble::rs16 {

// The active vertical-angle table, by laser id (= record index % 16), with what the point
// conversion needs precomputed once (not per packet).
struct VerticalAngles {
    std::array<double, kLasers> elevation_deg{};
    std::array<double, kLasers> cos_elev{};
    std::array<double, kLasers> sin_elev{};
    std::array<uint8_t, kLasers> ring{};  // rises with elevation: 0 = lowest beam
    bool calibrated = false;              // from a flashed DIFOP, not the nominal table
};

// §3: -15..-1° for ids 0..7, +15..+1° for ids 8..15.
VerticalAngles nominal_vertical_angles();
VerticalAngles make_vertical_angles(const std::array<double, kLasers>& elevation_deg,
                                    bool calibrated);

// §3 ring = number of lasers with a smaller angle (ties broken by laser id so the rings stay
// a permutation of 0..15).
std::array<uint8_t, kLasers> rings_from_elevation(const std::array<double, kLasers>& deg);

}  // namespace tumble::rs16
