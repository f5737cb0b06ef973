// Tests of gait/kinematics: FK closes every link, matches the design's standing pose and its 180-degree
// symmetry, has exact Jacobians; whole-robot IK inverts FK, converges quadratically from a neighbour,
// reports (not clamps) joint-limit violations; assembly mode and singularity checks.
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Geometry>

#include "gait/kinematics.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

const Kinematics& kin() {
  static const Kinematics k(test::reference());
  return k;
}

// Independent check of a leg pose: every link length and every rod point from the pose itself.
double worst_link_error_m(const RobotDescription& d, const FkResult& fk) {
  double worst = 0.0;
  for (int leg = 0; leg < kLegCount; ++leg)
    for (int k = 0; k < kLinksPerLeg; ++k) {
      const LegPose& p = fk.legs[leg];
      const LinkDescription& l = d.legs[leg].links[k];
      Vector3d rod_point = p.foot_centre_m + l.rod_s_m * p.rod_direction;
      worst = std::max(worst, (rod_point - p.rod_point_m[k]).norm());
      worst = std::max(worst, std::fabs((rod_point - p.servo_point_m[k]).norm() - l.length_m));
    }
  return worst;
}

Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

void standing_pose_puts_feet_at_design_positions(void** /*state*/) {
  const RobotDescription& d = test::reference();
  FkResult fk = kin().forward(d.standing_pose_rad);
  assert_true(fk.report.converged);
  assert_true(fk.assembly_ok);
  for (int leg = 0; leg < kLegCount; ++leg) {
    const Vector3d& f = fk.legs[leg].foot_centre_m;
    // The file's design values (0.110026 m) and the rounded figure of the design note (0.110 m).
    assert_true((f - d.legs[leg].foot_centre_at_standing_pose_m).norm() < 1e-5);
    double sx = (leg == 0 || leg == 3) ? 1 : -1, sy = leg < 2 ? 1 : -1;
    assert_near(f.x(), sx * 0.110, 5e-5);
    assert_near(f.y(), sy * 0.110, 5e-5);
    assert_near(f.z(), -0.130, 1e-5);
    assert_near(fk.legs[leg].rod_direction.z(), 1.0, 1e-9);  // parallelograms: vertical
    assert_near(f.z() - d.rod.foot_radius_m + d.standing_base_height_m, 0.0, 1e-5);
  }
}

void forward_closes_every_link_over_random_in_limit_angles(void** /*state*/) {
  const RobotDescription& d = test::reference();
  test::Rng rng(1);
  FkResult prev = kin().home_fk();
  for (int n = 0; n < 80; ++n) {
    MotorAngles q = rng.in_limits(d);
    FkResult cold = kin().forward(q);
    FkResult warm = kin().forward(q, &prev);
    assert_true(cold.report.converged && warm.report.converged);
    assert_true(cold.assembly_ok && warm.assembly_ok);
    assert_true(cold.report.residual_m <= 1e-12);
    assert_true(worst_link_error_m(d, cold) <= 1e-12);
    for (int leg = 0; leg < kLegCount; ++leg) {
      assert_true((cold.legs[leg].foot_centre_m - warm.legs[leg].foot_centre_m).norm() < 1e-10);
      // The reference pairs are exact parallelograms, so the general solver must find vertical rods.
      assert_true(cold.legs[leg].rod_direction.z() > 1.0 - 1e-12);
    }
    prev = warm;
  }
}

void foot_jacobian_matches_finite_differences(void** /*state*/) {
  const RobotDescription& d = test::reference();
  test::Rng rng(2);
  const double h = 1e-6;
  for (int n = 0; n < 20; ++n) {
    MotorAngles q = rng.in_limits(d);
    FkResult fk = kin().forward(q);
    Matrix12x6 j = kin().foot_jacobian(q, fk);
    for (int c = 0; c < kServoCount; ++c) {
      MotorAngles qp = q, qm = q;
      qp[c] += h;
      qm[c] -= h;
      FkResult fp = kin().forward(qp, &fk), fm = kin().forward(qm, &fk);
      for (int leg = 0; leg < kLegCount; ++leg) {
        Vector3d fd = (fp.legs[leg].foot_centre_m - fm.legs[leg].foot_centre_m) / (2 * h);
        assert_true((fd - j.block<3, 1>(3 * leg, c)).norm() < 1e-7);
      }
    }
  }
}

