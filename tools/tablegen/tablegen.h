// Gait table generator: picks gaits from the search, samples them densely with the IK, keyframes
// them for the daemon's interpolation, plans entry/exit sequences, and writes C++ table sources.
//
// Two stages so that regeneration is cheap and exact: `select` runs the search (configuration
// table, path evaluation, spin search) and records each chosen gait's defining inputs in a small
// JSON selection file; `generate` rebuilds every trajectory from that file and the robot
// description alone, so a test can regenerate the committed sources and diff them.
// Frames: W = floor frame of the grid (z up, floor z = 0), the home stance's base above its origin.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "gait/search/config_table.h"
#include "gait/search/grid.h"
#include "gait/search/path_eval.h"

namespace crawl6::tools::tablegen {

namespace search = crawl6::gait::search;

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
  bool spin = false;
  search::GaitSequence sequence{};
  search::Vec2 step_m{};     // crawling: body displacement per cycle (W)
  double beta_rad = 0.0;     // spinning: rotation per step about spin_centre_m
  search::Vec2 spin_centre_m{};
  std::array<search::Vec2, search::kFeet> initial_feet_m{};  // transition point 0, foot 1 first (W)
  double lift_height_m = 0.03;
  // Lift-off slide per foot (search::CycleMotion::lift_slide_m), W; zero = straight up.
  std::array<search::Vec2, search::kFeet> lift_slide_m{};
  double default_period_s = 20.0;
  double min_period_s = 8.0;
  double max_period_s = 60.0;
  // routes[k]: home stance -> transition point k (moved rigidly so foot 1 is where it is at home:
  // motor angles do not change under a rigid move on a flat floor). Entry = routes[0]; the exit
  // from transition point k = routes[k] played backwards. Empty = none found (the daemon then walks
  // on to the next transition point that has an exit). Grid routes where the layout is on the
  // grid, else direct_route (spins, and grid layouts the grid routes cannot reach).
  std::array<Route, 4> routes;
  // From the search, for the record (not needed to regenerate).
  double avg_margin_m = 0.0;
  double min_margin_m = 0.0;
};

// How the swing feet of the gait move (input of search::evaluate_cycle).
search::CycleMotion motion_of(const GaitSpec& g);

struct Selection {
  int format_version = 1;
  std::string robot_hash;
  // Contact points of the home stance on the grid (its centre configuration). The design's
  // standing feet are rounded to 1 um, so this stance's IK differs from the standing pose by a
  // few micro-radians; routes start here so that they end exactly on the gaits' stances.
  std::array<search::Vec2, search::kFeet> home_feet_m{};
  std::vector<GaitSpec> gaits;
};

// What `select` searches for: a name and the gait/step (or spin direction) to look at.
struct GaitRequest {
  std::string name, description;
  bool spin = false;
  std::string sequence;        // "1342"
  search::StepVector step{};   // crawling, grid steps
  double beta_deg = 0.0;       // spinning, per step (sign = direction)
  bool lift_slides = false;    // spinning: slide feet before lifting (search::choose_lift_slides)
};
std::vector<GaitRequest> default_requests();

// Generation parameters. Changing any of them changes the search hash of the output.
struct GenerateOptions {
  int dense_samples_per_part = 120;   // IK samples per third of a step: the "dense" trajectory
  double max_interp_error_deg = 0.01; // keyframe spacing must keep the daemon within this
  double move_duration_s = 5.0;       // one foot move of an entry/exit sequence at time scale 1
  double min_sequence_margin_m = 0.0; // entry/exit: CoM never outside the support triangle
  double route_edge_margin_m = 0.0005; // entry/exit routes: margin at each lift-off and touch-down
  // Spins: a foot whose lift-off margin is below the target slides up to max_lift_slide_m first
  // (search::choose_lift_slides). 4 mm / 35 mm turned the anticlockwise spin most in crawl6-sim
  // of the targets and limits tried (docs/measurements.md).
  double lift_slide_target_m = 0.004;
  double max_lift_slide_m = 0.035;
};

// Runs path evaluation / spin search per request and keeps the best feasible path (by average
// margin). A request without a feasible path is left out and reported in *notes.
Selection select_gaits(const gait::Kinematics& kin, const search::ConfigTable& table,
                       const std::vector<GaitRequest>& requests, int k, int threads,
                       const GenerateOptions& opt, std::vector<std::string>* notes);

