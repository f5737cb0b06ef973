// Entry/exit routes off the grid (spins, and grid layouts the grid routes cannot reach):
// breadth-first over single foot moves among a few places per foot, each verified swing by swing.
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <set>
#include <tuple>
#include <utility>

#include "gait/statics.h"
#include "tools/tablegen/route_check.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

namespace {

// The rigid motion (rotation c, sn; translation t) of least squared distance from `moved` onto `onto`.
struct Rigid {
  double c = 1, sn = 0;
  search::Vec2 from_centre{}, to_centre{};
  search::Vec2 operator()(const search::Vec2& p) const {
    const double ax = p.x - from_centre.x, ay = p.y - from_centre.y;
    return {to_centre.x + c * ax - sn * ay, to_centre.y + sn * ax + c * ay};
  }
};

Rigid rigid_of(const std::array<search::Vec2, 4>& onto, const std::array<search::Vec2, 4>& moved) {
  // 2-D Procrustes: centroids, then the rotation of least squared distance.
  Rigid r;
  for (int f = 0; f < 4; ++f) {
    r.to_centre = {r.to_centre.x + onto[f].x / 4, r.to_centre.y + onto[f].y / 4};
    r.from_centre = {r.from_centre.x + moved[f].x / 4, r.from_centre.y + moved[f].y / 4};
  }
  double sxx = 0, sxy = 0;
  for (int f = 0; f < 4; ++f) {
    const double ax = moved[f].x - r.from_centre.x, ay = moved[f].y - r.from_centre.y;
    const double bx = onto[f].x - r.to_centre.x, by = onto[f].y - r.to_centre.y;
    sxx += ax * bx + ay * by;
    sxy += ax * by - ay * bx;
  }
  const double th = std::atan2(sxy, sxx);
  r.c = std::cos(th);
  r.sn = std::sin(th);
  return r;
}

}  // namespace

std::array<search::Vec2, 4> rigid_fit(const std::array<search::Vec2, 4>& onto, const std::array<search::Vec2, 4>& moved) {
  const Rigid r = rigid_of(onto, moved);
  std::array<search::Vec2, 4> out;
  for (int f = 0; f < 4; ++f) out[f] = r(moved[f]);
  return out;
}

std::array<search::Vec2, 4> feet_after(const std::array<search::Vec2, 4>& start_feet_m, const Route& route) {
  std::array<search::Vec2, 4> feet = start_feet_m;
  for (const FootMove& mv : route) feet[mv.foot - 1] = mv.to_m;
  return feet;
}

Route with_step(const Route& route, const std::array<search::Vec2, 4>& start_feet_m,
                const std::array<search::Vec2, 4>& from_layout_m, const std::array<search::Vec2, 4>& to_layout_m, int foot) {
  const Rigid at = rigid_of(feet_after(start_feet_m, route), from_layout_m);
  Route out = route;
  out.push_back({foot, at(to_layout_m[foot - 1])});
  return out;
}

bool edges_hold(const Kinematics& kin, const std::array<search::Vec2, 4>& start_feet_m, const Route& route,
                double edge_margin_m, double start_lift_margin_m, std::string* failure) {
  const gait::RobotDescription& d = kin.description();
  std::array<search::Vec2, 4> feet = start_feet_m;
  const auto margin = [&](int foot) {
    std::array<Eigen::Vector2d, 4> xy;
    for (int f = 0; f < 4; ++f) xy[f] = {feet[f].x, feet[f].y};
    const IkResult r = kin.solve_stance(gait::feet_on_floor(xy, d.rod.foot_radius_m));
    if (!r.feasible() || !gait::self_clearance(d, r.legs).ok) return -std::numeric_limits<double>::infinity();
    return gait::stability(d, r).sp[foot - 1].margin_m;
  };
  for (std::size_t k = 0; k < route.size(); ++k) {
    const int foot = route[k].foot;
    const double lift = margin(foot);
    feet[foot - 1] = route[k].to_m;
    const double land = margin(foot);
    if (lift < (k == 0 ? start_lift_margin_m : edge_margin_m) || land < edge_margin_m) {
      if (failure)
        *failure = "move " + std::to_string(k + 1) + " (foot " + std::to_string(foot) + "): margin " +
                   std::to_string(lift * 1e3) + " mm at lift-off, " + std::to_string(land * 1e3) + " mm at touch-down";
      return false;
    }
  }
  return true;
}

