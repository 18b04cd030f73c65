// Rig <-> rig.calibration_t (docs/lcm.md). The message carries the derived lever arms too, so
// that a reader without this library (or a person in lcm-spy) sees them.
#pragma once

#include <string>
#include <vector>

#include "rig/calibration_t.hpp"
#include "rig/rig.hpp"

namespace tumble::rigspec {

rig::calibration_t to_message(const Rig& r, int64_t mono_ns);
// Fills `out`; returns problems (empty when the message is consistent). A lever arm in the
// message that disagrees with the poses by more than 1 mm is reported.
std::vector<std::string> from_message(const rig::calibration_t& m, Rig& out);

}  // namespace tumble::rigspec
