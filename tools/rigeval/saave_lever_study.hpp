// rigeval_saave --lever-arm-study (docs/saave-evaluation.md "Lever arm from the data").
#pragma once

#include <vector>

#include "saave_eval.hpp"
#include "util/json.hpp"

namespace tumble::rigeval {

/// Prints the study's table (or JSON) on stdout. Throws std::runtime_error for a run without
/// truth or run.yaml.
int lever_arm_study(const std::vector<EvalRun>& runs, bool json);

}  // namespace tumble::rigeval