namespace {

// Where each foot may stand (index 0 = home, 1 = target) and what a move costs. Unit costs make
// the search breadth-first (fewest moves); timed costs estimate each move's paced duration.
struct PlaceSearch {
  std::vector<std::array<search::Vec2, 4>> place;  // place[p][f]
  bool timed = false;
  double min_move_s = 0.0, max_rate_rad_s = 1.0;
};

// Single foot moves among `ps.place` from home to target (both already placed), the cheapest by
// ps's cost, each stance feasible, every lift-off and touch-down stable, every swing IK-verified.
// Dijkstra keyed by (cost, discovery order): with unit costs exactly the breadth-first search.
Route search_places(const Kinematics& kin, const std::array<search::Vec2, 4>& home, const PlaceSearch& ps, double lift_m,
                    int m, double edge_margin_m, double swing_margin_m, std::string* failure, double start_lift_margin_m) {
  const auto fail = [&](const std::string& why) {
    if (failure) *failure = why;
    return Route{};
  };
  const int places = static_cast<int>(ps.place.size());
  int states = 1;
  for (int f = 0; f < 4; ++f) states *= places;
  const auto digit = [&](int s, int f) {
    for (int i = 0; i < f; ++i) s /= places;
    return s % places;
  };
  const auto with = [&](int s, int f, int p) {
    int w = 1;
    for (int i = 0; i < f; ++i) w *= places;
    return s + (p - digit(s, f)) * w;
  };
  const auto feet_of = [&](int s) {
    std::array<search::Vec2, 4> fe;
    for (int f = 0; f < 4; ++f) fe[f] = ps.place[digit(s, f)][f];
    return fe;
  };
  // Stances solved once per state: feasible (IK, limits, clearance), the four SP margins, angles.
  struct Info {
    int8_t known = 0, ok = 0;
    std::array<float, 4> margin{};
    std::array<float, 6> q{};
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
      for (int j = 0; j < 6; ++j) in.q[j] = static_cast<float>(r.q_rad[j]);
    }
    return in;
  };
  const auto cost = [&](const Info& a, const Info& b) {
    if (!ps.timed) return 1.0;
    float dq = 0;
    for (int j = 0; j < 6; ++j) dq = std::max(dq, std::fabs(a.q[j] - b.q[j]));
    // The moved foot's traverse fills the middle third of the move; paced_schedule slows only the
    // stretches faster than the rate, so lift and touch-down keep their share and the traverse
    // lasts about as long as its largest joint change dq takes at the rate.
    return (2.0 / 3.0) * ps.min_move_s + std::max(ps.min_move_s / 3.0, static_cast<double>(dq) / ps.max_rate_rad_s);
  };
  // A* for the timed search: every foot not yet at its target needs a move of >= min_move_s (a
  // consistent bound, so the first route popped is the cheapest); none for the breadth-first one.
  const auto to_go = [&](int s) {
    if (!ps.timed) return 0.0;
    int off = 0;
    for (int f = 0; f < 4; ++f) off += digit(s, f) != 1;
    return off * ps.min_move_s;
  };
  const int start_state = 0, goal = with(with(with(with(0, 0, 1), 1, 1), 2, 1), 3, 1);
  if (!stance_info(goal).ok) return fail("the target stance is not feasible (IK, limits or clearance)");
  const IkResult start = stance_of(kin, home, "the home stance");
  std::set<std::pair<int, int>> banned;
  std::string last_failure;
  using Key = std::tuple<double, long, int>;  // cost so far + to go, discovery order, state
  for (int attempt = 0; attempt < kMaxRouteAttempts; ++attempt) {
    std::vector<int> parent(states, -1);
    std::vector<double> dist(states, std::numeric_limits<double>::infinity());
    std::vector<uint8_t> done(states, 0);
    std::priority_queue<Key, std::vector<Key>, std::greater<Key>> open;
    long order = 0;
    dist[start_state] = 0;
    open.push({to_go(start_state), order++, start_state});
    while (!open.empty() && !done[goal]) {
      const int s = std::get<2>(open.top());
      open.pop();
      if (done[s]) continue;
      done[s] = 1;
      const Info here = stance_info(s);
      for (int f = 0; f < 4; ++f) {
        if (here.margin[f] < (s == start_state ? start_lift_margin_m : edge_margin_m)) continue;  // f cannot lift
        for (int p = 0; p < places; ++p) {
          const int n = with(s, f, p);
          if (n == s || done[n] || banned.count({s, n})) continue;
          const Info& there = stance_info(n);
          if (!there.ok || there.margin[f] < edge_margin_m) continue;  // f cannot land there stably
          const double dn = dist[s] + cost(here, there);
          if (dn >= dist[n]) continue;
          dist[n] = dn;
          parent[n] = s;
          open.push({dn + to_go(n), order++, n});
        }
      }
    }
    if (!done[goal])
      return fail("no stable sequence of single foot moves" + (last_failure.empty() ? "" : " (last swing failure: " + last_failure + ")"));
    const std::vector<int> nodes = path_from_parents(parent, start_state, goal);
    Route route;
    for (std::size_t k = 1; k < nodes.size(); ++k)
      for (int f = 0; f < 4; ++f)
        if (digit(nodes[k], f) != digit(nodes[k - 1], f)) route.push_back({f + 1, ps.place[digit(nodes[k], f)][f]});
    if (verify_or_ban(kin, start, route, nodes, lift_m, m, swing_margin_m, &banned, &last_failure)) return route;
  }
  return fail("no verified route after " + std::to_string(kMaxRouteAttempts) + " tries (last swing failure: " + last_failure + ")");
}