// Rotating a configuration by 180 degrees about z maps legs 1<->3, 2<->4 and servos 1<->3, 2<->4,
// 5->5, 6->6 (the design's only symmetry).
void half_turn_maps_legs_and_servos(void** /*state*/) {
  const RobotDescription& d = test::reference();
  test::Rng rng(3);
  Eigen::Matrix3d r = rz(kPi);
  for (int n = 0; n < 50; ++n) {
    MotorAngles q = rng.in_limits(d);
    MotorAngles qr = {q[2], q[3], q[0], q[1], q[4], q[5]};
    FkResult a = kin().forward(q), b = kin().forward(qr);
    for (int leg = 0; leg < kLegCount; ++leg) {
      int img = (leg + 2) % kLegCount;
      assert_true((b.legs[img].foot_centre_m - r * a.legs[leg].foot_centre_m).norm() < 1e-10);
      for (int k = 0; k < kLinksPerLeg; ++k)
        assert_true((b.legs[img].servo_point_m[k] - r * a.legs[leg].servo_point_m[k]).norm() < 1e-10);
    }
  }
  // A quarter turn is deliberately not a symmetry (it would make Type-1 singular at symmetric
  // stances): mapping servos 1->2->3->4, 5<->6 must move some foot by millimetres.
  MotorAngles q = rng.in_limits(d);
  MotorAngles qq = {q[3], q[0], q[1], q[2], q[5], q[4]};
  FkResult a = kin().forward(q), b = kin().forward(qq);
  double worst = 0;
  for (int leg = 0; leg < kLegCount; ++leg)
    worst = std::max(worst, (b.legs[(leg + 1) % 4].foot_centre_m -
                             rz(kPi / 2) * a.legs[leg].foot_centre_m).norm());
  assert_true(worst > 1e-3);
}

void assembly_mode_stays_on_reference_branch_without_type2_inside_limits(void** /*state*/) {
  const RobotDescription& d = test::reference();
  test::Rng rng(4);
  double worst_type2 = 0;
  // Random samples plus all 64 corners of the joint-limit box.
  for (int n = 0; n < 124; ++n) {
    MotorAngles q;
    if (n < 64) {
      for (int i = 0; i < kServoCount; ++i)
        q[i] = (n >> i) & 1 ? d.servos[i].max_angle_rad : d.servos[i].min_angle_rad;
    } else {
      q = rng.in_limits(d);
    }
    FkResult fk = kin().forward(q);
    assert_true(fk.report.converged);
    for (int leg = 0; leg < kLegCount; ++leg) {
      assert_true(fk.assembly[leg].rod_up);
      assert_int_equal(fk.assembly[leg].closure_det_sign, kin().home_fk().assembly[leg].closure_det_sign);
    }
    SingularityReport s = kin().singularities(q, fk);
    worst_type2 = std::max(worst_type2, s.type2_condition_max);
  }
  std::printf("worst Type-2 condition inside the limits: %.1f\n", worst_type2);
  assert_true(worst_type2 < 1e3);
}

