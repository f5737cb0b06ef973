// Shared helpers of the spin and arc tests: the reference robot's kinematics, a stance solved from
// four floor contact points, its base yaw, and a rotation written independently of CycleMotion.
#pragma once

#include <array>
#include <cmath>

#include "gait/kinematics.h"
#include "gait/search/config_eval.h"
#include "gait/search/path_eval.h"
#include "gait/search/stance_solver.h"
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

// The transition criterion of the grid's rotation trials, recomputed from scratch: turning the feet
// of layout f one by one (sequence seq) about c by angle, each of the three turned transitions is
// feasible, clear of self-collision, with the CoM in SP of the next foot.
inline bool turned_transitions_pass(std::array<Vec2, kFeet> f, const GaitSequence& seq, const Vec2& c, double angle) {
  const RobotDescription& d = kin().description();
  for (int k = 1; k < 4; ++k) {
    f[seq[k - 1] - 1] = turned(f[seq[k - 1] - 1], c, angle);
    const IkResult s = stance(f);
    if (!(s.feasible() && self_clearance(d, s.legs).ok && stability(d, s).sp[seq[k] - 1].contains_com)) return false;
  }
  return true;
}

// A complete n^6 configuration table of the reference robot (n = 3: 729 IK solves).
inline ConfigTable small_real_table(int n) {
  GridParams p;
  p.n = n;
  const GridDefinition g = make_grid(kin().description(), p);
  ConfigTable t = make_table(TableIdentity{kin().description().content_hash, g});
  EvalOptions eo;
  eo.threads = 1;
  evaluate_configs(&t, stance_solver_factory(kin()), eo);
  return t;
}

}  // namespace crawl6::gait::search::testing