// Per foot: home, target, then `fractions` of the way between them, then a step of each `aside`
// beside each of `around` (fractions of the way: 0 = home, 1 = target) along +x, -x, +y, -y.
PlaceSearch places_between(const std::array<search::Vec2, 4>& home, const std::array<search::Vec2, 4>& target,
                           const std::vector<double>& fractions, const std::vector<double>& around,
                           const std::vector<double>& aside_m) {
  PlaceSearch ps;
  const auto at = [&](double u) {
    std::array<search::Vec2, 4> out;
    for (int f = 0; f < 4; ++f)
      out[f] = {home[f].x + u * (target[f].x - home[f].x), home[f].y + u * (target[f].y - home[f].y)};
    return out;
  };
  ps.place.push_back(home);
  ps.place.push_back(target);
  for (double u : fractions) ps.place.push_back(at(u));
  for (double u : around) {
    const std::array<search::Vec2, 4> c = at(u);
    for (double a : aside_m)
      for (const search::Vec2 dir : {search::Vec2{1, 0}, search::Vec2{-1, 0}, search::Vec2{0, 1}, search::Vec2{0, -1}}) {
        std::array<search::Vec2, 4> p;
        for (int f = 0; f < 4; ++f) p[f] = {c[f].x + a * dir.x, c[f].y + a * dir.y};
        ps.place.push_back(p);
      }
  }
  return ps;
}

// `ps` with timed costs at the sequences' pace (opt.move_duration_s, max_sequence_rate_rad_s).
PlaceSearch timed(PlaceSearch ps, const GenerateOptions& opt) {
  ps.timed = true;
  ps.min_move_s = opt.move_duration_s;
  ps.max_rate_rad_s = opt.max_sequence_rate_rad_s;
  return ps;
}

}  // namespace

Route direct_route(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home,
                   const std::array<search::Vec2, search::kFeet>& target_in, double lift_m, int m, double edge_margin_m,
                   double swing_margin_m, std::string* failure, double start_lift_margin_m) {
  // Place the target where it needs the least foot travel: a rigid move on a flat floor keeps
  // the motor angles, so the route still ends on the gait's pose. Each foot may stand at home, at
  // its target, half way, or a step of 15 mm beside home or the target: the helper places let
  // the CoM be shifted before a foot that could not lift yet.
  const PlaceSearch ps = places_between(home, rigid_fit(home, target_in), {0.5}, {0.0, 1.0}, {0.015});
  return search_places(kin, home, ps, lift_m, m, edge_margin_m, swing_margin_m, failure, start_lift_margin_m);
}

Route timed_route(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home,
                  const std::array<search::Vec2, search::kFeet>& target_in, double lift_m, int m,
                  const GenerateOptions& opt, std::string* failure, bool wide) {
  std::vector<double> aside_m{0.015, 0.03};
  if (wide) aside_m.push_back(0.045);
  const PlaceSearch ps =
      timed(places_between(home, rigid_fit(home, target_in), {0.25, 0.5, 0.75}, {0.0, 0.5, 1.0}, aside_m), opt);
  return search_places(kin, home, ps, lift_m, m, opt.route_edge_margin_m, opt.min_sequence_margin_m, failure, -kHomeSlackM);
}

Route timed_switch_route(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& from,
                         const std::array<search::Vec2, search::kFeet>& target_in, double lift_m, int m,
                         const GenerateOptions& opt, std::string* failure,
                         const std::array<search::Vec2, search::kFeet>* via_feet_m) {
  // direct_route's places and a quarter and three quarters of the way: 13 places a foot against
  // timed_route's 29, since a selection has hundreds of switches to plan and only dozens of exits.
  PlaceSearch ps = places_between(from, rigid_fit(from, target_in), {0.25, 0.5, 0.75}, {0.0, 1.0}, {0.015});
  // The home stance's places: a foot may pass where the way through the stand pose puts it
  // without the other three going there too.
  if (via_feet_m) ps.place.push_back(rigid_fit(from, *via_feet_m));
  return search_places(kin, from, timed(std::move(ps), opt), lift_m, m, opt.route_edge_margin_m,
                       opt.min_sequence_margin_m, failure, opt.route_edge_margin_m);
}

}  // namespace crawl6::tools::tablegen
