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

// Arcs: the grid's layouts with the arc's centre fixed to each layout's body, and the refinement
// off the grid (the spin's, its centre at the same offset from the body), ranked together; the
// thesis's lift-off criterion is the refinement's objective (walking forward, a foot that lifts
// on an edge stays loaded in crawl6-sim, as with the spins).
std::vector<search::PathResult> arc_paths(const Kinematics& kin, const search::ConfigTable& table, const Selection& sel,
                                          const GaitRequest& r, const search::GaitSequence& seq,
                                          const search::PathOptions& popt, int k, int threads, const GenerateOptions& opt,
                                          std::vector<std::string>* notes) {
  search::ArcOptions ao;
  ao.grid_k = k;
  ao.refine.objective = search::SpinObjective::liftoff;
  ao.refine.pick = opt.ranking;
  const double step_m = r.step.mx * table.id.grid.spacing_m;
  const search::ArcSearch a =
      search::search_arc(kin, table, sel.home_feet_m, seq, step_m, r.beta_deg * kPi / 180.0, ao, popt, threads);
  std::vector<search::PathResult> paths = a.paths;
  // Feet that lift with the CoM at least 0.5 mm inside their triangle first (the routes' margin;
  // in crawl6-sim a foot lifting on the edge stays loaded), robust order kept within each part.
  const auto clear = std::stable_partition(paths.begin(), paths.end(), [&](const search::PathResult& p) {
    return p.feasible && search::transition_margins(kin, p.initial_feet_m, seq, p.motion).lift_m >= opt.route_edge_margin_m;
  });
  const auto best = std::find_if(paths.begin(), paths.end(), [](const search::PathResult& p) { return p.feasible; });
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "%s: arc, %llu grid layouts with feasible transitions, refined %s; %zu of %zu candidates lift every foot "
                ">= %.1f mm inside; ranked first: %s",
                r.name.c_str(), static_cast<unsigned long long>(a.grid_transition_feasible),
                a.refined.found ? "feasible" : "none feasible", static_cast<size_t>(clear - paths.begin()), paths.size(),
                opt.route_edge_margin_m * 1e3,
                best == paths.end() ? "none" : best->initial == search::kNoConfig ? "the refined layout" : "a grid layout");
  note(notes, buf);
  if (best != paths.end() && r.lift_slides) {
    std::vector<search::PathResult> slid{*best};
    add_lift_slides(kin, r, seq, *best, popt, opt, &slid, notes);
    slid.front().initial = best->initial;
    return slid;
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
  g.spin = r.spin || r.arc;
  g.arc = r.arc;
  g.sequence = seq;
  g.beta_rad = g.spin ? best.motion.beta_rad : 0.0;
  g.spin_centre_m = best.motion.centre_m;
  if (!g.spin) g.step_m = {r.step.mx * grid.spacing_m, r.step.my * grid.spacing_m};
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
        r.arc    ? arc_paths(kin, table, sel, r, seq, popt, k, threads, gopt, notes)
        : r.spin ? spin_paths(kin, sel, r, seq, popt, threads, gopt, notes)
                 : search::evaluate_paths(kin, table, seq, r.step, k, popt, threads);
    // The best feasible candidate with routes to all four transition points (a stop then never
    // walks on), else the best with an entry route (a gait the daemon cannot enter is no use);
    // later candidates are planned only while the earlier ones lack routes.
    constexpr int kRouteTries = 5;
    int tried = 0, chosen_rank = 0;
    std::vector<std::string> route_notes;
    GaitSpec chosen;
    for (const search::PathResult& p : paths) {
      if (!p.feasible) continue;
      if (tried++ == kRouteTries) break;
      GaitSpec g = spec_of(r, seq, p, table.id.grid);
      g.ranking = gopt.ranking;
      std::vector<std::string> why;
      plan_routes(kin, table, sel, p.motion, gopt, &g, &why);
      if (g.routes[0].empty()) continue;
      if (chosen_rank == 0) {
        chosen = g;
        chosen_rank = tried;
        route_notes = why;
      }
      if (why.empty()) {  // every transition point has a route
        chosen = g;
        chosen_rank = tried;
        route_notes.clear();
        break;
      }
    }
    if (chosen_rank == 0) {
      note(notes, r.name + (tried == 0 ? ": no feasible path among the " + std::to_string(paths.size()) + " best candidates"
                                       : ": left out, none of its " + std::to_string(tried) + " best feasible candidates has an entry route"));
      continue;
    }
    for (const std::string& n : route_notes) note(notes, n);
    if (chosen_rank > 1) note(notes, r.name + ": took candidate " + std::to_string(chosen_rank) + " of the ranking for its routes");
    std::string why;
    chosen.robustness = gait_robustness(kin, chosen, opt.robustness, &why);
    if (!chosen.robustness.evaluated) note(notes, chosen.name + ": robustness not evaluated: " + why);
    sel.gaits.push_back(chosen);
  }
  sel.switches = plan_switches(kin, sel, opt, notes);
  return sel;
}

}  // namespace crawl6::tools::tablegen
