// Path evaluation (thesis 3.3.3) and spinning gaits (5.1.2): one full gait cycle of swing paths,
// IK at every time sample (three stance feet held, the swing foot on its path), joint limits,
// self-collision clearance, stance-feet immobility, swing-foot clearance and the stability margin
// along the whole cycle.
//
// Frame: the floor frame F of the grid (z = 0 floor). Time: the cycle is four steps of equal
// duration (T_s = T/4); each step lifts, traverses and lowers the swing foot in three equal parts
// of T_s/3 (eq. 3.4), each part with the sinusoidal time smoothing of eq. 3.5.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "gait/search/config_table.h"
#include "gait/search/grid.h"
#include "gait/search/robustness.h"
#include "gait/search/sample_eval.h"

namespace crawl6::gait::search {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

// How each swing moves a foot: translation by the step vector a (crawling) or rotation by beta
// about the floor origin (spinning, eqs. 5.1-5.2). Both keep the stance shape after four steps, so
// the motor angles at the end of the cycle equal those at its start and the cycle closes.
struct CycleMotion {
  bool spin = false;
  Vec2 step_m{0.0, 0.0};     // crawling: a
  double beta_rad = 0.0;     // spinning: > 0 anticlockwise seen from above
  Vec2 centre_m{0.0, 0.0};   // spinning: rotation centre on the floor (the thesis: the origin)
  double lift_height_m = 0.03;
  // Lift-off slide per leg (index foot - 1), floor frame: before it lifts, the foot slides this far
  // on the floor in the first half of the lift part, then rises straight up; the traverse blends
  // the offset out. A foot whose support triangle holds the CoM only by a hair (or not at all) at
  // its transition point would stay loaded when it lifts: the robot tips onto it across the long
  // diagonal and the diagonal foot rises instead (seen in crawl6-sim on both spins). With
  // four feet down the body moves while the foot slides (the workspace is zero-dimensional), so
  // the CoM can be carried into the triangle first. Zero: the thesis's vertical lift.
  std::array<Vec2, kFeet> lift_slide_m{};
  Vec2 land(const Vec2& start) const;  // where a foot starting at `start` touches down
  // Contact point of a swing foot at step phase s in [0, 1] (eq. 3.4 with eq. 3.5; for a spin
  // the traverse follows the arc about the origin, eq. 5.1-5.2). leg (0-3) selects the lift-off
  // slide; -1 = none.
  Vec3 swing_point(const Vec2& start, double s, int leg = -1) const;
  // The slide of `leg` (zero for -1), whether it has one, and whether step phase s is inside it
  // (foot on the floor).
  Vec2 slide_of(int leg) const;
  bool slides(int leg) const;
  bool sliding(double s, int leg) const;
};

// eq. 3.5: smoothed time within one part of a step, u in [0, 1] -> [0, 1].
double smooth_time(double u);

struct PathOptions {
  int samples_per_part = 20;            // time samples in each of lift, traverse, lower
  double min_swing_height_m = 0.0;      // swing foot contact point above the floor inside the swing
  double stance_tolerance_m = 1e-6;     // stance feet may not move more than this
  double required_avg_margin_m = 0.02;  // Table 3.2 (reported, not a failure)
  SolveOptions ik;
  // How evaluate_paths / search_spin order their candidates. robust: each feasible path also gets
  // evaluate_robustness (PathResult::robustness), which costs ~13 forward kinematics per sample.
  PathRanking ranking = PathRanking::robust;
  RobustnessOptions robustness;
};

struct PathSample {
  double cycle_phase = 0.0;             // t / T in [0, 1]
  int step = 0;                         // 0..3
  int swing_foot = 0;                   // 1..4
  std::array<double, kServoCount> q_rad{};
  Vec3 swing_foot_m;                    // contact point target, F
  Vec2 com_xy_m;
  double margin_m = 0.0;                // signed margin to SP of the swing foot
  bool tipping = false;                 // CoM beyond the long diagonal only (allowed, 3.1)
  bool sliding = false;                 // lift-off slide: the foot is still on the floor
};

struct PathResult {
  uint32_t initial = kNoConfig;         // grid index of the initial configuration (crawling)
  std::array<Vec2, kFeet> initial_feet_m{};
  GaitSequence gait{};
  CycleMotion motion;
  float transition_margin_m = 0.0f;     // from the sample evaluation (crawling)
  bool feasible = false;
  std::string failure;                  // first violated check, with step and phase
  double avg_margin_m = 0.0;            // mean signed margin over the cycle (thesis ranking)
  double avg_margin_tip_zero_m = 0.0;   // same with tipping counted as zero (thesis discussion)
  double min_margin_m = 0.0;
  double tipping_fraction = 0.0;        // share of samples with tipping along the long diagonal
  double min_clearance_m = 0.0;         // self-collision clearance, smallest over the cycle
  double max_stance_drift_m = 0.0;
  double closure_error_rad = 0.0;       // max |q(T) - q(0)|: the cycle repeats without a jump
  bool meets_avg_margin = false;
  CycleRobustness robustness;           // filled when ranked robustly (evaluated = true)
  std::vector<PathSample> samples;      // the joint trajectory, cycle_phase ascending
};

// One cycle from the four feet `initial_feet_m` (foot 1 first) lifting in order `gait`.
PathResult evaluate_cycle(const Kinematics& kin, const std::array<Vec2, kFeet>& initial_feet_m,
                          const GaitSequence& gait, const CycleMotion& motion, const PathOptions& opt);

// The best `k` candidates of the sample evaluation for (gait, a), each simulated over one cycle,
// sorted by opt.ranking (ranks_before: nominal = average margin descending; ties by index);
// deterministic for any thread count.
std::vector<PathResult> evaluate_paths(const Kinematics& kin, const ConfigTable& t, const GaitSequence& gait,
                                       const StepVector& a, int k, const PathOptions& opt, int threads,
                                       double lift_height_m = 0.03);

// Spinning (5.1.2): rotation by beta per step about a floor point, sequence [1,2,3,4] with
// beta > 0 (anticlockwise) or [1,4,3,2] with beta < 0 (clockwise). Searched over every beta in
// `betas_rad`, every rotation centre in `centres_m` (the thesis used the origin; since foot 1 is
// fixed on the grid, other centres are other layouts relative to the rotation) and every grid
// configuration of `t` that is feasible with the CoM in SP_1 (foot 1 lifts first). The three
// rotated transition configurations are off the grid, so they are solved by IK and must be
// feasible with the CoM in SP of the next foot. The best `k` by transition margin are simulated.
struct SpinSearch {
  uint64_t trials = 0;                // (layout, beta, centre) combinations tried
  uint64_t transition_feasible = 0;   // ... whose four transitions pass
  std::vector<PathResult> paths;      // sorted like evaluate_paths
};
SpinSearch search_spin(const Kinematics& kin, const ConfigTable& t, const GaitSequence& gait,
                       const std::vector<double>& betas_rad, const std::vector<Vec2>& centres_m, int k,
                       const PathOptions& opt, int threads, double lift_height_m = 0.03);

// Continuous refinement of a spin (off the grid): with foot 1 where `home_feet_m` has it, feet
// 2-4 and the rotation centre are free. From `starts` pseudo-random layouts around home (fixed
// seed), a compass search maximises a margin (SpinObjective). The cycle must pass evaluate_cycle
// with the servos `limit_slack_rad` inside their limits and `clearance_slack_m` above the minimum
// clearance (samples fall between the objective's samples).
// Deterministic for any thread count (ties go to the lower start index).
enum class SpinObjective {
  cycle,        // the worst margin over every sample and both feet at each transition, path feasible:
                // the least tipping in either time direction (the default; the tables use it)
  liftoff,      // the thesis criterion (worst margin of the next foot to lift at the four transitions)
                // with the whole path feasible; tipping onto a landing foot is allowed
  lift,         // diagnostics, no path simulated: the thesis criterion alone,
  transitions,  // ... or both feet at the four transitions (time-symmetric)
};
struct SpinRefineOptions {
  SpinObjective objective = SpinObjective::cycle;
  int starts = 40;
  double feet_spread_m = 0.06;     // start feet 2-4 within +-spread/2 of home in x and y
  double centre_spread_m = 0.1;    // start centre within +-spread/2 of the origin
  double initial_step_m = 0.008;   // compass search: halved when no move improves, down to
  double final_step_m = 5e-5;
  int samples_per_part = 5;        // of the cycles simulated inside the search
  double limit_slack_rad = 0.003;
  double clearance_slack_m = 0.0005;
  // Rotate about the base origin's floor point at TP0 (plus centre_offset_m) instead of a free
  // centre: with a zero offset the body turns on the spot (no displacement per cycle); with an
  // offset it walks an arc about a point fixed to the body (arc_centre_offset_m); without
  // centre_on_body it circles the free centre.
  bool centre_on_body = false;
  Vec2 centre_offset_m{0.0, 0.0};  // base frame at TP0 (x forward, y left), with centre_on_body
  uint64_t seed = 1;
  // Which start's optimum is returned: nominal = the best objective; robust = every feasible
  // optimum simulated with the caller's PathOptions and ranked by ranks_before (robustly).
  PathRanking pick = PathRanking::nominal;
};
// One start's optimum, simulated with the caller's PathOptions; path.transition_margin_m =
// smallest thesis-criterion margin at the four transitions.
struct SpinCandidate {
  PathResult path;
  double worst_margin_m = 0.0;     // the objective at this optimum
  double touchdown_margin_m = 0.0; // smallest margin at touch-down (SP of the landed foot)
};
struct SpinRefinement {
  PathResult best;                 // = candidates[0].path (when found)
  double worst_margin_m = 0.0;     // the objective at the optimum
  double touchdown_margin_m = 0.0; // smallest margin at touch-down (SP of the landed foot)
  bool found = false;              // some start reached a feasible cycle
  uint64_t evaluations = 0;
  // Every start whose optimum is feasible, best first in the order `pick` ranks them (ties: the
  // lower start): a caller that must refuse the best (tablegen select: a calibration that
  // cannot drive it) takes the next.
  std::vector<SpinCandidate> candidates;
};
SpinRefinement refine_spin(const Kinematics& kin, const std::array<Vec2, kFeet>& home_feet_m, const GaitSequence& gait,
                           double beta_rad, const SpinRefineOptions& ropt, const PathOptions& opt, int threads,
                           double lift_height_m = 0.03);

// Arcs (turning crawl gaits): every swing turns its foot by the turn per cycle about a centre at
// lateral distance R from the base, so the four transition stances are related by a rigid motion
// (a translation plus a rotation per step) and the cycle closes like a spin's. The offset of that
// centre from the base's floor point at TP0, base frame at TP0: (0, +-R) with
// R = |step| / (2 sin(|turn| / 2)), so that the base moves the chord |step| per cycle; the sign puts
// the centre on the side the base turns toward (forward and anticlockwise: left). step_x_m > 0
// forward, < 0 backward; turn_rad != 0 (> 0 anticlockwise seen from above).
Vec2 arc_centre_offset_m(double step_x_m, double turn_rad);

// Arc search for one (sequence, step, turn): on the grid (search_spin's trials with the centre at
// arc_centre_offset_m from each layout's TP0 base; the `grid_k` best transition margins simulated)
// and off it (refine_spin with centre_on_body and that offset), merged and ordered by
// opt.ranking. refine.centre_on_body / centre_offset_m are set by the search.
struct ArcOptions {
  int grid_k = 20;                  // 0: no grid search
  SpinRefineOptions refine;         // refine.starts = 0: no refinement
};
struct ArcSearch {
  uint64_t grid_trials = 0, grid_transition_feasible = 0;
  size_t grid_paths = 0;            // grid candidates simulated (their initial = the grid index;
                                    // the refined one has kNoConfig)
  SpinRefinement refined;           // found = false when not run or nothing feasible
  std::vector<PathResult> paths;    // grid candidates and the refined optimum, ranked
};
ArcSearch search_arc(const Kinematics& kin, const ConfigTable& t, const std::array<Vec2, kFeet>& home_feet_m,
                     const GaitSequence& gait, double step_x_m, double turn_rad, const ArcOptions& aopt,
                     const PathOptions& opt, int threads, double lift_height_m = 0.03);

// Transition margins of a cycle (four feet down at each TP_k): lift = SP of g[k] (the thesis
// criterion), touchdown = SP of g[k-1]. Infinite-negative when a stance does not solve feasibly.
struct TransitionMargins {
  bool feasible = false;
  double limit_excess_rad = 0.0;   // largest excess over a servo limit (0 when within)
  double lift_m = 0.0, touchdown_m = 0.0;
};
TransitionMargins transition_margins(const Kinematics& kin, const std::array<Vec2, kFeet>& initial_feet_m,
                                     const GaitSequence& gait, const CycleMotion& motion);

// Lift-off slides for a cycle (CycleMotion::lift_slide_m): for each step whose thesis-criterion
// margin at its transition point is below target_m, the shortest floor slide (24 directions,
// 1 mm length steps up to max_slide_m, feet within the servo limits) that brings the CoM target_m
// inside the triangle of the other feet, else the slide with the largest margin. Returns the
// motion with the slides set; margins_m[leg] = the lift-off margin each foot then has.
CycleMotion choose_lift_slides(const Kinematics& kin, const std::array<Vec2, kFeet>& initial_feet_m,
                               const GaitSequence& gait, const CycleMotion& motion, double target_m,
                               double max_slide_m, std::array<double, kFeet>* margins_m = nullptr);

// Runs fn(i) for i in [0, count) on `threads` threads (results must go to slot i).
void parallel_for(size_t count, int threads, const std::function<void(size_t)>& fn);

}  // namespace crawl6::gait::search