void wrong_assembly_mode_is_detected_and_recovered(void** /*state*/) {
  // Start FK from the rods mirrored downwards: Newton converges onto another branch, which the check
  // must flag (thesis 3.4.2, Fig. 3.13 (b)-(d)); by default FK then re-solves from the standing pose.
  FkResult flipped = kin().home_fk();
  for (auto& leg : flipped.legs) {
    leg.rod_direction = -leg.rod_direction;
    leg.foot_centre_m.z() = 0.25;
  }
  const MotorAngles& q = test::reference().standing_pose_rad;
  SolveOptions no_retry;
  no_retry.retry_cold_on_wrong_branch = false;
  FkResult wrong = kin().forward(q, &flipped, no_retry);
  assert_true(wrong.report.converged);
  assert_false(wrong.assembly_ok);
  for (int leg = 0; leg < kLegCount; ++leg) {
    std::printf("leg %d from a flipped start: rod_up %d det %d triple %d\n", leg + 1,
                wrong.assembly[leg].rod_up, wrong.assembly[leg].closure_det_sign,
                wrong.assembly[leg].triple_sign);
    assert_false(wrong.assembly[leg].ok);
  }
  FkResult fixed = kin().forward(q, &flipped);
  assert_true(fixed.report.converged && fixed.assembly_ok);
  for (int leg = 0; leg < kLegCount; ++leg)
    assert_true((fixed.legs[leg].foot_centre_m - kin().home_fk().legs[leg].foot_centre_m).norm() < 1e-10);
  // The mirror three-sphere intersection (foot tucked under the body, rod still up) is another
  // wrong branch; it is found from a start near it and must be flagged by the triple-product sign.
  FkResult tucked = kin().home_fk();
  tucked.legs[0].foot_centre_m = Vector3d(0.0, 0.0, -0.20);
  FkResult t = kin().forward(q, &tucked, no_retry);
  std::printf("leg 1 from a tucked start: f = (%.4f %.4f %.4f), rod_up %d det %d triple %d\n",
              t.legs[0].foot_centre_m.x(), t.legs[0].foot_centre_m.y(), t.legs[0].foot_centre_m.z(),
              t.assembly[0].rod_up, t.assembly[0].closure_det_sign, t.assembly[0].triple_sign);
  assert_true(t.report.converged && t.assembly[0].rod_up);
  assert_true((t.legs[0].foot_centre_m - kin().home_fk().legs[0].foot_centre_m).norm() > 0.05);
  assert_int_equal(t.assembly[0].closure_det_sign, kin().home_fk().assembly[0].closure_det_sign);
  assert_int_equal(t.assembly[0].triple_sign, -kin().home_fk().assembly[0].triple_sign);
  assert_false(t.assembly[0].ok);
}

void type1_condition_matches_design_and_detects_quarter_turn_symmetry(void** /*state*/) {
  const RobotDescription& d = test::reference();
  MotorAngles q0{};
  SingularityReport s = kin().singularities(q0, kin().forward(q0));
  std::printf("Type-1 condition at q = 0: %.3f\n", s.type1_condition);
  assert_true(s.type1_condition > 2.0 && s.type1_condition < 4.0);  // design note: 2.7
  // A design with 90-degree symmetry (every leg a turned copy of leg 1) is Type-1 singular at
  // symmetric stances: the whole robot twists without changing the foot shape (thesis Fig. 3.12).
  RobotDescription sym = d;
  for (int leg = 1; leg < kLegCount; ++leg) {
    Eigen::Matrix3d r = rz(leg * kPi / 2);
    for (int k = 0; k < kLinksPerLeg; ++k) {
      LinkDescription& l = sym.legs[leg].links[k];
      l = d.legs[0].links[k];
      l.servo_idx = k == kTop ? sym.legs[leg].servo_top_idx
                              : (k < kBUpper ? sym.legs[leg].servo_a_idx : sym.legs[leg].servo_b_idx);
      l.servo_point_at_q0_m = r * d.legs[0].links[k].servo_point_at_q0_m;
    }
    sym.legs[leg].foot_centre_at_standing_pose_m = r * d.legs[0].foot_centre_at_standing_pose_m;
  }
  Kinematics ks(sym);
  MotorAngles qs = {0.1, 0.1, 0.1, 0.1, -0.2, -0.2};
  SingularityReport ss = ks.singularities(qs, ks.forward(qs));
  std::printf("Type-1 condition of a quarter-turn symmetric design: %.3g\n", ss.type1_condition);
  assert_true(ss.type1_condition > 1e6);
}

Eigen::Matrix3d random_rotation(test::Rng& rng) {
  return rz(rng.uniform(-kPi, kPi)) *
         Eigen::AngleAxisd(rng.uniform(-0.1, 0.1), Vector3d::UnitY()).toRotationMatrix() *
         Eigen::AngleAxisd(rng.uniform(-0.1, 0.1), Vector3d::UnitX()).toRotationMatrix();
}

