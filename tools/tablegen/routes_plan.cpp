// Entry/exit route choice per transition point: the quickest in time of the planners' routes.
#include <string>

#include "tools/tablegen/route_check.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

void plan_routes(const Kinematics& kin, const search::ConfigTable* table,
                 const std::array<search::Vec2, search::kFeet>& home_feet_m, const GenerateOptions& opt, GaitSpec* g,
                 std::vector<std::string>* notes) {
  const int m = opt.dense_samples_per_part / 2;
  const IkResult home = stance_of(kin, home_feet_m, "home_feet_m");
  std::array<double, 4> best_s{};
  std::array<std::string, 4> direct_why;
  for (int k = 0; k < 4; ++k) {
    const std::array<search::Vec2, 4> target = transition_layout(*g, k);
    const uint32_t idx = table ? layout_index(table->id.grid, target) : search::kNoConfig;
    std::string why = "off the grid", timed_why;
    std::vector<Route> found;
    if (idx != search::kNoConfig)
      found.push_back(grid_route(kin, *table, idx, g->lift_height_m, m, opt.route_edge_margin_m, opt.min_sequence_margin_m, &why));
    found.push_back(timed_route(kin, home_feet_m, target, g->lift_height_m, m, opt, &timed_why));
    const auto keep_quickest = [&] {
      for (const Route& r : found) {
        if (r.empty()) continue;
        const double s = paced_duration_s(kin, home, r, g->lift_height_m, opt, &timed_why);
        if (s >= 0 && (g->routes[k].empty() || s < best_s[k])) {
          g->routes[k] = r;
          best_s[k] = s;
        }
      }
    };
    keep_quickest();
    // Too slow but there: the wide search (not where there is none: failing searches retry long).
    if (!g->routes[k].empty() && best_s[k] > opt.route_goal_s) {
      found = {timed_route(kin, home_feet_m, target, g->lift_height_m, m, opt, &timed_why, true)};
      keep_quickest();
    }
    if (!g->routes[k].empty()) continue;
    g->routes[k] = direct_route(kin, home_feet_m, target, g->lift_height_m, m, opt.route_edge_margin_m,
                                opt.min_sequence_margin_m, &direct_why[k]);
    if (!g->routes[k].empty()) best_s[k] = paced_duration_s(kin, home, g->routes[k], g->lift_height_m, opt, &direct_why[k]);
    direct_why[k] = "grid: " + why + "; timed: " + timed_why + "; direct: " + direct_why[k];
  }
  // The route to a neighbouring transition point and one step more. From the point before, the
  // gait's step: its exit undoes that step and stops from there. From the point after, that
  // point's step undone: its exit takes the gait's next step at the sequences' pace (not the
  // cycle's) and stops from there, which serves a point whose own stances have no route.
  // Twice round, so that such steps chain.
  for (int pass = 0; pass < 2; ++pass)
    for (int k = 0; k < 4; ++k)
      for (const bool from_before : {true, false}) {
        const int j = from_before ? (k + 3) % 4 : (k + 1) % 4;
        if (g->routes[j].empty()) continue;
        const Route r = from_before ? with_step(g->routes[j], home_feet_m, transition_layout(*g, j),
                                                transition_layout(*g, j + 1), g->sequence[j])
                                    : with_step(g->routes[j], home_feet_m, transition_layout(*g, k + 1),
                                                transition_layout(*g, k), g->sequence[k]);
        std::string why;
        if (!edges_hold(kin, home_feet_m, r, opt.route_edge_margin_m, -kHomeSlackM, &why)) continue;
        const double s = paced_duration_s(kin, home, r, g->lift_height_m, opt, &why);
        if (s >= 0 && (g->routes[k].empty() || s < best_s[k] - 1e-9)) {
          g->routes[k] = r;
          best_s[k] = s;
        }
      }
  for (int k = 0; k < 4; ++k)
    if (g->routes[k].empty())
      if (notes) notes->push_back(g->name + ": no route home -> transition point " + std::to_string(k) + ": " + direct_why[k]);
}

}  // namespace crawl6::tools::tablegen
