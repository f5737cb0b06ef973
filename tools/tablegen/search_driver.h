// `select`: drives the gait search (path evaluation for crawls, continuous refinement for spins)
// per request and records the best feasible gait with its entry/exit routes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "gait/search/config_table.h"
#include "tools/tablegen/gait_spec.h"
#include "tools/tablegen/generate.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

// Refuses a candidate (false, *why saying why) from the candidate generated alone as `generate`
// would: e.g. calibration_check.h's fits_calibration, crawl6d's start-up check.
using CandidateCheck = std::function<bool(const GeneratedSet& candidate, std::string* why)>;

// Runs path evaluation / spin refinement per request and keeps, in rank order (opt.ranking or
// the request's), the first feasible candidate that has an entry route and passes `check` (when
// set); each skipped one is reported in *notes with the reason. A request without such a
// candidate is left out and reported too. progress (when set) is called with ("gaits", requests
// done, requests) before each request and after the last, then as plan_switches calls it.
// A request's quickest_routes or candidate changes which usable candidate it keeps (GaitRequest).
// with_switches false: the selection's switches stay empty (plan them later: plan_switches).
Selection select_gaits(const gait::Kinematics& kin, const search::ConfigTable& table,
                       const std::vector<GaitRequest>& requests, int k, int threads,
                       const GenerateOptions& opt, std::vector<std::string>* notes,
                       const CandidateCheck& check = {}, const Progress& progress = {}, bool with_switches = true);

}  // namespace crawl6::tools::tablegen
