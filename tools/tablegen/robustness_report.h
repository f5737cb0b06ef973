// Robustness report of a selected gait (search::evaluate_robustness on its cycle, rebuilt from the
// spec): what `crawl6-tablegen select` prints and records in the selection file, and what
// `crawl6-gait robustness` prints for the compiled selection.
#pragma once

#include <string>

#include "gait/kinematics.h"
#include "gait/search/path_eval.h"
#include "tools/tablegen/gait_spec.h"

namespace crawl6::tools::tablegen {

// The gait's cycle simulated at the search's sampling (PathOptions defaults), then its robustness.
// Not evaluated (robustness.evaluated false, *failure set) when the cycle is infeasible.
search::CycleRobustness gait_robustness(const ::crawl6::gait::Kinematics& kin, const GaitSpec& g,
                                        const search::RobustnessOptions& opt, std::string* failure = nullptr);

// One line per gait, e.g. "crawl_forward: worst margin -11.8 mm nominal, -17.0 mm under +-1 deg
// (servo 4 at phase 0.21), tipping 7% (16% under +-1 deg), lift-off 2.7/... mm (under +-1 deg
// -1.1/...), 1 edge lift".
std::string robustness_line(const std::string& name, const search::CycleRobustness& r,
                            const search::RobustnessOptions& opt);

}  // namespace crawl6::tools::tablegen