// Fewest foot moves on the configuration grid from the home configuration (grid centre) to
// `target` (grid index): every intermediate configuration feasible, the CoM inside the support
// triangle of the moving foot by edge_margin_m at lift-off and touch-down (the home configuration,
// whose CoM lies on both diagonals by symmetry, only needs >= 0), and every swing verified by IK
// sampling with margin >= swing_margin_m. Empty route + *failure when there is none.
Route grid_route(const gait::Kinematics& kin, const search::ConfigTable& t, uint32_t target, double lift_height_m,
                 int samples_per_part, double edge_margin_m, double swing_margin_m, std::string* failure);

// Off the grid (spins, or a grid target without a grid route): from the home stance `home_feet_m`
// to `target_feet_m`, placed rigidly with the least foot travel, by the fewest single foot moves
// among places per foot {home, target, half way, 15 mm beside home or the target}: each stance
// feasible, the CoM inside the support triangle of the moving foot by edge_margin_m at lift-off
// and touch-down (at home >= 0), every swing verified by IK sampling with margin >= swing_margin_m.
// Empty + *failure when there is none.
Route direct_route(const gait::Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home_feet_m,
                   const std::array<search::Vec2, search::kFeet>& target_feet_m, double lift_height_m,
                   int samples_per_part, double edge_margin_m, double swing_margin_m, std::string* failure);

// The stance of four contact points on the floor (IK), or throws naming `what`.
gait::IkResult stance_of(const gait::Kinematics& kin, const std::array<search::Vec2, search::kFeet>& feet_m,
                         const std::string& what);

// Grid index of a four-feet layout moved rigidly so that foot 1 sits at the grid's foot 1, or
// kNoConfig when it does not land on grid points.
uint32_t layout_index(const search::GridDefinition& g, const std::array<search::Vec2, search::kFeet>& feet_m);

std::string selection_to_json(const Selection& s);
// Throws std::runtime_error naming source and field.
Selection selection_from_json(const std::string& text, const std::string& source);

struct KeyframeChoice {
  std::size_t keyframes = 0;
  double max_error_deg = 0.0;   // daemon interpolation vs the dense IK trajectory
  std::size_t dense_samples = 0;
};

using Pose6 = std::array<double, 6>;

struct GeneratedSequence {
  std::string name;
  std::vector<Pose6> poses;
  double segment_s = 0.0;
  KeyframeChoice keys;
  std::vector<int> foot_order;  // 1-based feet in the order they move
  double min_margin_m = 0.0;
};

struct GeneratedGait {
  GaitSpec spec;
  std::vector<Pose6> keyframes;
  KeyframeChoice keys;
  std::array<std::size_t, 4> transition_keyframe{};
  double closure_error_rad = 0.0;
  double avg_margin_m = 0.0, min_margin_m = 0.0;
  // Body displacement per cycle (the table's step_m): crawling = spec.step_m (W); spinning = how
  // far the base moves when the stance turns by beta (one cycle) about the spin centre, in the base
  // frame at TP0 (zero when the centre is under the base).
  search::Vec2 cycle_step_m{};
  GeneratedSequence entry;
  std::array<GeneratedSequence, 4> exit;
};

struct GeneratedSet {
  std::string robot_hash, search_hash, robot_source, selection_source;
  Pose6 stand{};
  Pose6 min_angle_rad{}, max_angle_rad{};  // the description's joint limits
  std::vector<GeneratedGait> gaits;
};

// Builds every gait of the selection. Throws std::runtime_error naming the gait and what failed
// (path no longer feasible, no stable entry order, keyframe budget exceeded, ...).
GeneratedSet generate(const gait::Kinematics& kin, const Selection& sel, const GenerateOptions& opt,
                      const std::string& robot_source, const std::string& selection_source,
                      const std::string& selection_text);

// The C++ source of the set (defines crawl6::tables::builtin_table_set()).
std::string emit_cpp(const GeneratedSet& set);

// Plays a route from `start` (uniform-time samples; every IK sample feasible, clear of self-collision,
// and the CoM inside the support triangle of the lifted foot by min_margin_m).
GeneratedSequence play_route(const gait::Kinematics& kin, const gait::IkResult& start, const Route& route,
                             double lift_height_m, int samples_per_part, double min_margin_m, std::string* failure);

}  // namespace crawl6::tools::tablegen
