// Entry/exit routes off the grid (spins, and grid layouts the grid routes cannot reach):
// breadth-first over single foot moves among a few places per foot, each verified swing by swing.
#include <cmath>
#include <set>
#include <utility>

#include "gait/statics.h"
#include "tools/tablegen/route_check.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

std::array<search::Vec2, 4> rigid_fit(const std::array<search::Vec2, 4>& onto, const std::array<search::Vec2, 4>& moved) {
  // 2-D Procrustes: centroids, then the rotation of least squared distance.
  search::Vec2 ch{0, 0}, ct{0, 0};
  for (int f = 0; f < 4; ++f) {
    ch = {ch.x + onto[f].x / 4, ch.y + onto[f].y / 4};
    ct = {ct.x + moved[f].x / 4, ct.y + moved[f].y / 4};
  }
  double sxx = 0, sxy = 0;
  for (int f = 0; f < 4; ++f) {
    const double ax = moved[f].x - ct.x, ay = moved[f].y - ct.y, bx = onto[f].x - ch.x, by = onto[f].y - ch.y;
    sxx += ax * bx + ay * by;
    sxy += ax * by - ay * bx;
  }
  const double th = std::atan2(sxy, sxx), c = std::cos(th), sn = std::sin(th);
  std::array<search::Vec2, 4> out;
  for (int f = 0; f < 4; ++f) {
    const double ax = moved[f].x - ct.x, ay = moved[f].y - ct.y;
    out[f] = {ch.x + c * ax - sn * ay, ch.y + sn * ax + c * ay};
  }
  return out;
}

Route direct_route(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home,
                   const std::array<search::Vec2, search::kFeet>& target_in, double lift_m, int m, double edge_margin_m,
                   double swing_margin_m, std::string* failure, double start_lift_margin_m) {
  const auto fail = [&](const std::string& why) {
    if (failure) *failure = why;
    return Route{};
  };
  // Place the target where it needs the least foot travel: a rigid move on a flat floor keeps
  // the motor angles, so the route still ends on the gait's pose.
  const std::array<search::Vec2, 4> target = rigid_fit(home, target_in);
  // Each foot may stand at home, at its target, half way, or a step of kAside beside home or the
  // target: the helper places let the CoM be shifted before a foot that could not lift yet.
  constexpr double kAside = 0.015;
  constexpr int kPlaces = 11;
  std::array<std::array<search::Vec2, kPlaces>, 4> place;
  for (int f = 0; f < 4; ++f) {
    const search::Vec2 h = home[f], t = target[f];
    place[f] = {h, t, search::Vec2{(h.x + t.x) / 2, (h.y + t.y) / 2}, search::Vec2{h.x + kAside, h.y}, search::Vec2{h.x - kAside, h.y},
                search::Vec2{h.x, h.y + kAside}, search::Vec2{h.x, h.y - kAside}, search::Vec2{t.x + kAside, t.y},
                search::Vec2{t.x - kAside, t.y}, search::Vec2{t.x, t.y + kAside}, search::Vec2{t.x, t.y - kAside}};
  }
  const int states = kPlaces * kPlaces * kPlaces * kPlaces;
  const auto digit = [](int s, int f) {
    for (int i = 0; i < f; ++i) s /= kPlaces;
    return s % kPlaces;
  };
  const auto with = [&](int s, int f, int p) {
    int w = 1;
    for (int i = 0; i < f; ++i) w *= kPlaces;
    return s + (p - digit(s, f)) * w;
  };
  const auto feet_of = [&](int s) {
    std::array<search::Vec2, 4> fe;
    for (int f = 0; f < 4; ++f) fe[f] = place[f][digit(s, f)];
    return fe;
  };
  // Stances solved once per state: feasible (IK, limits, clearance) and the four SP margins.
  struct Info {
    int8_t known = 0, ok = 0;
    std::array<float, 4> margin{};
  };
  std::vector<Info> info(states);
  const gait::RobotDescription& d = kin.description();
  const auto stance_info = [&](int s) -> const Info& {
    Info& in = info[s];
    if (in.known) return in;
    in.known = 1;
    const auto fe = feet_of(s);
    std::array<Eigen::Vector2d, 4> xy;
    for (int f = 0; f < 4; ++f) xy[f] = {fe[f].x, fe[f].y};
    const IkResult r = kin.solve_stance(gait::feet_on_floor(xy, d.rod.foot_radius_m));
    in.ok = r.feasible() && gait::self_clearance(d, r.legs).ok;
    if (in.ok) {
      const gait::StabilityReport st = gait::stability(d, r);
      for (int f = 0; f < 4; ++f) in.margin[f] = static_cast<float>(st.sp[f].margin_m);
    }
    return in;
  };
  const int start_state = 0, goal = with(with(with(with(0, 0, 1), 1, 1), 2, 1), 3, 1);
  if (!stance_info(goal).ok) return fail("the target stance is not feasible (IK, limits or clearance)");
  const IkResult start = stance_of(kin, home, "the home stance");
  std::set<std::pair<int, int>> banned;
  std::string last_failure;
  for (int attempt = 0; attempt < kMaxRouteAttempts; ++attempt) {
    // Breadth-first over single foot moves: fewest moves, fixed neighbour order (deterministic).
    std::vector<int> parent(states, -1);
    std::vector<uint8_t> seen(states, 0);
    std::vector<int> queue{start_state};
    seen[start_state] = 1;
    for (std::size_t qi = 0; qi < queue.size() && !seen[goal]; ++qi) {
      const int s = queue[qi];
      const Info here = stance_info(s);
      for (int f = 0; f < 4; ++f) {
        if (here.margin[f] < (s == start_state ? start_lift_margin_m : edge_margin_m)) continue;  // f cannot lift
        for (int p = 0; p < kPlaces; ++p) {
          const int n = with(s, f, p);
          if (n == s || seen[n] || banned.count({s, n})) continue;
          const Info& there = stance_info(n);
          if (!there.ok || there.margin[f] < edge_margin_m) continue;  // f cannot land there stably
          seen[n] = 1;
          parent[n] = s;
          queue.push_back(n);
        }
      }
    }
    if (!seen[goal])
      return fail("no stable sequence of single foot moves" + (last_failure.empty() ? "" : " (last swing failure: " + last_failure + ")"));
    const std::vector<int> nodes = path_from_parents(parent, start_state, goal);
    Route route;
    for (std::size_t k = 1; k < nodes.size(); ++k)
      for (int f = 0; f < 4; ++f)
        if (digit(nodes[k], f) != digit(nodes[k - 1], f)) route.push_back({f + 1, place[f][digit(nodes[k], f)]});
    if (verify_or_ban(kin, start, route, nodes, lift_m, m, swing_margin_m, &banned, &last_failure)) return route;
  }
  return fail("no verified route after " + std::to_string(kMaxRouteAttempts) + " tries (last swing failure: " + last_failure + ")");
}

}  // namespace crawl6::tools::tablegen
