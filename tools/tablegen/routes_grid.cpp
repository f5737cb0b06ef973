// Entry/exit routes on the configuration grid: breadth-first over single foot moves between
// feasible grid configurations, each candidate verified swing by swing.
#include <cmath>
#include <set>
#include <utility>

#include "tools/tablegen/route_check.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

uint32_t layout_index(const search::GridDefinition& g, const std::array<search::Vec2, search::kFeet>& feet) {
  const double sx = g.foot1_xy_m.x - feet[0].x, sy = g.foot1_xy_m.y - feet[0].y;
  search::GridCoords c{};
  for (int f = 1; f < 4; ++f) {
    const double ix = (feet[f].x + sx - g.origin_m[f - 1].x) / g.spacing_m;
    const double iy = (feet[f].y + sy - g.origin_m[f - 1].y) / g.spacing_m;
    const double rx = std::round(ix), ry = std::round(iy);
    if (std::fabs(ix - rx) > 1e-6 || std::fabs(iy - ry) > 1e-6 || rx < 0 || ry < 0 || rx >= g.n || ry >= g.n)
      return search::kNoConfig;
    c[2 * (f - 1)] = static_cast<int>(rx);
    c[2 * (f - 1) + 1] = static_cast<int>(ry);
  }
  return search::config_index(c, g.n);
}

Route grid_route(const Kinematics& kin, const search::ConfigTable& t, uint32_t target, double lift_m, int m,
                 double edge_margin_m, double swing_margin_m, std::string* failure) {
  const search::GridDefinition& g = t.id.grid;
  const int n = g.n;
  const auto fail = [&](const std::string& why) {
    if (failure) *failure = why;
    return Route{};
  };
  if (n % 2 == 0) return fail("the grid needs an odd n so that the home configuration is a grid point");
  search::GridCoords centre;
  centre.fill(n / 2);
  const uint32_t home = search::config_index(centre, n);
  if (!t.records[home].has(search::kFeasible)) return fail("the home configuration is not feasible on the grid");
  if (target >= t.records.size() || !t.records[target].has(search::kFeasible))
    return fail("the target configuration is not a feasible grid configuration");
  const IkResult start = stance_of(kin, g.feet_xy_m(centre), "the grid's home configuration");
  std::set<std::pair<uint32_t, uint32_t>> banned;
  std::string last_failure;
  for (int attempt = 0; attempt < kMaxRouteAttempts; ++attempt) {
    // Breadth-first: fewest moves; neighbours in a fixed order, so the route is deterministic.
    std::vector<uint32_t> parent(t.records.size(), search::kNoConfig);
    std::vector<uint8_t> seen(t.records.size(), 0);
    std::vector<uint32_t> queue{home};
    seen[home] = 1;
    for (std::size_t qi = 0; qi < queue.size() && !seen[target]; ++qi) {
      const uint32_t i = queue[qi];
      const search::ConfigRecord& ri = t.records[i];
      const search::GridCoords ci = search::grid_coords(i, n);
      const auto visit = [&](const search::GridCoords& cj, int f) {
        const uint32_t j = search::config_index(cj, n);
        if (seen[j] || !t.records[j].has(search::kFeasible)) return;
        if (t.records[j].margin_m[f - 1] < edge_margin_m || banned.count({i, j})) return;
        seen[j] = 1;
        parent[j] = i;
        queue.push_back(j);
      };
      // Foot 1 is the grid's anchor: moving it by d is the same layout as moving feet 2-4 by -d.
      if (ri.margin_m[0] >= (i == home ? -kHomeSlackM : edge_margin_m)) {
        for (int dx = -(n - 1); dx <= n - 1; ++dx)
          for (int dy = -(n - 1); dy <= n - 1; ++dy) {
            if (dx == 0 && dy == 0) continue;
            search::GridCoords cj = ci;
            bool inside = true;
            for (int f = 0; f < 3; ++f) {
              cj[2 * f] -= dx;
              cj[2 * f + 1] -= dy;
              inside = inside && cj[2 * f] >= 0 && cj[2 * f] < n && cj[2 * f + 1] >= 0 && cj[2 * f + 1] < n;
            }
            if (inside) visit(cj, 1);
          }
      }
      for (int f = 2; f <= 4; ++f) {
        if (ri.margin_m[f - 1] < (i == home ? -kHomeSlackM : edge_margin_m)) continue;
        for (int ix = 0; ix < n; ++ix)
          for (int iy = 0; iy < n; ++iy) {
            search::GridCoords cj = ci;
            cj[2 * (f - 2)] = ix;
            cj[2 * (f - 2) + 1] = iy;
            if (cj != ci) visit(cj, f);
          }
      }
    }
    if (!seen[target])
      return fail("no route of stable foot moves on the grid" + (last_failure.empty() ? "" : " (last swing failure: " + last_failure + ")"));
    const std::vector<uint32_t> nodes = path_from_parents(parent, home, target);
    // Grid coordinates are relative to foot 1 at its grid point; after a foot-1 move the world
    // frame is offset by that move.
    Route route;
    search::Vec2 offset{0.0, 0.0};
    for (std::size_t k = 1; k < nodes.size(); ++k) {
      const search::GridCoords a = search::grid_coords(nodes[k - 1], n), b = search::grid_coords(nodes[k], n);
      int changed = 0, foot = 0;
      for (int f = 2; f <= 4; ++f)
        if (a[2 * (f - 2)] != b[2 * (f - 2)] || a[2 * (f - 2) + 1] != b[2 * (f - 2) + 1]) {
          ++changed;
          foot = f;
        }
      if (changed == 1) {
        const search::Vec2 p = g.feet_xy_m(b)[foot - 1];
        route.push_back({foot, {p.x + offset.x, p.y + offset.y}});
      } else {
        offset.x -= (b[0] - a[0]) * g.spacing_m;
        offset.y -= (b[1] - a[1]) * g.spacing_m;
        route.push_back({1, {g.foot1_xy_m.x + offset.x, g.foot1_xy_m.y + offset.y}});
      }
    }
    if (verify_or_ban(kin, start, route, nodes, lift_m, m, swing_margin_m, &banned, &last_failure)) return route;
  }
  return fail("no verified route after " + std::to_string(kMaxRouteAttempts) + " tries (last swing failure: " + last_failure + ")");
}

}  // namespace crawl6::tools::tablegen
