// `select`: the search per request (crawl: path evaluation on the grid; spin: continuous
// refinement, optional lift-off slides), the chosen gait's spec and description, its routes.
#include "tools/tablegen/search_driver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tools/tablegen/robustness_report.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::Kinematics;

namespace {

void note(std::vector<std::string>* notes, const std::string& text) {
  if (notes) notes->push_back(text);
}

// Feet (contact points, W) at transition point k of a cycle that starts at `initial`.
std::array<search::Vec2, 4> layout_at(const GaitSpec& g, const search::CycleMotion& motion, int k) {
  GaitSpec with = g;
  with.spin = motion.spin;
  with.step_m = motion.step_m;
  with.beta_rad = motion.beta_rad;
  with.spin_centre_m = motion.centre_m;
  return transition_layout(with, k);
}

// Feet that would lift with the CoM (nearly) outside their triangle slide first (see
// CycleMotion::lift_slide_m); kept only when the cycle stays feasible. choose_lift_slides checks
// the slide's end, not the path after it: shorten the longest allowed slide by 5 mm until the
// whole cycle is feasible. *paths is left alone when no slide keeps it feasible.
void add_lift_slides(const Kinematics& kin, const GaitRequest& r, const search::GaitSequence& seq,
                     const search::PathResult& best, const search::PathOptions& popt, const GenerateOptions& opt,
                     std::vector<search::PathResult>* paths, std::vector<std::string>* notes) {
  std::string why;
  for (double max_m = opt.max_lift_slide_m; max_m > 0.005 - 1e-12; max_m -= 0.005) {
    const search::CycleMotion slid =
        search::choose_lift_slides(kin, best.initial_feet_m, seq, best.motion, opt.lift_slide_target_m, max_m);
    search::PathResult p = search::evaluate_cycle(kin, best.initial_feet_m, seq, slid, popt);
    if (p.feasible) {
      p.transition_margin_m = static_cast<float>(search::transition_margins(kin, p.initial_feet_m, seq, slid).lift_m);
      *paths = {p};
      return;
    }
    if (why.empty()) why = p.failure;
  }
  if (!why.empty()) note(notes, r.name + ": lift-off slides make the cycle infeasible (" + why + "); kept without");
}

// The grid's spin search (search_spin) finds clockwise spins that tip onto every landing foot
// (the thesis criterion allows it) and no anticlockwise one: this robot is chiral (180-degree
// symmetry only), and on the grid the anticlockwise transitions never pass that criterion
// (tests/gait/search/test_search_spin). The continuous refinement frees the layout (the centre
// under the base: turning on the spot) and minimises the worst tipping, at lift-off and
// touch-down alike (objective `cycle`), so both directions get a cycle whose CoM leaves the
// support triangle only by millimetres. In crawl6-sim that turned more than maximising the
// thesis's lift-off margin did (docs/measurements.md).
std::vector<search::PathResult> spin_paths(const Kinematics& kin, const Selection& sel, const GaitRequest& r,
                                           const search::GaitSequence& seq, const search::PathOptions& popt,
                                           int threads, const GenerateOptions& opt, std::vector<std::string>* notes) {
  if ((seq[1] == 2) != (r.beta_deg > 0))
    throw std::invalid_argument(r.name + ": [1,2,3,4] turns anticlockwise (beta > 0), [1,4,3,2] clockwise");
  search::SpinRefineOptions ro;
  ro.centre_on_body = true;  // turn on the spot: the base does not circle a distant centre
  ro.pick = opt.ranking;     // robust: of the starts' optima, the one least hurt by servo errors
  const search::SpinRefinement ref =
      search::refine_spin(kin, sel.home_feet_m, seq, r.beta_deg * kPi / 180.0, ro, popt, threads);
  std::vector<search::PathResult> paths{ref.best};
  if (ref.found && r.lift_slides) add_lift_slides(kin, r, seq, ref.best, popt, opt, &paths, notes);
  if (ref.found) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s: refined spin, worst margin %.4f m (lift-off %.4f, touch-down %.4f), tipping %.1f%%",
                  r.name.c_str(), ref.worst_margin_m, ref.best.transition_margin_m, ref.touchdown_margin_m,
                  100 * ref.best.tipping_fraction);
    note(notes, buf);
  }
  return paths;
}

