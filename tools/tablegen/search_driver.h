// `select`: drives the gait search (path evaluation for crawls, continuous refinement for spins)
// per request and records the best feasible gait with its entry/exit routes.
#pragma once

#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "gait/search/config_table.h"
#include "tools/tablegen/gait_spec.h"

namespace crawl6::tools::tablegen {

// Runs path evaluation / spin search per request and keeps the best feasible path (by average
// margin). A request without a feasible path is left out and reported in *notes.
Selection select_gaits(const gait::Kinematics& kin, const search::ConfigTable& table,
                       const std::vector<GaitRequest>& requests, int k, int threads,
                       const GenerateOptions& opt, std::vector<std::string>* notes);

}  // namespace crawl6::tools::tablegen
