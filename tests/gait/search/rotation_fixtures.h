// Shared helpers of the spin and arc tests: the reference robot's kinematics, a stance solved from
// four floor contact points, its base yaw, and a rotation written independently of CycleMotion.
#pragma once

#include <array>
#include <cmath>

#include "gait/kinematics.h"
#include "gait/search/path_eval.h"
#include "gait/statics.h"
#include "tests/gait/gait_test_support.h"

namespace crawl6::gait::search::testing {

inline const Kinematics& kin() {
  static const Kinematics k(test::reference());
  return k;
}

inline IkResult stance(const std::array<Vec2, kFeet>& f) {
  std::array<Eigen::Vector2d, 4> xy;
  for (int i = 0; i < 4; ++i) xy[i] = {f[i].x, f[i].y};
  return kin().solve_stance(feet_on_floor(xy, kin().description().rod.foot_radius_m));
}

inline double yaw_rad(const IkResult& r) { return std::atan2(r.base.rotation(1, 0), r.base.rotation(0, 0)); }

// p turned by angle about c, anticlockwise for angle > 0 (x to y).
inline Vec2 turned(const Vec2& p, const Vec2& c, double angle) {
  const double dx = p.x - c.x, dy = p.y - c.y;
  return {c.x + dx * std::cos(angle) - dy * std::sin(angle), c.y + dx * std::sin(angle) + dy * std::cos(angle)};
}

}  // namespace crawl6::gait::search::testing