// Says how far from statically stable the spin is (the thesis criterion: the CoM inside the
// triangle of the other feet whenever a foot lifts; tipping onto a landing foot is allowed).
std::string spin_stability_note(const search::PathResult& best) {
  std::string out;
  char buf[200];
  if (best.transition_margin_m < 0) {
    std::snprintf(buf, sizeof buf, "; lifts feet with the CoM up to %.1f mm outside their support triangle (%s)",
                  -best.transition_margin_m * 1e3,
                  best.motion.beta_rad > 0 ? "no anticlockwise spin meets the thesis criterion on this robot"
                                           : "traded for less tipping at touch-down");
    out += buf;
  }
  double slide_m = 0.0;
  for (const auto& sl : best.motion.lift_slide_m) slide_m = std::max(slide_m, std::hypot(sl.x, sl.y));
  if (slide_m > 0) {
    std::snprintf(buf, sizeof buf, "; feet slide up to %.0f mm before lifting, then lift with the CoM %.1f mm inside",
                  slide_m * 1e3, best.transition_margin_m * 1e3);
    out += buf;
  }
  if (best.min_margin_m < 0) {
    std::snprintf(buf, sizeof buf, "; tips up to %.1f mm (%.0f%% of the cycle)", -best.min_margin_m * 1e3,
                  100 * best.tipping_fraction);
    out += buf;
  }
  return out;
}

// The selection entry of a request's chosen path (routes still empty).
GaitSpec spec_of(const GaitRequest& r, const search::GaitSequence& seq, const search::PathResult& best,
                 const search::GridDefinition& grid) {
  GaitSpec g;
  g.name = r.name;
  g.description = r.description;
  if (r.spin) g.description += spin_stability_note(best);
  g.spin = r.spin;
  g.sequence = seq;
  g.beta_rad = r.spin ? best.motion.beta_rad : 0.0;
  g.spin_centre_m = best.motion.centre_m;
  if (!r.spin) g.step_m = {r.step.mx * grid.spacing_m, r.step.my * grid.spacing_m};
  g.initial_feet_m = best.initial_feet_m;
  g.lift_height_m = best.motion.lift_height_m;
  g.lift_slide_m = best.motion.lift_slide_m;
  g.avg_margin_m = best.avg_margin_m;
  g.min_margin_m = best.min_margin_m;
  return g;
}

// Routes home -> each transition point: on the grid where the layout is a grid configuration,
// else (or when the grid has none) off it. A transition point without either stays empty.
void plan_routes(const Kinematics& kin, const search::ConfigTable& table, const Selection& sel,
                 const search::CycleMotion& motion, const GenerateOptions& opt, GaitSpec* g,
                 std::vector<std::string>* notes) {
  const int m = opt.dense_samples_per_part / 2;
  for (int k = 0; k < 4; ++k) {
    const std::array<search::Vec2, 4> target = layout_at(*g, motion, k);
    const uint32_t idx = layout_index(table.id.grid, target);
    std::string why = "off the grid";
    if (idx != search::kNoConfig)
      g->routes[k] = grid_route(kin, table, idx, g->lift_height_m, m, opt.route_edge_margin_m, opt.min_sequence_margin_m, &why);
    if (!g->routes[k].empty()) continue;
    std::string direct_why;
    g->routes[k] = direct_route(kin, sel.home_feet_m, target, g->lift_height_m, m, opt.route_edge_margin_m,
                                opt.min_sequence_margin_m, &direct_why);
    if (g->routes[k].empty())
      note(notes, g->name + ": no route home -> transition point " + std::to_string(k) + ": grid: " + why +
                      "; direct: " + direct_why);
  }
}

}  // namespace

Selection select_gaits(const Kinematics& kin, const search::ConfigTable& table, const std::vector<GaitRequest>& requests,
                       int k, int threads, const GenerateOptions& opt, std::vector<std::string>* notes) {
  Selection sel;
  sel.robot_hash = kin.description().content_hash;
  {
    search::GridCoords centre;
    centre.fill(table.id.grid.n / 2);
    sel.home_feet_m = table.id.grid.feet_xy_m(centre);
  }
  for (const GaitRequest& r : requests) {
    GenerateOptions gopt = opt;
    if (r.has_ranking) gopt.ranking = r.ranking;
    search::PathOptions popt;
    popt.ranking = gopt.ranking;
    popt.robustness = gopt.robustness;
    const search::GaitSequence seq = search::parse_gait(r.sequence);
    const std::vector<search::PathResult> paths =
        r.spin ? spin_paths(kin, sel, r, seq, popt, threads, gopt, notes)
               : search::evaluate_paths(kin, table, seq, r.step, k, popt, threads);
    const auto best = std::find_if(paths.begin(), paths.end(), [](const search::PathResult& p) { return p.feasible; });
    if (best == paths.end()) {
      note(notes, r.name + ": no feasible path among the " + std::to_string(paths.size()) + " best candidates");
      continue;
    }
    GaitSpec g = spec_of(r, seq, *best, table.id.grid);
    g.ranking = gopt.ranking;
    std::string why;
    g.robustness = gait_robustness(kin, g, opt.robustness, &why);
    if (!g.robustness.evaluated) note(notes, g.name + ": robustness not evaluated: " + why);
    plan_routes(kin, table, sel, best->motion, gopt, &g, notes);
    if (g.routes[0].empty()) {
      note(notes, r.name + ": left out, it has no entry route");
      continue;
    }
    sel.gaits.push_back(g);
  }
  sel.switches = plan_switches(kin, sel, opt, notes);
  return sel;
}

}  // namespace crawl6::tools::tablegen
