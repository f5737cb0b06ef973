// Tests of gait/search/robustness: the triangle placement on a hand-built tilted case with a known
// answer, the nominal margin agreeing with the path evaluation's, the sensitivities against central
// differences of the full re-evaluation (forward kinematics at q +- h), the linearised +-1 deg bound
// against all 64 corners of the error box, the lift-off margins against transition_margins, and the
// ranking's keys.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "gait/kinematics.h"
#include "gait/search/path_eval.h"
#include "gait/search/robustness.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const crawl6::gait::Kinematics& kin() {
  static const crawl6::gait::Kinematics k(crawl6::gait::test::reference());
  return k;
}

// The known crawl of test_search_path: [1,3,4,2], 4 grid steps forward, 5 samples per part.
const PathResult& crawl() {
  static const PathResult r = [] {
    const GridDefinition g = make_grid(kin().description(), GridParams{});
    CycleMotion m;
    m.step_m = {4 * g.spacing_m, 0.0};
    PathOptions o;
    o.samples_per_part = 5;
    return evaluate_cycle(kin(), g.feet_xy_m(GridCoords{8, 8, 6, 8, 5, 6}), GaitSequence{1, 3, 4, 2}, m, o);
  }();
  return r;
}

void placed_margin_of_a_tilted_triangle(void**) {
  // Feet (0,0,0), (a,0,0), (0,a,t) in B: the plane is tilted by theta = atan(t/a) about x. In the
  // plane, e1 = x, e2 = (0, cos, sin): the triangle is (0,0), (a,0), (0, a/cos), and a CoM at
  // (x, y, H) projects to (x, y cos + H sin) -- the tilt shifts it by H sin(theta) toward the
  // raised foot.
  const double a = 0.2, t = 0.02, th = std::atan(t / a), c = std::cos(th), s = std::sin(th);
  const Vector3d com(0.05, 0.04, 0.1);
  const PlacedMargin p = placed_margin({Vector3d(0, 0, 0), Vector3d(a, 0, 0), Vector3d(0, a, t)}, com);
  const double y2 = com.y() * c + com.z() * s;
  assert_near(p.edge_m[0], y2, 1e-12);                                           // f0-f1: y = 0
  assert_near(p.edge_m[1], (a - com.x() - y2 * c) / std::sqrt(1 + c * c), 1e-12);  // hypotenuse
  assert_near(p.edge_m[2], com.x(), 1e-12);                                      // f2-f0: x = 0
  assert_near(p.margin_m, 0.0497519, 1e-7);  // = y2, the closest edge, by hand
  // Level (t = 0) the CoM height does not matter and the margin is y.
  assert_near(placed_margin({Vector3d(0, 0, 0), Vector3d(a, 0, 0), Vector3d(0, a, 0)}, com).margin_m, 0.04, 1e-12);
  // A rigid motion of everything (base tilted, not upside down) changes nothing.
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.3, Vector3d(0.2, -0.5, 1).normalized())).toRotationMatrix();
  const Vector3d o(0.3, -0.1, 0.05);
  const PlacedMargin q =
      placed_margin({o + r * Vector3d(0, 0, 0), o + r * Vector3d(a, 0, 0), o + r * Vector3d(0, a, t)}, o + r * com);
  assert_near(q.margin_m, p.margin_m, 1e-12);
  // Outside: minus the distance to the triangle.
  assert_near(placed_margin({Vector3d(0, 0, 0), Vector3d(a, 0, 0), Vector3d(0, a, 0)}, Vector3d(-0.03, -0.04, 0.1)).margin_m,
              -0.05, 1e-12);
}

