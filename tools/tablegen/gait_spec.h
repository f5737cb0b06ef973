// What tablegen's stages exchange: the requests `select` searches for, the gait specs it records in
// the selection file, and the generation parameters. Frames: W = floor frame of the grid (z up,
// floor z = 0), the home stance's base above its origin.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "gait/search/grid.h"
#include "gait/search/path_eval.h"

namespace crawl6::tools::tablegen {

namespace search = crawl6::gait::search;

constexpr double kPi = 3.14159265358979323846;

// One foot move of an entry/exit route: foot (1..4) lifts and lands at to_m (W, home base above
// the origin).
struct FootMove {
  int foot = 0;
  search::Vec2 to_m{};
};
using Route = std::vector<FootMove>;

// What defines one gait of the set (one entry of the selection file).
struct GaitSpec {
  std::string name;          // command-line name, [a-z0-9_]+
  std::string description;   // one line
  // spin: every swing turns its foot by beta_rad about spin_centre_m (kind "spin" and "arc");
  // arc: that centre lies off the body (kind "arc": a turning crawl along an arc).
  bool spin = false;
  bool arc = false;
  search::GaitSequence sequence{};
  search::Vec2 step_m{};     // crawling: body displacement per cycle (W)
  double beta_rad = 0.0;     // spinning, arcs: rotation per step about spin_centre_m (= per cycle)
  search::Vec2 spin_centre_m{};
  std::array<search::Vec2, search::kFeet> initial_feet_m{};  // transition point 0, foot 1 first (W)
  double lift_height_m = 0.03;
  // Lift-off slide per foot (search::CycleMotion::lift_slide_m), W; zero = straight up.
  std::array<search::Vec2, search::kFeet> lift_slide_m{};
  double default_period_s = 20.0;
  double min_period_s = 8.0;
  double max_period_s = 60.0;
  // routes[k]: home stance -> transition point k (moved rigidly so foot 1 is where it is at home:
  // motor angles do not change under a rigid move on a flat floor). Entry = the quickest route; the
  // exit from transition point k = routes[k] played backwards. Empty = none found (the daemon then
  // walks on to the next transition point that has an exit). Chosen by plan_routes (routes.h): the
  // quickest of the grid, timed and step-after routes.
  std::array<Route, 4> routes;
  // From the search, for the record (not needed to regenerate).
  double avg_margin_m = 0.0;
  double min_margin_m = 0.0;
  // How `select` ranked the candidates, and the chosen cycle's robustness to servo errors
  // (evaluated = false when the selection file has none).
  search::PathRanking ranking = search::PathRanking::nominal;
  search::CycleRobustness robustness;
};

// How the swing feet of the gait move (input of search::evaluate_cycle).
inline search::CycleMotion motion_of(const GaitSpec& g) {
  search::CycleMotion m;
  m.spin = g.spin;
  m.step_m = g.step_m;
  m.beta_rad = g.beta_rad;
  m.centre_m = g.spin_centre_m;
  m.lift_height_m = g.lift_height_m;
  m.lift_slide_m = g.lift_slide_m;
  return m;
}

// A direct switch: gait `from` at transition point from_tp -> gait `to` at to_tp by `route`
// (single foot moves from from's stance there; empty = the two stances coincide).
struct SwitchSpec {
  std::string from, to;
  int from_tp = 0, to_tp = 0;
  Route route;
};

struct Selection {
  int format_version = 1;
  std::string robot_hash;
  // Contact points of the home stance on the grid (its centre configuration). The design's
  // standing feet are rounded to 1 um, so this stance's IK differs from the standing pose by a
  // few micro-radians; routes start here so that they end exactly on the gaits' stances.
  std::array<search::Vec2, search::kFeet> home_feet_m{};
  std::vector<GaitSpec> gaits;
  // At most one per (from, from_tp, to): the quickest at the sequences' pace over to's transition
  // points, kept only where it is quicker than the way through the stand pose (from's exit there +
  // to's quickest entry).
  std::vector<SwitchSpec> switches;
};

// What `select` searches for: a name and the gait/step (or spin direction) to look at. The shipped
// set is tables/gaits.json (requests_from_json).
struct GaitRequest {
  std::string name, description;
  bool spin = false;
  bool arc = false;            // kind "arc": step (mx, 0) along the arc's chord and turn_deg per cycle
  std::string sequence;        // "1342"
  search::StepVector step{};   // crawling, arcs: grid steps
  double beta_deg = 0.0;       // spinning: per step; arcs: turn per cycle (sign = direction, > 0 left)
  bool lift_slides = false;    // spinning, arcs: slide feet before lifting (search::choose_lift_slides)
  double lift_slide_target_m = 0.0;  // > 0: this lift-off margin target instead of GenerateOptions'
  double lift_height_m = 0.03; // crawling, spinning: swing height of the foot contact point
  // Spinning: what the refinement maximises (search::SpinObjective): cycle or liftoff.
  search::SpinObjective objective = search::SpinObjective::cycle;
  // Candidate order for this gait; unset = GenerateOptions::ranking (select --ranking).
  bool has_ranking = false;
  search::PathRanking ranking = search::PathRanking::robust;
  // select: of the ranking's usable candidates with a route to every transition point (up to
  // select's route tries), false takes the first, true the one whose longest route (entry and
  // exits, at the sequences' pace) is shortest: request key "choose": "first" | "quickest_routes".
  bool quickest_routes = false;
  // select: > 0 keeps the ranking's candidate of this rank (1 = first) and no other, e.g. one
  // chosen by simulation; it must be feasible, have an entry route and pass the check. Key "candidate".
  int candidate = 0;
};

// Generation parameters. Changing any of them changes the search hash of the output.
struct GenerateOptions {
  int dense_samples_per_part = 120;   // IK samples per third of a step: the "dense" trajectory
  double max_interp_error_deg = 0.01; // keyframe spacing must keep the daemon within this
  // Entry/exit sequences have their own quasi-static pace, not the gait's step rate (the daemon
  // never plays them faster than stored): a foot move lasts at least move_duration_s at time scale
  // 1, longer where a joint would otherwise turn faster than max_sequence_rate_rad_s (the daemon's
  // default slew limit is 2 rad/s; the interpolation's overshoot and the joins need the rest).
  double move_duration_s = 0.8;
  double max_sequence_rate_rad_s = 1.2;
  double min_sequence_margin_m = 0.0; // entry/exit: CoM never outside the support triangle
  double route_edge_margin_m = 0.0005; // entry/exit routes: margin at each lift-off and touch-down
  // select: a transition point whose quickest route lasts longer than this (at the sequences'
  // pace) gets the slower, wider timed search too (timed_route's `wide`). Not part of the search
  // hash: generate does not read it.
  // 4 s: half the stop goal, since a switch out of a gait is its exit plus an entry, and
  // switches have 10 s for that and the wait for a transition point (docs/measurements.md).
  double route_goal_s = 4.0;
  // Spins: a foot whose lift-off margin is below the target slides up to max_lift_slide_m first
  // (search::choose_lift_slides). 4 mm / 35 mm turned the anticlockwise spin most in crawl6-sim
  // of the targets and limits tried (docs/measurements.md).
  double lift_slide_target_m = 0.004;
  double max_lift_slide_m = 0.035;
  // select: candidate order (search::ranks_before) and the servo-error box of the robust ranking
  // and of the report. Not part of the search hash: generate does not read them.
  search::PathRanking ranking = search::PathRanking::robust;
  search::RobustnessOptions robustness;
  int spin_starts = 40;  // select: starts of the spin refinement (search::SpinRefineOptions::starts)
};

}  // namespace crawl6::tools::tablegen
