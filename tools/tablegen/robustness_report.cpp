// Robustness of a selected gait and its one-line report.
#include "tools/tablegen/robustness_report.h"

#include <cstdio>

namespace crawl6::tools::tablegen {

search::CycleRobustness gait_robustness(const ::crawl6::gait::Kinematics& kin, const GaitSpec& g,
                                        const search::RobustnessOptions& opt, std::string* failure) {
  const search::PathResult p = search::evaluate_cycle(kin, g.initial_feet_m, g.sequence, motion_of(g), search::PathOptions{});
  if (!p.feasible) {
    if (failure) *failure = p.failure;
    return {};
  }
  return search::evaluate_robustness(kin, p, opt);
}

std::string robustness_line(const std::string& name, const search::CycleRobustness& r,
                            const search::RobustnessOptions& opt) {
  if (!r.evaluated) return name + ": robustness not evaluated (cycle infeasible)";
  const double deg = opt.servo_error_rad * 180.0 / kPi;
  char buf[400];
  int n = std::snprintf(buf, sizeof buf,
                        "%s: worst margin %.1f mm nominal, %.1f mm under +-%.3g deg (servo %d at phase %.2f), tipping "
                        "%.1f%% (%.1f%% of the swing under +-%.3g deg), lift-off",
                        name.c_str(), r.nominal_worst_margin_m * 1e3, r.robust_worst_margin_m * 1e3, deg, r.worst_servo,
                        r.worst_phase, 100 * r.tipping_fraction, 100 * r.robust_tipping_fraction, deg);
  for (int k = 0; k < search::kFeet; ++k)
    n += std::snprintf(buf + n, sizeof buf - n, "%s%.1f", k ? "/" : " ", r.liftoff_margin_m[k] * 1e3);
  n += std::snprintf(buf + n, sizeof buf - n, " mm (under +-%.3g deg", deg);
  for (int k = 0; k < search::kFeet; ++k)
    n += std::snprintf(buf + n, sizeof buf - n, "%s%.1f", k ? "/" : " ", r.robust_liftoff_margin_m[k] * 1e3);
  std::snprintf(buf + n, sizeof buf - n, "), %d edge lift%s", r.edge_lifts, r.edge_lifts == 1 ? "" : "s");
  return buf;
}

}  // namespace crawl6::tools::tablegen
