// Entry/exit route planning: single foot moves from the home stance to a gait's transition point,
// each statically stable, on the configuration grid (routes_grid.cpp) or off it (routes_direct.cpp),
// and their replay as sequences of IK poses (routes_play.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "gait/search/config_table.h"
#include "gait/search/grid.h"
#include "tools/tablegen/gait_spec.h"
#include "tools/tablegen/keyframes.h"

namespace crawl6::tools::tablegen {

// Fewest foot moves on the configuration grid from the home configuration (grid centre) to
// `target` (grid index): every intermediate configuration feasible, the CoM inside the support
// triangle of the moving foot by edge_margin_m at lift-off and touch-down (the home configuration,
// whose CoM lies on both diagonals by symmetry, only needs >= 0), and every swing verified by IK
// sampling with margin >= swing_margin_m. Empty route + *failure when there is none.
Route grid_route(const gait::Kinematics& kin, const search::ConfigTable& t, uint32_t target, double lift_height_m,
                 int samples_per_part, double edge_margin_m, double swing_margin_m, std::string* failure);

// Off the grid (switches; routes where plan_routes finds no other): from the stance `home_feet_m`
// to `target_feet_m`, placed rigidly with the least foot travel, by the fewest single foot moves
// among places per foot {home, target, half way, 15 mm beside home or the target}: each stance
// feasible, the CoM inside the support triangle of the moving foot by edge_margin_m at lift-off
// and touch-down (at home >= 0), every swing verified by IK sampling with margin >= swing_margin_m.
// Empty + *failure when there is none.
// start_lift_margin_m: margin a foot needs to lift at the start stance (at home -kHomeSlackM, its
// CoM lies on both diagonals; elsewhere edge_margin_m).
Route direct_route(const gait::Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home_feet_m,
                   const std::array<search::Vec2, search::kFeet>& target_feet_m, double lift_height_m,
                   int samples_per_part, double edge_margin_m, double swing_margin_m, std::string* failure,
                   double start_lift_margin_m = -1e-6);

// The route of least paced duration (as paced_schedule times it: each move >= move_duration_s, no
// joint above max_sequence_rate_rad_s) from `home_feet_m` to `target_feet_m` placed as in
// direct_route, among more places per foot: home, target, a quarter, half and three quarters of
// the way, and 15 and 30 mm (wide: also 45 mm) beside home, the half-way point or the target
// along x and y. A* over single foot moves, each move's time estimated from its stances' joint
// angles; the same stability checks as direct_route (opt.route_edge_margin_m,
// opt.min_sequence_margin_m), lifting at home with -kHomeSlackM. Empty + *failure when there is
// none. The wide search has 7x the stances (tens of seconds a route).
Route timed_route(const gait::Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home_feet_m,
                  const std::array<search::Vec2, search::kFeet>& target_feet_m, double lift_height_m,
                  int samples_per_part, const GenerateOptions& opt, std::string* failure, bool wide = false);

// timed_route's A* for a direct switch from a gait's transition point `from_feet_m` (where every
// lift-off needs opt.route_edge_margin_m) to `target_feet_m`, among direct_route's places per foot,
// a quarter and three quarters of the way, and (when given) `via_feet_m` placed rigidly on the
// start, e.g. the home stance.
Route timed_switch_route(const gait::Kinematics& kin, const std::array<search::Vec2, search::kFeet>& from_feet_m,
                         const std::array<search::Vec2, search::kFeet>& target_feet_m, double lift_height_m,
                         int samples_per_part, const GenerateOptions& opt, std::string* failure,
                         const std::array<search::Vec2, search::kFeet>* via_feet_m = nullptr);

// Seconds a route lasts at the sequences' pace (time scale 1) when replayed from `start` as
// generate does; < 0 + *failure when the replay fails.
double paced_duration_s(const gait::Kinematics& kin, const gait::IkResult& start, const Route& route,
                        double lift_height_m, const GenerateOptions& opt, std::string* failure);

// `moved` placed rigidly (rotation + translation in the floor plane) with the least squared
// distance to `onto`, foot by foot.
std::array<search::Vec2, 4> rigid_fit(const std::array<search::Vec2, 4>& onto, const std::array<search::Vec2, 4>& moved);

// The feet after `route` from `start_feet_m`.
std::array<search::Vec2, 4> feet_after(const std::array<search::Vec2, 4>& start_feet_m, const Route& route);

// `route` (which ends on from_layout_m, placed rigidly) and one move more: `foot` to where it stands
// in to_layout_m under the same rigid placement (e.g. a gait's step between transition points).
Route with_step(const Route& route, const std::array<search::Vec2, 4>& start_feet_m,
                const std::array<search::Vec2, 4>& from_layout_m, const std::array<search::Vec2, 4>& to_layout_m, int foot);

// Every move of `route` from `start_feet_m` lifts and lands with its foot's CoM margin >=
// edge_margin_m (the first lift-off >= start_lift_margin_m) in feasible stances; else false and
// *failure names the move.
bool edges_hold(const gait::Kinematics& kin, const std::array<search::Vec2, 4>& start_feet_m, const Route& route,
                double edge_margin_m, double start_lift_margin_m, std::string* failure);

// g->routes[k] for each transition point k: of the grid route (when `table` is given and the
// layout is one of its configurations), timed_route's (its wide search too where the best so far
// is longer than opt.route_goal_s), the route to the transition point before followed by the
// gait's step from there (its exit undoes that step first) and the route to the transition point
// after followed by that step undone (its exit takes the step first), the one whose paced
// duration is least; direct_route's where none of these exists. Every route's lift-offs and
// touch-downs keep opt.route_edge_margin_m, its swings opt.min_sequence_margin_m. Transition
// points left without a route get a line in *notes saying why.
void plan_routes(const gait::Kinematics& kin, const search::ConfigTable* table,
                 const std::array<search::Vec2, search::kFeet>& home_feet_m, const GenerateOptions& opt, GaitSpec* g,
                 std::vector<std::string>* notes);

// Feet (contact points, W) of gait g at its transition point k (k steps from initial_feet_m).
std::array<search::Vec2, search::kFeet> transition_layout(const GaitSpec& g, int k);

// Paced seconds of each transition point's route of g from the stance `home` (entry; its exit,
// the same poses reversed, lasts as long), kNoRouteS where it has none or its replay fails.
constexpr double kNoRouteS = 1e300;
std::array<double, 4> route_seconds(const gait::Kinematics& kin, const gait::IkResult& home, const GaitSpec& g,
                                    const GenerateOptions& opt);

// Direct switches between every ordered pair of the selection's gaits (Selection::switches): from
// each transition point of one, of direct_route's and timed_switch_route's routes to each transition
// point of the other (lift-off at the start stance needs opt.route_edge_margin_m too), the one of
// least paced duration, kept where it is quicker than the first gait's exit there and the second's
// quickest entry. Gaits without a quicker direct way get none; *notes says so.
// threads: planners run at once (the result does not depend on it). progress (when set) is
// called with the (from gait, transition point, to gait) tasks done so far, one call at a time.
using Progress = std::function<void(const char* what, std::size_t done, std::size_t total)>;
std::vector<SwitchSpec> plan_switches(const gait::Kinematics& kin, const Selection& sel, const GenerateOptions& opt,
                                      std::vector<std::string>* notes, int threads = 1, const Progress& progress = {});

// The stance of four contact points on the floor (IK), or throws naming `what`.
gait::IkResult stance_of(const gait::Kinematics& kin, const std::array<search::Vec2, search::kFeet>& feet_m,
                         const std::string& what);

// Grid index of a four-feet layout moved rigidly so that foot 1 sits at the grid's foot 1, or
// kNoConfig when it does not land on grid points.
uint32_t layout_index(const search::GridDefinition& g, const std::array<search::Vec2, search::kFeet>& feet_m);

// Plays a route from `start` (uniform-time samples; every IK sample feasible, clear of self-collision,
// and the CoM inside the support triangle of the lifted foot by min_margin_m). schedule: each
// move's samples as paced_schedule gives them; nullptr = 3 x samples_per_part evenly spaced a move.
GeneratedSequence play_route(const gait::Kinematics& kin, const gait::IkResult& start, const Route& route,
                             double lift_height_m, int samples_per_part, double min_margin_m, std::string* failure,
                             const std::vector<std::vector<double>>* schedule = nullptr);

// Per move of the even replay `dense` (3 x samples_per_part samples a move, as play_route without
// a schedule), the swing parameter of each sample when a sample lasts dt_s: every stretch of the
// move at its even pace (a move lasts at least 3 x samples_per_part x dt_s) or slower where a
// joint would turn faster than max_rate_rad_s, so only the fast stretches slow down.
std::vector<std::vector<double>> paced_schedule(const std::vector<Pose6>& dense, std::size_t moves,
                                                int samples_per_part, double dt_s, double max_rate_rad_s);

}  // namespace crawl6::tools::tablegen
