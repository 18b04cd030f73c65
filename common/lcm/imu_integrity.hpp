// Whether an IMU message is what its device's frame says (docs/lcm.md "imu_sample_t"): rigd keeps
// the frame it decoded in `raw`, and the frame's own check (the Xbus checksum, the VN-100 CRC-16)
// survives the log, so re-framing and re-decoding it tells a message damaged after rigd (a worn
// card, a cut cable, a bad copy) from a whole one. No I/O.
#pragma once

#include <cstdint>
#include <string_view>

#include "rig/imu_sample_t.hpp"

namespace tumble::lcmmsg {

enum class RawVerdict : uint8_t {
    kWhole,      // the frame verifies and every decoded field equals the message's
    kUnchecked,  // no frame kept (raw_len 0), or one this check does not read (VN-100 ASCII)
    kBadFrame,   // the bytes are not one whole frame whose checksum or CRC verifies
    kMismatch,   // the frame verifies, a field of the message differs from it
};
std::string_view to_string(RawVerdict v);

// Checks the rates, specific forces, clip flags and (MTi-30) the packet counter.
RawVerdict check_imu_raw(const rig::imu_sample_t& m);

}  // namespace tumble::lcmmsg