void ik_inverts_fk_from_home_and_from_a_neighbour(void** /*state*/) {
  const RobotDescription& d = test::reference();
  test::Rng rng(5);
  int cold_failures = 0;
  for (int n = 0; n < 40; ++n) {
    MotorAngles q = rng.in_limits(d);
    FkResult fk = kin().forward(q);
    BasePose base;
    base.rotation = random_rotation(rng);
    base.position_m = Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.1, 0.2));
    std::array<Vector3d, kLegCount> feet;
    for (int i = 0; i < kLegCount; ++i) feet[i] = base.position_m + base.rotation * fk.legs[i].foot_centre_m;

    // Neighbour: the exact solution for angles 0.01 rad away.
    MotorAngles qn = q;
    for (double& v : qn) v += 0.01;
    IkResult neighbour;
    neighbour.q_rad = qn;
    neighbour.base = base;
    neighbour.legs = kin().forward(qn, &fk).legs;
    IkResult warm = kin().solve_stance(feet, &neighbour);
    assert_true(warm.report.converged && warm.assembly_ok && warm.within_limits());
    assert_true(warm.report.residual_m <= 1e-9);
    assert_true(warm.report.iterations <= 4);  // quadratic convergence needs the exact Jacobian
    for (int i = 0; i < kServoCount; ++i) assert_near(warm.q_rad[i], q[i], 1e-9);
    assert_true((warm.base.position_m - base.position_m).norm() < 1e-9);
    assert_true((warm.base.rotation - base.rotation).norm() < 1e-9);
    for (int i = 0; i < kLegCount; ++i) assert_true((warm.foot_centre_world_m(i) - feet[i]).norm() < 1e-9);

    IkResult cold = kin().solve_stance(feet);
    bool same = cold.report.converged;
    for (int i = 0; i < kServoCount; ++i) same = same && std::fabs(cold.q_rad[i] - q[i]) < 1e-9;
    if (!same) ++cold_failures;
  }
  std::printf("cold starts from home that missed the solution: %d of 40\n", cold_failures);
  assert_true(cold_failures <= 2);
}

void thesis_stances_are_solved_or_reported(void** /*state*/) {
  const RobotDescription& d = test::reference();
  for (int s = 0; s < 2; ++s) {
    auto feet = feet_on_floor(test::thesis_stance_xy_m(9 + s), d.rod.foot_radius_m);
    IkResult r = kin().solve_stance(feet);
    std::printf("thesis eq. (3.%d): converged %d, %d iterations, residual %.1e m, q =", 9 + s,
                r.report.converged, r.report.iterations, r.report.residual_m);
    for (double v : r.q_rad) std::printf(" %.4f", v);
    std::printf(" rad, base z %.4f m; %s\n", r.base.position_m.z(),
                r.feasible() ? "feasible" : r.problem().c_str());
    // With the reference design both thesis stances are reachable inside the limits.
    assert_true(r.feasible());
    assert_true(r.problem().empty());
    for (int i = 0; i < kLegCount; ++i) assert_true((r.foot_centre_world_m(i) - feet[i]).norm() < 1e-9);
  }
  // Feet 0.5 m apart cannot be reached by 0.29 m legs: reported with the reason, not "solved".
  auto far = feet_on_floor({Vector2d(0.25, 0.25), Vector2d(-0.25, 0.25), Vector2d(-0.25, -0.25),
                            Vector2d(0.25, -0.25)},
                           d.rod.foot_radius_m);
  IkResult r = kin().solve_stance(far);
  assert_false(r.feasible());
  std::printf("feet at (+-0.25, +-0.25): %s\n", r.problem().c_str());
  assert_false(r.problem().empty());
}