void nominal_margin_is_the_path_evaluations(void**) {
  const PathResult& p = crawl();
  if (!p.feasible) fail_msg("infeasible: %s", p.failure.c_str());
  std::vector<SampleRobustness> per;
  const CycleRobustness c = evaluate_robustness(kin(), p, RobustnessOptions{}, &per);
  assert_true(c.evaluated);
  assert_int_equal(per.size(), p.samples.size());
  for (size_t i = 0; i < per.size(); ++i) assert_near(per[i].margin_m, p.samples[i].margin_m, 1e-9);
  assert_near(c.nominal_worst_margin_m, p.min_margin_m, 1e-9);
  assert_true(c.robust_worst_margin_m < c.nominal_worst_margin_m);
  // This crawl tips onto the landing foot before the crossing transitions (test_search_path).
  assert_true(c.tipping_fraction > 0 && c.tipping_fraction < 0.5);
  assert_true(c.robust_tipping_fraction >= c.tipping_fraction);
  // Lift-off margins are the thesis criterion at the four transitions.
  const TransitionMargins tm = transition_margins(kin(), p.initial_feet_m, p.gait, p.motion);
  assert_near(c.min_liftoff_margin_m, tm.lift_m, 1e-9);
  for (int k = 0; k < kFeet; ++k) assert_true(c.robust_liftoff_margin_m[k] < c.liftoff_margin_m[k]);
  std::printf("crawl [1,3,4,2]: worst margin %.2f mm nominal, %.2f mm under +-1 deg (servo %d), tipping %.0f%%/%.0f%%, "
              "lift-off >= %.2f / %.2f mm\n",
              c.nominal_worst_margin_m * 1e3, c.robust_worst_margin_m * 1e3, c.worst_servo, 100 * c.tipping_fraction,
              100 * c.robust_tipping_fraction, c.min_liftoff_margin_m * 1e3, c.robust_min_liftoff_margin_m * 1e3);
}

// Whether the margin is smooth at this sample: the closest edge is unique (inside) or the point is
// outside (the distance to a convex set is differentiable off it).
bool smooth(const PlacedMargin& m) {
  if (m.margin_m < 1e-4) return m.margin_m < -1e-4;
  std::array<double, 3> e = m.edge_m;
  std::sort(e.begin(), e.end());
  return e[1] - e[0] > 1e-3;
}

void sensitivity_matches_differences_of_the_full_reevaluation(void**) {
  const PathResult& p = crawl();
  const double h = 1e-5;
  int checked = 0;
  double worst_rel = 0.0;
  for (size_t i = 0; i < p.samples.size(); i += 3) {
    const PathSample& s = p.samples[i];
    const int swing = s.swing_foot - 1;
    if (!smooth(margin_at(kin(), s.q_rad, swing))) continue;
    const SampleRobustness r = sample_robustness(kin(), s.q_rad, swing, s.swing_foot_m.z <= 0, RobustnessOptions{});
    double scale = 1e-4;
    for (double g : r.dmargin_dq_m_per_rad) scale = std::max(scale, std::fabs(g));
    for (int k = 0; k < crawl6::gait::kServoCount; ++k) {
      crawl6::gait::MotorAngles qp = s.q_rad, qm = s.q_rad;
      qp[k] += h;
      qm[k] -= h;
      const double fd = (margin_at(kin(), qp, swing).margin_m - margin_at(kin(), qm, swing).margin_m) / (2 * h);
      const double rel = std::fabs(fd - r.dmargin_dq_m_per_rad[k]) / scale;
      worst_rel = std::max(worst_rel, rel);
      if (rel > 1e-4)
        fail_msg("sample %zu servo %d: dm/dq %.6g m/rad, differences %.6g", i, k + 1, r.dmargin_dq_m_per_rad[k], fd);
    }
    ++checked;
  }
  std::printf("sensitivity: %d samples, worst relative difference %.2g\n", checked, worst_rel);
  assert_true(checked >= 10);
}

