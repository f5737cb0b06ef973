// Tests of gait/statics: centre of mass from the mass table, support-triangle and support-hull
// margins, and capsule self-collision clearance.
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "gait/statics.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

const Kinematics& kin() {
  static const Kinematics k(test::reference());
  return k;
}

RobotDescription massless(const RobotDescription& d) {
  RobotDescription m = d;
  m.base.mass_kg = 0;
  m.rod.mass_kg = 0;
  for (auto& s : m.servos) s.link_mass_kg = 0;
  for (auto& leg : m.legs)
    for (auto& l : leg.links) l.mass_kg = 0;
  return m;
}

void com_of_single_parts_is_where_the_part_is(void** /*state*/) {
  const RobotDescription& d = test::reference();
  test::Rng rng(11);
  MotorAngles q = rng.in_limits(d);
  FkResult fk = kin().forward(q);
  // Only the base has mass: CoM = base CoM.
  RobotDescription only_base = massless(d);
  only_base.base.mass_kg = 1.0;
  assert_true((centre_of_mass_base_m(only_base, q, fk.legs) - d.base.com_m).norm() < 1e-15);
  // Only the rods: mean of the rod CoMs.
  RobotDescription only_rods = massless(d);
  only_rods.rod.mass_kg = 0.07;
  Vector3d mean = Vector3d::Zero();
  for (const auto& leg : fk.legs) mean += (leg.foot_centre_m + d.rod.com_rod_s_m * leg.rod_direction) / 4;
  assert_true((centre_of_mass_base_m(only_rods, q, fk.legs) - mean).norm() < 1e-15);
  // Only servo 5's link: its CoM turns with q5 about the z axis.
  RobotDescription only_s5 = massless(d);
  only_s5.servos[4].link_mass_kg = 0.02;
  only_s5.servos[4].link_com_at_q0_m = Vector3d(0.01, 0, 0.027);
  Vector3d c5 = centre_of_mass_base_m(only_s5, q, fk.legs);
  assert_true((c5 - Vector3d(0.01 * std::cos(q[4]), 0.01 * std::sin(q[4]), 0.027)).norm() < 1e-15);
  // Only one passive link: its midpoint.
  RobotDescription only_link = massless(d);
  only_link.legs[2].links[kTop].mass_kg = 0.008;
  Vector3d mid = 0.5 * (fk.legs[2].servo_point_m[kTop] + fk.legs[2].rod_point_m[kTop]);
  assert_true((centre_of_mass_base_m(only_link, q, fk.legs) - mid).norm() < 1e-15);
}

void com_of_standing_pose_is_on_the_axis_and_moves_with_the_base(void** /*state*/) {
  const RobotDescription& d = test::reference();
  // The 180-degree symmetric design has its CoM on the z axis at the standing pose.
  Vector3d c = centre_of_mass_base_m(d, d.standing_pose_rad, kin().home_fk().legs);
  std::printf("standing-pose CoM in B: (%.2e, %.2e, %.5f) m\n", c.x(), c.y(), c.z());
  assert_near(c.x(), 0.0, 1e-9);
  assert_near(c.y(), 0.0, 1e-9);
  assert_true(c.z() > -0.13 && c.z() < d.base.com_m.z());  // legs hang below the base
  IkResult s = kin().home();
  s.base.rotation = Eigen::AngleAxisd(0.3, Vector3d::UnitZ()).toRotationMatrix();
  s.base.position_m = Vector3d(0.5, -0.2, 0.14);
  assert_true((centre_of_mass_world_m(d, s) - (s.base.position_m + s.base.rotation * c)).norm() < 1e-15);
}

