// `select`: the search per request (crawl: path evaluation on the grid; spin: continuous
// refinement, optional lift-off slides), the chosen gait's spec and description, its routes.
#include "tools/tablegen/search_driver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tools/tablegen/generate.h"
#include "tools/tablegen/robustness_report.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

namespace {

void note(std::vector<std::string>* notes, const std::string& text) {
  if (notes) notes->push_back(text);
}

// Feet that would lift with the CoM (nearly) outside their triangle slide first (see
// CycleMotion::lift_slide_m); kept only when the cycle stays feasible. choose_lift_slides checks
// the slide's end, not the path after it: shorten the longest allowed slide by 5 mm until the
// whole cycle is feasible. Returns `best` unchanged when no slide keeps it feasible.
search::PathResult with_lift_slides(const Kinematics& kin, const GaitRequest& r, const search::GaitSequence& seq,
                                    const search::PathResult& best, const search::PathOptions& popt,
                                    const GenerateOptions& opt, std::vector<std::string>* notes) {
  std::string why;
  for (double max_m = opt.max_lift_slide_m; max_m > 0.005 - 1e-12; max_m -= 0.005) {
    const search::CycleMotion slid =
        search::choose_lift_slides(kin, best.initial_feet_m, seq, best.motion,
                                   r.lift_slide_target_m > 0 ? r.lift_slide_target_m : opt.lift_slide_target_m, max_m);
    search::PathResult p = search::evaluate_cycle(kin, best.initial_feet_m, seq, slid, popt);
    if (p.feasible) {
      p.transition_margin_m = static_cast<float>(search::transition_margins(kin, p.initial_feet_m, seq, slid).lift_m);
      p.initial = best.initial;
      return p;
    }
    if (why.empty()) why = p.failure;
  }
  if (!why.empty()) note(notes, r.name + ": lift-off slides make the cycle infeasible (" + why + "); kept without");
  return best;
}

// The grid's spin search (search_spin) finds clockwise spins that tip onto every landing foot
// (the thesis criterion allows it) and no anticlockwise one: this robot is chiral (180-degree
// symmetry only), and on the grid the anticlockwise transitions never pass that criterion
// (tests/gait/search/test_search_spin). The continuous refinement frees the layout (the centre
// under the base: turning on the spot) and maximises a margin (the request's objective: by
// default the worst tipping at lift-off and touch-down alike, `cycle`), so both directions get
// a cycle whose CoM leaves the support triangle only by millimetres. Every start's feasible
// optimum is a candidate, best first.
search::SpinRefinement spin_candidates(const Kinematics& kin, const Selection& sel, const GaitRequest& r,
                                       const search::GaitSequence& seq, const search::PathOptions& popt, int threads,
                                       const GenerateOptions& opt) {
  if ((seq[1] == 2) != (r.beta_deg > 0))
    throw std::invalid_argument(r.name + ": [1,2,3,4] turns anticlockwise (beta > 0), [1,4,3,2] clockwise");
  search::SpinRefineOptions ro;
  ro.centre_on_body = true;  // turn on the spot: the base does not circle a distant centre
  ro.pick = opt.ranking;     // robust: of the starts' optima, the one least hurt by servo errors first
  ro.objective = r.objective;
  ro.starts = opt.spin_starts;
  return search::refine_spin(kin, sel.home_feet_m, seq, r.beta_deg * kPi / 180.0, ro, popt, threads, r.lift_height_m);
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
      search::search_arc(kin, table, sel.home_feet_m, seq, step_m, r.beta_deg * kPi / 180.0, ao, popt, threads,
                         r.lift_height_m);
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
  if (best != paths.end() && r.lift_slides) return {with_lift_slides(kin, r, seq, *best, popt, opt, notes)};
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

}  // namespace

namespace {

// The chosen candidate alone, generated as `generate` will (keyframes, entry, exits), for the check.
bool passes_check(const Kinematics& kin, const Selection& sel, const GaitSpec& g, const GenerateOptions& opt,
                  const CandidateCheck& check, std::string* why) {
  Selection one;
  one.robot_hash = sel.robot_hash;
  one.home_feet_m = sel.home_feet_m;
  one.gaits = {g};
  GeneratedSet set;
  try {
    set = generate(kin, one, opt, "robot", "candidate", "");
  } catch (const std::exception& e) {
    *why = std::string("it does not generate: ") + e.what();
    return false;
  }
  return check(set, why);
}

}  // namespace

Selection select_gaits(const Kinematics& kin, const search::ConfigTable& table, const std::vector<GaitRequest>& requests,
                       int k, int threads, const GenerateOptions& opt, std::vector<std::string>* notes,
                       const CandidateCheck& check, const Progress& progress, bool with_switches) {
  Selection sel;
  sel.robot_hash = kin.description().content_hash;
  {
    search::GridCoords centre;
    centre.fill(table.id.grid.n / 2);
    sel.home_feet_m = table.id.grid.feet_xy_m(centre);
  }
  const gait::IkResult home = stance_of(kin, sel.home_feet_m, "home_feet_m");
  for (const GaitRequest& r : requests) {
    if (progress) progress("gaits", static_cast<std::size_t>(&r - requests.data()), requests.size());
    GenerateOptions gopt = opt;
    if (r.has_ranking) gopt.ranking = r.ranking;
    search::PathOptions popt;
    popt.ranking = gopt.ranking;
    popt.robustness = gopt.robustness;
    const search::GaitSequence seq = search::parse_gait(r.sequence);
    search::SpinRefinement ref;
    std::vector<search::PathResult> paths;
    if (r.arc) {
      paths = arc_paths(kin, table, sel, r, seq, popt, k, threads, gopt, notes);
    } else if (r.spin) {
      ref = spin_candidates(kin, sel, r, seq, popt, threads, gopt);
      for (const search::SpinCandidate& c : ref.candidates) paths.push_back(c.path);
      if (paths.empty()) paths.push_back(ref.best);
    } else {
      paths = search::evaluate_paths(kin, table, seq, r.step, k, popt, threads, r.lift_height_m);
    }
    // In rank order, the first feasible candidate with routes to all four transition points (a
    // stop then never walks on) that passes the check, else the first with an entry route that
    // passes it (a gait the daemon cannot enter or would refuse is no use); later candidates are
    // planned only while the earlier ones lack routes, up to kRouteTries usable ones.
    constexpr int kRouteTries = 5;
    int feasible = 0, usable = 0, refused = 0;
    std::size_t chosen_index = 0;
    bool chosen_any = false;
    std::vector<std::string> route_notes;
    bool chosen_complete = false;  // the chosen one has a route to every transition point
    double chosen_longest_s = 0.0;
    GaitSpec chosen;
    search::PathResult chosen_path;
    for (std::size_t c = 0; c < paths.size() && usable < kRouteTries; ++c) {
      if (r.candidate > 0 && c + 1 != static_cast<std::size_t>(r.candidate)) continue;
      if (!paths[c].feasible) continue;
      ++feasible;
      const search::PathResult best =
          r.spin && !r.arc && r.lift_slides ? with_lift_slides(kin, r, seq, paths[c], popt, gopt, notes) : paths[c];
      GaitSpec g = spec_of(r, seq, best, table.id.grid);
      g.ranking = gopt.ranking;
      std::vector<std::string> why;
      plan_routes(kin, &table, sel.home_feet_m, gopt, &g, &why);
      const std::string which = r.name + ": candidate " + std::to_string(c + 1) + " of " + std::to_string(paths.size());
      if (g.routes[0].empty()) {
        note(notes, which + " skipped, it has no entry route");
        continue;
      }
      std::string check_why;
      if (check && !passes_check(kin, sel, g, gopt, check, &check_why)) {
        note(notes, which + " skipped, crawl6d would refuse it: " + check_why);
        ++refused;
        continue;
      }
      ++usable;
      // A complete candidate displaces an incomplete one; among complete ones, quickest_routes
      // keeps the one whose longest route at the sequences' pace is shortest, else the first.
      const bool complete = why.empty();
      double longest_s = 0.0;
      if (r.quickest_routes && complete) {
        const std::array<double, 4> secs = route_seconds(kin, home, g, gopt);
        longest_s = *std::max_element(secs.begin(), secs.end());
        char buf[160];
        std::snprintf(buf, sizeof buf, " has routes to all four transition points, the longest %.2f s", longest_s);
        note(notes, which + buf);
      }
      if (!chosen_any || (complete && (!chosen_complete || longest_s < chosen_longest_s))) {
        chosen = g;
        chosen_path = best;
        chosen_index = c;
        chosen_any = true;
        chosen_complete = complete;
        route_notes = why;
        chosen_longest_s = longest_s;
      }
      if (complete && !r.quickest_routes) break;
    }
    if (!chosen_any) {
      if (r.candidate > 0)
        note(notes, r.name + ": left out, its candidate " + std::to_string(r.candidate) + " of the " +
                        std::to_string(paths.size()) + " is not usable (infeasible, no entry route or refused)");
      else if (feasible == 0)
        note(notes, r.name + ": no feasible path among the " + std::to_string(paths.size()) + " best candidates");
      else
        note(notes, r.name + ": left out, none of its " + std::to_string(feasible) + " feasible candidates is usable (" +
                        std::to_string(refused) + " refused by the calibration check)");
      continue;
    }
    for (const std::string& n : route_notes) note(notes, n);
    if (chosen_index > 0)
      note(notes, r.name + ": took candidate " + std::to_string(chosen_index + 1) + " of the ranking");
    std::string why;
    chosen.robustness = gait_robustness(kin, chosen, opt.robustness, &why);
    if (!chosen.robustness.evaluated) note(notes, chosen.name + ": robustness not evaluated: " + why);
    if (r.spin && !r.arc) {
      char buf[240];
      const search::SpinCandidate* sc = chosen_index < ref.candidates.size() ? &ref.candidates[chosen_index] : nullptr;
      std::snprintf(buf, sizeof buf,
                    "%s: refined spin (candidate %zu), worst margin %.4f m (lift-off %.4f, touch-down %.4f), tipping %.1f%%",
                    r.name.c_str(), chosen_index + 1, sc ? sc->worst_margin_m : 0.0, chosen_path.transition_margin_m,
                    sc ? sc->touchdown_margin_m : 0.0, 100 * chosen_path.tipping_fraction);
      note(notes, buf);
    }
    sel.gaits.push_back(chosen);
  }
  if (progress) progress("gaits", requests.size(), requests.size());
  if (with_switches) sel.switches = plan_switches(kin, sel, opt, notes, threads, progress);
  return sel;
}

}  // namespace crawl6::tools::tablegen