void bound_is_conservative_against_the_64_corners(void**) {
  // Tolerance: the bound is first order; over a 1 deg box the second-order terms of this robot's
  // margin stay below 0.05 mm (measured: the largest excess is printed, 0.03 mm). The bound is also
  // tight: for a margin linear in q it is met at a corner, so the worst corner lies at most the
  // second-order terms (0.06 mm measured, 0.2 mm allowed) above it.
  const double tol_m = 5e-5, tight_m = 2e-4;
  const PathResult& p = crawl();
  const RobustnessOptions opt;
  double worst_excess = -1.0, worst_gap = 0.0;
  for (size_t i = 0; i < p.samples.size(); i += 2) {
    const PathSample& s = p.samples[i];
    const int swing = s.swing_foot - 1;
    const SampleRobustness r = sample_robustness(kin(), s.q_rad, swing, s.swing_foot_m.z <= 0, opt);
    double corner_min = 1e9;
    for (int c = 0; c < 64; ++c) {
      crawl6::gait::MotorAngles q = s.q_rad;
      for (int k = 0; k < 6; ++k) q[k] += ((c >> k) & 1 ? 1.0 : -1.0) * opt.servo_error_rad;
      corner_min = std::min(corner_min, margin_at(kin(), q, swing).margin_m);
    }
    worst_excess = std::max(worst_excess, r.worst_margin_m - corner_min);
    worst_gap = std::max(worst_gap, corner_min - r.worst_margin_m);
    if (corner_min < r.worst_margin_m - tol_m)
      fail_msg("sample %zu: a corner has margin %.4f mm, below the bound %.4f mm", i, corner_min * 1e3,
               r.worst_margin_m * 1e3);
    if (corner_min > r.worst_margin_m + tight_m)
      fail_msg("sample %zu: the bound %.4f mm is %.4f mm below every corner", i, r.worst_margin_m * 1e3,
               (corner_min - r.worst_margin_m) * 1e3);
    // The box moves the margin by millimetres: the bound is not the nominal margin.
    assert_true(r.margin_m - r.worst_margin_m > 1e-4);
  }
  std::printf("+-1 deg bound vs 64 corners: corners at most %.4f mm below the bound, at most %.4f mm above\n",
              worst_excess * 1e3, worst_gap * 1e3);
}

void ranking_keys(void**) {
  PathResult a, b;
  a.feasible = b.feasible = true;
  a.initial = 1;
  b.initial = 2;
  a.avg_margin_m = 0.010;  // a wins nominally
  b.avg_margin_m = 0.005;
  a.robustness.evaluated = b.robustness.evaluated = true;
  a.robustness.robust_min_liftoff_margin_m = 0.003;  // both lift every foot clear of the threshold
  b.robustness.robust_min_liftoff_margin_m = 0.001;
  a.robustness.robust_worst_margin_m = -0.008;  // b wins robustly
  b.robustness.robust_worst_margin_m = -0.004;
  assert_true(ranks_before(a, b, PathRanking::nominal));
  assert_true(ranks_before(b, a, PathRanking::robust));
  b.robustness.robust_min_liftoff_margin_m = -0.001;  // ... unless b lifts a foot on an edge
  assert_true(ranks_before(a, b, PathRanking::robust));
  a.robustness.robust_min_liftoff_margin_m = -0.002;  // both on an edge: the less deep one wins
  assert_true(ranks_before(b, a, PathRanking::robust));
  a.robustness.edge_lift_threshold_m = b.robustness.edge_lift_threshold_m = -0.005;  // both clear of -5 mm
  assert_true(ranks_before(b, a, PathRanking::robust));
  a.robustness.robust_min_liftoff_margin_m = b.robustness.robust_min_liftoff_margin_m;
  b.robustness.edge_lifts = 0;
  b.robustness.robust_worst_margin_m = a.robustness.robust_worst_margin_m;  // tie: nominal worst margin
  a.min_margin_m = -0.001;
  b.min_margin_m = -0.002;
  assert_true(ranks_before(a, b, PathRanking::robust));
  b.feasible = false;
  assert_true(ranks_before(a, b, PathRanking::robust));
  PathRanking r = PathRanking::nominal;
  assert_true(parse_ranking("robust", &r) && r == PathRanking::robust);
  assert_false(parse_ranking("Robust", &r));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(placed_margin_of_a_tilted_triangle),
      cmocka_unit_test(nominal_margin_is_the_path_evaluations),
      cmocka_unit_test(sensitivity_matches_differences_of_the_full_reevaluation),
      cmocka_unit_test(bound_is_conservative_against_the_64_corners),
      cmocka_unit_test(ranking_keys),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