void closest_edge_margin_is_signed_distance(void** /*state*/) {
  std::array<Vector2d, 3> t = {Vector2d(0, 0), Vector2d(1, 0), Vector2d(0, 1)};
  std::array<Vector2d, 3> t_cw = {t[0], t[2], t[1]};
  for (const auto& tri : {t, t_cw}) {
    assert_near(closest_edge_margin_m(Vector2d(0.25, 0.25), tri), 0.25, 1e-15);
    assert_near(closest_edge_margin_m(Vector2d(0.1, 0.5), tri), 0.1, 1e-15);
    assert_near(closest_edge_margin_m(Vector2d(-1, 0.5), tri), -1.0, 1e-15);
    // Beyond a vertex: minus the distance to that vertex.
    assert_near(closest_edge_margin_m(Vector2d(2, -1), tri), -std::sqrt(2.0), 1e-15);
    assert_near(closest_edge_margin_m(Vector2d(1, 1), tri), -std::sqrt(0.5), 1e-15);
  }
  std::array<Vector2d, 3> flat = {Vector2d(0, 0), Vector2d(1, 0), Vector2d(2, 0)};
  assert_near(closest_edge_margin_m(Vector2d(1, 0.5), flat), -0.5, 1e-15);
}

void support_margin_is_the_hull_edge_distance_and_matches_the_triangles(void** /*state*/) {
  const Vector2d square[4] = {{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}};
  assert_near(support_margin_m({0, 0}, square, 4), 0.11, 1e-12);
  assert_near(support_margin_m({0.10, 0.0}, square, 4), 0.01, 1e-12);
  assert_near(support_margin_m({0.13, 0.0}, square, 4), -0.02, 1e-12);
  // Three feet: the same margin as closest_edge_margin_m, inside and outside, any order.
  const std::array<Vector2d, 3> tri{Vector2d(0.11, 0.11), Vector2d(-0.11, -0.11), Vector2d(0.11, -0.11)};
  const Vector2d tri_rev[3] = {tri[2], tri[1], tri[0]};
  for (const Vector2d& p : {Vector2d(0.05, -0.02), Vector2d(-0.03, 0.04), Vector2d(0, 0)}) {
    const double want = closest_edge_margin_m(p, tri);
    assert_near(support_margin_m(p, tri.data(), 3), want, 1e-12);
    assert_near(support_margin_m(p, tri_rev, 3), want, 1e-12);
    // A fourth foot inside that triangle does not widen the support.
    const Vector2d with_inner[4] = {tri[1], Vector2d(0.06, -0.06), tri[0], tri[2]};
    assert_near(support_margin_m(p, with_inner, 4), want, 1e-12);
  }
  // Collinear feet support nothing.
  const Vector2d line[3] = {{0, 0}, {0.1, 0}, {0.2, 0}};
  assert_true(support_margin_m({0.1, 0}, line, 3) <= 0);
}

void support_triangles_follow_the_com(void** /*state*/) {
  std::array<Vector2d, kLegCount> feet = {Vector2d(0.1, 0.1), Vector2d(-0.1, 0.1),
                                          Vector2d(-0.1, -0.1), Vector2d(0.1, -0.1)};
  // CoM shifted toward foot 1 (nearer the 1-3 diagonal): only SP_2 (feet 3, 4, 1) and SP_3
  // (feet 4, 1, 2) contain it.
  StabilityReport r = stability(Vector3d(0.03, 0.02, 0.1), feet);
  assert_false(r.sp[0].contains_com);
  assert_true(r.sp[1].contains_com);
  assert_true(r.sp[2].contains_com);
  assert_false(r.sp[3].contains_com);
  assert_int_equal(r.sp[0].legs[0], 1);
  assert_int_equal(r.sp[0].legs[2], 3);
  // SP_2 = feet 3, 4, 1: closest edge is the diagonal 3-1 at distance |0.03 - 0.02| / sqrt 2.
  assert_near(r.sp[1].margin_m, 0.01 / std::sqrt(2.0), 1e-15);
  assert_near(r.sp[0].margin_m, -0.05 / std::sqrt(2.0), 1e-15);
}

