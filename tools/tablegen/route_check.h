// What the route planners share: the IK replay that verifies a candidate route swing by swing, and
// the path read back from a breadth-first search. Internal to tools/tablegen.
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>
#include <set>
#include <utility>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "tools/tablegen/gait_spec.h"
#include "tools/tablegen/keyframes.h"

namespace crawl6::tools::tablegen {

// The home CoM lies on both diagonals by the design's 180-degree symmetry: margin 0, not negative,
// so a foot may lift at home with this much numerical slack.
constexpr double kHomeSlackM = 1e-6;
// How many times a planner bans the failing move and searches again before it gives up.
constexpr int kMaxRouteAttempts = 60;

struct Attempt {
  bool ok = false;
  std::string failure;
  double min_margin_m = std::numeric_limits<double>::infinity();
  std::vector<Pose6> samples;
};

// Plays the foot moves of `route` from `start`, every IK sample checked: feasible, clear of
// self-collision, and the CoM inside the support triangle of the lifted foot by min_margin_m.
// *failed_move = index of the move that failed. schedule: per move, the swing parameter (0, 1] of
// each IK sample, one sample a sample step (paced_schedule); nullptr = 3 m evenly spaced each.
Attempt simulate_route(const gait::Kinematics& kin, const gait::IkResult& start, const Route& route, double lift_m,
                       int m, double min_margin_m, std::size_t* failed_move = nullptr,
                       const std::vector<std::vector<double>>* schedule = nullptr);

// The states of a breadth-first search from start to goal, in order, from its parent links.
template <class State>
std::vector<State> path_from_parents(const std::vector<State>& parent, State start, State goal) {
  std::vector<State> nodes{goal};
  while (nodes.back() != start) nodes.push_back(parent[nodes.back()]);
  std::reverse(nodes.begin(), nodes.end());
  return nodes;
}

// Replays a planner's candidate route (nodes: the search states it passes, route: their moves);
// true when every swing holds. Otherwise bans the step whose swing failed, so the next search
// avoids it, and keeps the failure for the planner's message.
template <class State>
bool verify_or_ban(const gait::Kinematics& kin, const gait::IkResult& start, const Route& route,
                   const std::vector<State>& nodes, double lift_m, int m, double swing_margin_m,
                   std::set<std::pair<State, State>>* banned, std::string* last_failure) {
  std::size_t bad = 0;
  const Attempt sim = simulate_route(kin, start, route, lift_m, m, swing_margin_m, &bad);
  if (sim.ok) return true;
  *last_failure = sim.failure;
  banned->insert({nodes[bad], nodes[bad + 1]});
  return false;
}

}  // namespace crawl6::tools::tablegen