// SolveOptions::stall_after_iterations: a reachable stance solves to the same bits as without it
// (its Newton steps are taken whole), an unreachable one gives up early instead of running to
// max_iterations.
void stall_option_gives_up_only_on_hopeless_solves(void** /*state*/) {
  const RobotDescription& d = test::reference();
  SolveOptions stall;
  stall.stall_after_iterations = 2;
  for (int s = 0; s < 2; ++s) {
    auto feet = feet_on_floor(test::thesis_stance_xy_m(9 + s), d.rod.foot_radius_m);
    IkResult a = kin().solve_stance(feet);
    IkResult b = kin().solve_stance(feet, nullptr, stall);
    assert_true(b.feasible());
    assert_false(b.report.stalled);
    assert_int_equal(a.report.iterations, b.report.iterations);
    for (int j = 0; j < kServoCount; ++j) assert_true(a.q_rad[j] == b.q_rad[j]);
    assert_true(a.base.position_m == b.base.position_m);
  }
  auto far = feet_on_floor({Vector2d(0.25, 0.25), Vector2d(-0.25, 0.25), Vector2d(-0.25, -0.25),
                            Vector2d(0.25, -0.25)},
                           d.rod.foot_radius_m);
  SolveOptions full;
  full.max_iterations = 10;
  stall.max_iterations = 10;
  IkResult a = kin().solve_stance(far, nullptr, full);
  IkResult b = kin().solve_stance(far, nullptr, stall);
  std::printf("feet at (+-0.25, +-0.25): %d iterations without the stall test, %d with it\n", a.report.iterations,
              b.report.iterations);
  assert_false(a.report.stalled);
  assert_int_equal(a.report.iterations, 10);
  assert_true(b.report.stalled);
  assert_false(b.report.converged);
  assert_true(b.report.iterations > 2 && b.report.iterations < 10);

  // Beyond the limits: servo 1 0.076 rad above its limit, servo 5 0.065 rad below. Given up once
  // within stall_residual_m of closing when the threshold is below the excess; solved to the same
  // bits when it is above it.
  MotorAngles q = d.standing_pose_rad;
  q[0] = 0.60;
  q[4] = -0.85;
  FkResult fk = kin().forward(q);
  std::array<Vector3d, kLegCount> beyond;
  for (int i = 0; i < kLegCount; ++i) beyond[i] = fk.legs[i].foot_centre_m + Vector3d(0, 0, 0.14);
  const IkResult plain = kin().solve_stance(beyond);
  SolveOptions limits;
  limits.stall_beyond_limits_rad = 0.2;
  const IkResult kept = kin().solve_stance(beyond, nullptr, limits);
  assert_true(plain.report.converged && kept.report.converged);
  assert_false(kept.report.stalled);
  for (int j = 0; j < kServoCount; ++j) assert_true(plain.q_rad[j] == kept.q_rad[j]);
  limits.stall_beyond_limits_rad = 0.05;
  const IkResult given_up = kin().solve_stance(beyond, nullptr, limits);
  std::printf("servos 1 and 5 beyond their limits: %d iterations to converge, given up after %d\n",
              plain.report.iterations, given_up.report.iterations);
  assert_true(given_up.report.stalled);
  assert_false(given_up.report.converged);
  assert_false(given_up.assembly_ok);
  assert_true(given_up.report.residual_m < limits.stall_residual_m);
  assert_true(given_up.report.iterations < plain.report.iterations);
}

void ik_reports_limit_violations_without_clamping(void** /*state*/) {
  const RobotDescription& d = test::reference();
  MotorAngles q = d.standing_pose_rad;
  q[0] = 0.60;    // servo 1 above +0.5236
  q[4] = -0.85;   // servo 5 below -0.7854
  FkResult fk = kin().forward(q);
  std::array<Vector3d, kLegCount> feet;
  for (int i = 0; i < kLegCount; ++i) feet[i] = fk.legs[i].foot_centre_m + Vector3d(0, 0, 0.14);
  IkResult r = kin().solve_stance(feet);
  assert_true(r.report.converged);
  assert_near(r.q_rad[0], 0.60, 1e-9);  // not clamped to the limit
  assert_near(r.q_rad[4], -0.85, 1e-9);  // not clamped to the limit
  assert_int_equal(r.limit_violations.size(), 2);
  assert_int_equal(r.limit_violations[0].servo_number, 1);
  assert_near(r.limit_violations[0].excess_rad, 0.60 - d.servos[0].max_angle_rad, 1e-9);
  assert_int_equal(r.limit_violations[1].servo_number, 5);
  assert_near(r.limit_violations[1].limit_rad, d.servos[4].min_angle_rad, 0);
  assert_near(r.limit_violations[1].excess_rad, d.servos[4].min_angle_rad + 0.85, 1e-9);
  assert_false(r.feasible());
  std::string why = r.problem();
  assert_true(why.find("servo 1 above") != std::string::npos);
  assert_true(why.find("servo 5 below") != std::string::npos);
}

void step_keeps_stance_feet_and_moves_swing_foot(void** /*state*/) {
  const RobotDescription& d = test::reference();
  auto feet = feet_on_floor(test::thesis_stance_xy_m(9), d.rod.foot_radius_m);
  IkResult stance = kin().solve_stance(feet);
  assert_true(stance.feasible());
  IkResult prev = stance;
  // Lift foot 1 by 3 cm in 1 mm steps, each warm-started from the previous one.
  for (int mm = 1; mm <= 30; ++mm) {
    Vector3d swing = feet[0] + Vector3d(0, 0, 0.001 * mm);
    IkResult r = kin().solve_step(stance, 0, swing, &prev);
    assert_true(r.report.converged && r.assembly_ok);
    assert_true(r.report.iterations <= 3);
    assert_true((r.foot_centre_world_m(0) - swing).norm() < 1e-9);
    for (int i = 1; i < kLegCount; ++i) assert_true((r.foot_centre_world_m(i) - feet[i]).norm() < 1e-9);
    prev = r;
  }
  std::printf("foot 1 lifted 3 cm from stance (3.9): %s\n",
              prev.feasible() ? "within limits" : prev.problem().c_str());
}