void thesis_stance_stability_from_solved_ik(void** /*state*/) {
  const RobotDescription& d = test::reference();
  auto feet = feet_on_floor(test::thesis_stance_xy_m(9), d.rod.foot_radius_m);
  IkResult s = kin().solve_stance(feet);
  assert_true(s.feasible());
  StabilityReport r = stability(d, s);
  std::printf("stance (3.9): CoM (%.4f, %.4f) m; margins SP1..SP4:", r.com_xy_m.x(), r.com_xy_m.y());
  for (const auto& t : r.sp) std::printf(" %+.4f", t.margin_m);
  std::printf(" m\n");
  for (int f = 0; f < kLegCount; ++f) {
    assert_true(r.sp[f].contains_com == (r.sp[f].margin_m > 0));
    assert_true((r.sp[f].vertices_xy_m[0] - feet[(f + 1) % 4].head<2>()).norm() < 1e-9);
  }
  // The CoM lies inside the quadrilateral, so at least two triangles contain it.
  int inside = 0;
  for (const auto& t : r.sp) inside += t.contains_com;
  assert_true(inside >= 2);
}

void segment_distance_cases(void** /*state*/) {
  Vector3d o(0, 0, 0), x(1, 0, 0);
  assert_near(segment_distance_m(o, x, Vector3d(0.5, -1, 1), Vector3d(0.5, 1, 1)), 1, 1e-15);
  assert_near(segment_distance_m(o, x, Vector3d(2, 0, 0), Vector3d(3, 0, 0)), 1, 1e-15);
  assert_near(segment_distance_m(o, x, Vector3d(0, 2, 0), Vector3d(1, 2, 0)), 2, 1e-15);
  assert_near(segment_distance_m(o, x, Vector3d(-1, -1, 0), Vector3d(-1, -1, 0)), std::sqrt(2.0), 1e-15);
  assert_true(segment_distance_m(o, x, Vector3d(0.5, -1, 0), Vector3d(0.5, 1, 0)) < 1e-15);
}

void self_clearance_of_reachable_configurations(void** /*state*/) {
  const RobotDescription& d = test::reference();
  ClearanceReport home = self_clearance(d, kin().home_fk().legs);
  std::printf("standing pose clearance %.4f m (leg %d %s / leg %d %s)\n", home.min_clearance_m,
              home.leg_a + 1, part_name(home.part_a), home.leg_b + 1, part_name(home.part_b));
  assert_true(home.ok);
  test::Rng rng(12);
  int close = 0, n = 150;
  for (int i = 0; i < n; ++i) {
    MotorAngles q = rng.in_limits(d);
    ClearanceReport c = self_clearance(d, kin().forward(q).legs);
    if (!c.ok) {
      ++close;
      // The design note: the neighbouring top links of legs 1-4 and 2-3 are what comes close.
      assert_true(c.part_a == kTop || c.part_b == kTop);
      assert_true((c.leg_a == 0 && c.leg_b == 3) || (c.leg_a == 1 && c.leg_b == 2));
    }
  }
  std::printf("joint-box samples with clearance below %.3f m: %d of %d\n", d.min_clearance_m, close, n);
  // Overlapping legs: move leg 2's pose onto leg 1's, the clearance goes negative.
  auto legs = kin().home_fk().legs;
  legs[1] = legs[0];
  for (auto& p : legs[1].servo_point_m) p += Vector3d(0.001, 0, 0);
  for (auto& p : legs[1].rod_point_m) p += Vector3d(0.001, 0, 0);
  legs[1].foot_centre_m += Vector3d(0.001, 0, 0);
  ClearanceReport c = self_clearance(d, legs);
  assert_false(c.ok);
  assert_true(c.min_clearance_m < 0);
  assert_int_equal(c.leg_a, 0);
  assert_int_equal(c.leg_b, 1);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(com_of_single_parts_is_where_the_part_is),
      cmocka_unit_test(com_of_standing_pose_is_on_the_axis_and_moves_with_the_base),
      cmocka_unit_test(closest_edge_margin_is_signed_distance),
      cmocka_unit_test(support_margin_is_the_hull_edge_distance_and_matches_the_triangles),
      cmocka_unit_test(support_triangles_follow_the_com),
      cmocka_unit_test(thesis_stance_stability_from_solved_ik),
      cmocka_unit_test(segment_distance_cases),
      cmocka_unit_test(self_clearance_of_reachable_configurations),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
