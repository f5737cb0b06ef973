// `generate`: per gait the dense IK cycle and its keyframes, the cycle's step, and the entry/exit
// sequences replayed from the selection's routes; exits that retrace the entry are marked so.
#include "tools/tablegen/generate.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

namespace {

// A sequence's ends are snapped onto the poses they join (tables::validate allows 1e-9 rad). The
// IK reproduces a stance to ~1e-12 rad, so at a gait's transition point anything above 1e-7 is a
// real mismatch. At the stand pose the route starts from the grid's home stance, which differs
// from the design's standing pose by the 1 um rounding of its standing feet (~3e-6 rad): 1e-5 rad
// = 0.0006 deg, far below the servos' 0.5 deg deadband.
constexpr double kJoinToleranceRad = 1e-7;
constexpr double kStandJoinToleranceRad = 1e-5;

// Hash of the selection file and every generation parameter that changes the output.
std::string search_hash_of(const std::string& selection_text, const GenerateOptions& opt) {
  char opts[200];
  std::snprintf(opts, sizeof opts, "|%d|%.17g|%.17g|%.17g|%.17g", opt.dense_samples_per_part, opt.max_interp_error_deg,
                opt.move_duration_s, opt.min_sequence_margin_m, opt.max_sequence_rate_rad_s);
  const std::string all = selection_text + opts;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016" PRIx64, search::fnv1a64(all.data(), all.size()));
  return hex;
}

// dt_s: time between the planner's samples at time scale 1. tol_first / tol_last: how far the
// replay's ends may be from the poses they are snapped onto.
GeneratedSequence finish_sequence(GeneratedSequence s, const std::string& name, const Pose6& first, const Pose6& last,
                                  double tol_first, double tol_last, const GenerateOptions& opt, double dt_s,
                                  const std::string& what) {
  if (s.poses.size() < 2) throw std::runtime_error(what + ": empty sequence");
  if (max_abs_diff(s.poses.front(), first) > tol_first || max_abs_diff(s.poses.back(), last) > tol_last)
    throw std::runtime_error(what + ": sequence does not join its end poses (mismatch " +
                             std::to_string(max_abs_diff(s.poses.front(), first)) + " / " +
                             std::to_string(max_abs_diff(s.poses.back(), last)) + " rad)");
  s.poses.front() = first;  // exact joins, as tables::validate requires
  s.poses.back() = last;
  std::vector<Pose6> keys;
  double segment_s = dt_s;
  s.keys = choose_sequence(s.poses, dt_s, opt.max_interp_error_deg, &keys, &segment_s);
  s.poses = std::move(keys);
  s.segment_s = segment_s;
  s.name = name;
  return s;
}

// A route replayed through the IK from `start`, each move as long as its fastest joint needs
// (GenerateOptions::move_duration_s, max_sequence_rate_rad_s): the same IK path, resampled.
GeneratedSequence paced_replay(const Kinematics& kin, const IkResult& start, const Route& route, double lift_m,
                               const GenerateOptions& opt, const std::string& what) {
  const int seq_m = opt.dense_samples_per_part / 2;
  const double seq_dt_s = opt.move_duration_s / (3.0 * seq_m);
  std::string why;
  const GeneratedSequence uniform = play_route(kin, start, route, lift_m, seq_m, opt.min_sequence_margin_m, &why);
  if (!why.empty()) throw std::runtime_error(what + ": " + why);
  const std::vector<std::vector<double>> paced =
      paced_schedule(uniform.poses, route.size(), seq_m, seq_dt_s, opt.max_sequence_rate_rad_s);
  GeneratedSequence r = play_route(kin, start, route, lift_m, seq_m, opt.min_sequence_margin_m, &why, &paced);
  if (!why.empty()) throw std::runtime_error(what + " (paced): " + why);
  return r;
}

// Direct switches of the selection, replayed from the from gait's stance at its transition point.
void plan_switch_sequences(const Kinematics& kin, const Selection& sel, const GenerateOptions& opt, GeneratedSet* set) {
  const double seq_dt_s = opt.move_duration_s / (3.0 * (opt.dense_samples_per_part / 2));
  const auto index_of = [&](const std::string& name) {
    for (std::size_t i = 0; i < set->gaits.size(); ++i)
      if (set->gaits[i].spec.name == name) return i;
    throw std::runtime_error("switch: no gait '" + name + "'");
  };
  for (const SwitchSpec& w : sel.switches) {
    GeneratedSwitch gs;
    gs.from_gait = index_of(w.from);
    gs.to_gait = index_of(w.to);
    gs.from_tp = static_cast<std::size_t>(w.from_tp);
    gs.to_tp = static_cast<std::size_t>(w.to_tp);
    const GeneratedGait& a = set->gaits[gs.from_gait];
    const GeneratedGait& b = set->gaits[gs.to_gait];
    const Pose6& from = a.keyframes[a.transition_keyframe[gs.from_tp]];
    const Pose6& to = b.keyframes[b.transition_keyframe[gs.to_tp]];
    const std::string what = "switch " + w.from + " TP" + std::to_string(w.from_tp) + " -> " + w.to + " TP" + std::to_string(w.to_tp);
    if (w.route.empty()) {
      // tables::validate joins a switch without a sequence within 1e-9 rad.
      if (max_abs_diff(from, to) > 1e-9)
        throw std::runtime_error(what + ": no moves, but the poses differ by " + std::to_string(max_abs_diff(from, to)) + " rad");
    } else {
      const IkResult start = stance_of(kin, transition_layout(a.spec, w.from_tp), what + " start");
      gs.sequence = finish_sequence(paced_replay(kin, start, w.route, a.spec.lift_height_m, opt, what),
                                    w.from + "_tp" + std::to_string(w.from_tp) + "_to_" + w.to + "_tp" + std::to_string(w.to_tp),
                                    from, to, kJoinToleranceRad, kJoinToleranceRad, opt, seq_dt_s, what);
      // Fewer moves than the stand-pose way, but at the sequences' pace not sooner: the daemon
      // would never take it (it compares times), so it is left out of the tables.
      const auto dur = [](const GeneratedSequence& q) { return q.segment_s * static_cast<double>(q.poses.size() - 1); };
      if (!a.exit[gs.from_tp].poses.empty() && dur(gs.sequence) >= dur(a.exit[gs.from_tp]) + dur(b.entry)) continue;
    }
    set->switches.push_back(std::move(gs));
  }
}

// The dense IK cycle keyframed for the daemon's interpolation; the error is measured on a 3x
// denser IK trajectory, so two thirds of its phases are ones the keyframes were never taken from.
void fit_cycle(const Kinematics& kin, const GaitSpec& g, const GenerateOptions& opt, const std::string& what,
               GeneratedGait* out) {
  const search::CycleMotion motion = motion_of(g);
  search::PathOptions popt;
  popt.samples_per_part = opt.dense_samples_per_part;
  const search::PathResult path = search::evaluate_cycle(kin, g.initial_feet_m, g.sequence, motion, popt);
  if (!path.feasible) throw std::runtime_error(what + ": path no longer feasible: " + path.failure);
  std::vector<Pose6> dense, verify;
  for (std::size_t i = 0; i + 1 < path.samples.size(); ++i) dense.push_back(to_pose(path.samples[i].q_rad));
  search::PathOptions vopt = popt;
  vopt.samples_per_part = 3 * opt.dense_samples_per_part;
  const search::PathResult check = search::evaluate_cycle(kin, g.initial_feet_m, g.sequence, motion, vopt);
  if (!check.feasible) throw std::runtime_error(what + ": verification path not feasible: " + check.failure);
  for (std::size_t i = 0; i + 1 < check.samples.size(); ++i) verify.push_back(to_pose(check.samples[i].q_rad));
  out->keys = choose_periodic(dense, verify, opt.max_interp_error_deg, &out->keyframes);
  for (int k = 0; k < 4; ++k) out->transition_keyframe[k] = k * out->keys.keyframes / 4;
  out->closure_error_rad = path.closure_error_rad;
  out->avg_margin_m = path.avg_margin_m;
  out->min_margin_m = path.min_margin_m;
}

// The table's step_m: see GeneratedGait::cycle_step_m.
search::Vec2 cycle_step_of(const Kinematics& kin, const GaitSpec& g, const std::string& what) {
  if (!g.spin) return g.step_m;
  const IkResult tp0 = stance_of(kin, g.initial_feet_m, what + " TP0");
  const double a = g.beta_rad, bx = tp0.base.position_m.x() - g.spin_centre_m.x,
               by = tp0.base.position_m.y() - g.spin_centre_m.y;
  const double dx = (std::cos(a) - 1) * bx - std::sin(a) * by, dy = std::sin(a) * bx + (std::cos(a) - 1) * by;
  const double yaw = std::atan2(tp0.base.rotation(1, 0), tp0.base.rotation(0, 0));
  return {std::cos(yaw) * dx + std::sin(yaw) * dy, -std::sin(yaw) * dx + std::cos(yaw) * dy};
}

// Entry = the quickest route from the home stance (at the sequences' pace; the lowest transition
// point on a tie): walking may start at any transition point. Exit k = route k played backwards
// (quasi-static motion is reversible: the same poses, the same stability).
void plan_sequences(const Kinematics& kin, const GaitSpec& g, const IkResult& grid_home, const Pose6& stand,
                    const GenerateOptions& opt, const std::string& what, GeneratedGait* out) {
  const double seq_dt_s = opt.move_duration_s / (3.0 * (opt.dense_samples_per_part / 2));
  std::array<GeneratedSequence, 4> played;
  int entry_k = -1;
  for (int k = 0; k < 4; ++k) {
    if (g.routes[k].empty()) continue;
    played[k] = paced_replay(kin, grid_home, g.routes[k], g.lift_height_m, opt, what + " route " + std::to_string(k));
    if (entry_k < 0 || played[k].poses.size() < played[entry_k].poses.size()) entry_k = k;
  }
  if (entry_k < 0) throw std::runtime_error(what + ": the selection has no route to any transition point");
  out->entry_transition = static_cast<std::size_t>(entry_k);
  for (int k = 0; k < 4; ++k) {
    if (g.routes[k].empty()) continue;
    GeneratedSequence& r = played[k];
    const Pose6& tp = out->keyframes[out->transition_keyframe[k]];
    if (k == entry_k)
      out->entry = finish_sequence(r, g.name + "_entry", stand, tp, kStandJoinToleranceRad, kJoinToleranceRad, opt, seq_dt_s,
                                   what + " entry");
    std::reverse(r.poses.begin(), r.poses.end());
    std::reverse(r.foot_order.begin(), r.foot_order.end());
    out->exit[k] = finish_sequence(std::move(r), g.name + "_exit" + std::to_string(k), tp, stand, kJoinToleranceRad,
                                   kStandJoinToleranceRad, opt, seq_dt_s, what + " exit " + std::to_string(k));
    out->exit_reverses_entry[k] = is_reverse_of(out->entry, out->exit[k]);
  }
}

}  // namespace