// A user's CAD is never an exact parallelogram: with one link 1 mm long and one pin moved by 1 mm the
// rods tilt, and FK and IK must still close every link and invert each other.
void solves_a_description_that_is_not_an_exact_parallelogram(void** /*state*/) {
  RobotDescription cad = test::reference();
  cad.legs[0].links[kALower].length_m += 0.001;
  cad.legs[2].links[kBUpper].servo_point_at_q0_m += Vector3d(0.001, -0.0005, 0.001);
  Kinematics k(cad);
  test::Rng rng(6);
  double max_tilt = 0;
  for (int n = 0; n < 30; ++n) {
    MotorAngles q = rng.in_limits(cad);
    FkResult fk = k.forward(q);
    assert_true(fk.report.converged && fk.assembly_ok);
    assert_true(worst_link_error_m(cad, fk) <= 1e-12);
    max_tilt = std::max(max_tilt, std::acos(std::min(1.0, fk.legs[0].rod_direction.z())));
    std::array<Vector3d, kLegCount> feet;
    for (int i = 0; i < kLegCount; ++i) feet[i] = fk.legs[i].foot_centre_m + Vector3d(0, 0, 0.15);
    IkResult r = k.solve_stance(feet);
    assert_true(r.report.converged && r.assembly_ok);
    for (int i = 0; i < kServoCount; ++i) assert_near(r.q_rad[i], q[i], 1e-8);
  }
  std::printf("rod 1 tilt with a 1 mm longer link: up to %.4f rad\n", max_tilt);
  assert_true(max_tilt > 1e-3);  // the rod really is no longer vertical
}

// IK respects the half-turn symmetry too: the stance turned by 180 degrees is solved by the mapped
// angles and the conjugated base pose.
void ik_of_half_turned_stance_maps_servos(void** /*state*/) {
  const RobotDescription& d = test::reference();
  IkResult a = kin().solve_stance(feet_on_floor(test::thesis_stance_xy_m(10), d.rod.foot_radius_m));
  assert_true(a.feasible());
  std::array<Vector3d, kLegCount> turned;
  Eigen::Matrix3d r = rz(kPi);
  for (int i = 0; i < kLegCount; ++i) turned[(i + 2) % kLegCount] = r * a.foot_centre_world_m(i);
  IkResult b = kin().solve_stance(turned);
  assert_true(b.feasible());
  const int img[kServoCount] = {2, 3, 0, 1, 4, 5};
  for (int i = 0; i < kServoCount; ++i) assert_near(b.q_rad[img[i]], a.q_rad[i], 1e-9);
  // x_W' = R_z x_W and f_B'(leg + 2) = R_z f_B(leg) give R' = R_z R R_z^T, p' = R_z p.
  assert_true((b.base.rotation - r * a.base.rotation * r.transpose()).norm() < 1e-9);
  assert_true((b.base.position_m - r * a.base.position_m).norm() < 1e-9);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(standing_pose_puts_feet_at_design_positions),
      cmocka_unit_test(forward_closes_every_link_over_random_in_limit_angles),
      cmocka_unit_test(foot_jacobian_matches_finite_differences),
      cmocka_unit_test(half_turn_maps_legs_and_servos),
      cmocka_unit_test(assembly_mode_stays_on_reference_branch_without_type2_inside_limits),
      cmocka_unit_test(wrong_assembly_mode_is_detected_and_recovered),
      cmocka_unit_test(type1_condition_matches_design_and_detects_quarter_turn_symmetry),
      cmocka_unit_test(ik_inverts_fk_from_home_and_from_a_neighbour),
      cmocka_unit_test(thesis_stances_are_solved_or_reported),
      cmocka_unit_test(ik_reports_limit_violations_without_clamping),
      cmocka_unit_test(stall_option_gives_up_only_on_hopeless_solves),
      cmocka_unit_test(step_keeps_stance_feet_and_moves_swing_foot),
      cmocka_unit_test(solves_a_description_that_is_not_an_exact_parallelogram),
      cmocka_unit_test(ik_of_half_turned_stance_maps_servos),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