bool is_reverse_of(const GeneratedSequence& a, const GeneratedSequence& b) {
  return a.segment_s == b.segment_s && a.poses.size() == b.poses.size() &&
         std::equal(a.poses.begin(), a.poses.end(), b.poses.rbegin());
}

GeneratedSet generate(const Kinematics& kin, const Selection& sel, const GenerateOptions& opt,
                      const std::string& robot_source, const std::string& selection_source,
                      const std::string& selection_text) {
  const gait::RobotDescription& d = kin.description();
  if (opt.dense_samples_per_part < 4 || opt.dense_samples_per_part % 2 != 0)
    throw std::runtime_error("dense_samples_per_part must be even and >= 4 (entry/exit routes use half of it), got " +
                             std::to_string(opt.dense_samples_per_part));
  if (sel.robot_hash != d.content_hash)
    throw std::runtime_error(selection_source + ": robot_hash " + sel.robot_hash + " was selected for another robot description than " +
                             robot_source + " (" + d.content_hash + "); rerun crawl6-tablegen select");
  GeneratedSet set;
  set.robot_hash = d.content_hash;
  set.robot_source = robot_source;
  set.selection_source = selection_source;
  set.search_hash = search_hash_of(selection_text, opt);
  set.stand = to_pose(kin.home().q_rad);
  for (int j = 0; j < 6; ++j) {
    set.min_angle_rad[j] = d.servos[j].min_angle_rad;
    set.max_angle_rad[j] = d.servos[j].max_angle_rad;
  }
  const IkResult grid_home = stance_of(kin, sel.home_feet_m, selection_source + ": home_feet_m");
  for (const GaitSpec& g : sel.gaits) {
    const std::string what = "gait '" + g.name + "'";
    GeneratedGait out;
    out.spec = g;
    fit_cycle(kin, g, opt, what, &out);
    out.cycle_step_m = cycle_step_of(kin, g, what);
    plan_sequences(kin, g, grid_home, set.stand, opt, what, &out);
    set.gaits.push_back(std::move(out));
  }
  plan_switch_sequences(kin, sel, opt, &set);
  return set;
}

}  // namespace crawl6::tools::tablegen
