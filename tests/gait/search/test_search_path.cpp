// Tests of gait/search/path_eval: the swing path of eqs. 3.4/3.5 (and its spinning form, 5.1-5.2),
// a known feasible crawl simulated over a full cycle with tipping only before the crossing
// transitions and a closing cycle, a clockwise spin that closes, failures named with step and
// phase; lift-off slides: their path, their samples (foot down, not tipping) and the slide chooser
// lifting a foot with the CoM inside its triangle where the plain lift had it outside.
#include <cmath>
#include <string>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/path_eval.h"
#include "gait/statics.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;

namespace {

constexpr double kPi = 3.14159265358979323846;

const crawl6::gait::Kinematics& kin();

// Floor-frame feet of a configuration of the reference robot's 9^6 grid.
std::array<Vec2, kFeet> grid_feet(const GridCoords& c) {
  return make_grid(kin().description(), GridParams{}).feet_xy_m(c);
}

const crawl6::gait::Kinematics& kin() {
  static const crawl6::gait::Kinematics k(crawl6::gait::test::reference());
  return k;
}

PathOptions quick() {
  PathOptions o;
  o.samples_per_part = 5;  // keeps the qemu run short; the CLI default is 20
  return o;
}

void swing_path_follows_eq_3_4_with_smoothing(void**) {
  assert_near(smooth_time(0.0), 0.0, 1e-12);
  assert_near(smooth_time(0.5), 0.5, 1e-12);
  assert_near(smooth_time(1.0), 1.0, 1e-12);
  // eq. 3.5 starts and ends each part with zero speed.
  assert_true(smooth_time(0.01) < 0.001);
  assert_true(1.0 - smooth_time(0.99) < 0.001);
  CycleMotion m;
  m.step_m = {0.06, -0.015};
  m.lift_height_m = 0.03;
  const Vec2 p{-0.08, 0.1};
  Vec3 q = m.swing_point(p, 0.0);
  assert_near(q.x, p.x, 1e-12); assert_near(q.y, p.y, 1e-12); assert_near(q.z, 0.0, 1e-12);
  q = m.swing_point(p, 1.0 / 6);  // half way up, straight up
  assert_near(q.x, p.x, 1e-12); assert_near(q.z, 0.015, 1e-12);
  q = m.swing_point(p, 1.0 / 3);
  assert_near(q.z, 0.03, 1e-12);
  q = m.swing_point(p, 0.5);  // half way across at full height
  assert_near(q.x, p.x + 0.03, 1e-12); assert_near(q.y, p.y - 0.0075, 1e-12); assert_near(q.z, 0.03, 1e-12);
  q = m.swing_point(p, 1.0);
  assert_near(q.x, p.x + 0.06, 1e-12); assert_near(q.y, p.y - 0.015, 1e-12); assert_near(q.z, 0.0, 1e-12);
  // Spinning: the traverse keeps the radius, the landing point is the start turned by beta.
  CycleMotion s;
  s.spin = true;
  s.beta_rad = kPi / 8;
  const Vec2 l = s.land(p);
  assert_near(std::hypot(l.x, l.y), std::hypot(p.x, p.y), 1e-12);
  assert_near(std::atan2(l.y, l.x) - std::atan2(p.y, p.x), kPi / 8, 1e-12);
  for (double u = 0.34; u < 0.66; u += 0.05) {
    q = s.swing_point(p, u);
    assert_near(std::hypot(q.x, q.y), std::hypot(p.x, p.y), 1e-12);
  }
}

void lift_slide_moves_on_the_floor_then_lifts_and_fades_out(void**) {
  CycleMotion m;
  m.step_m = {0.06, 0.0};
  m.lift_height_m = 0.03;
  m.lift_slide_m[2] = {0.01, -0.02};
  const Vec2 p{-0.08, 0.1};
  // Other legs (and no leg) keep the thesis path.
  assert_near(m.swing_point(p, 1.0 / 6, 1).z, 0.015, 1e-12);
  assert_near(m.swing_point(p, 1.0 / 6).x, p.x, 1e-12);
  assert_false(m.sliding(1.0 / 12, 1));
  // Leg 2 slides on the floor to the slide's end in the first half of the lift part ...
  Vec3 q = m.swing_point(p, 1.0 / 12, 2);
  assert_near(q.x, p.x + 0.005, 1e-12); assert_near(q.y, p.y - 0.01, 1e-12); assert_near(q.z, 0.0, 1e-12);
  q = m.swing_point(p, 1.0 / 6, 2);
  assert_near(q.x, p.x + 0.01, 1e-12); assert_near(q.y, p.y - 0.02, 1e-12); assert_near(q.z, 0.0, 1e-12);
  assert_false(m.sliding(0.0, 2));
  assert_true(m.sliding(1.0 / 12, 2));
  assert_true(m.sliding(1.0 / 6, 2));
  assert_false(m.sliding(1.0 / 6 + 1e-9, 2));
  // ... rises straight up from there, and the traverse blends the offset out to the same landing.
  q = m.swing_point(p, 1.0 / 4, 2);
  assert_near(q.x, p.x + 0.01, 1e-12); assert_near(q.z, 0.015, 1e-12);
  q = m.swing_point(p, 1.0 / 3, 2);
  assert_near(q.x, p.x + 0.01, 1e-12); assert_near(q.y, p.y - 0.02, 1e-12); assert_near(q.z, 0.03, 1e-12);
  q = m.swing_point(p, 0.5, 2);
  assert_near(q.x, p.x + 0.03 + 0.005, 1e-12); assert_near(q.y, p.y - 0.01, 1e-12); assert_near(q.z, 0.03, 1e-12);
  q = m.swing_point(p, 2.0 / 3, 2);
  assert_near(q.x, p.x + 0.06, 1e-12); assert_near(q.y, p.y, 1e-12);
  q = m.swing_point(p, 1.0, 2);
  assert_near(q.x, p.x + 0.06, 1e-12); assert_near(q.y, p.y, 1e-12); assert_near(q.z, 0.0, 1e-12);
}

// The anticlockwise spin of tables/selection.json before lift-off slides (refine_spin, objective
// cycle, centre under the body): feet 1 and 3 lift with the CoM 3.2 mm outside their triangles.
std::array<Vec2, kFeet> ccw_feet() {
  return {Vec2{0.110026, 0.110026}, Vec2{-0.11988079576953614, 0.12781176050285142},
          Vec2{-0.08926282941913527, -0.10605883811291311}, Vec2{0.13138191369253507, -0.11897599437387207}};
}
CycleMotion ccw_motion() {
  CycleMotion m;
  m.spin = true;
  m.beta_rad = 10.0 * kPi / 180.0;
  m.centre_m = {0.011659683077313332, 0.003354826864818277};
  return m;
}

void lift_slides_carry_the_com_into_the_triangle_before_lifting(void**) {
  const GaitSequence ccw{1, 2, 3, 4};
  const TransitionMargins plain = transition_margins(kin(), ccw_feet(), ccw, ccw_motion());
  assert_true(plain.feasible);
  assert_true(plain.lift_m < -0.003);
  std::array<double, kFeet> lift{};
  const CycleMotion slid = choose_lift_slides(kin(), ccw_feet(), ccw, ccw_motion(), 0.003, 0.03, &lift);
  double worst = 1.0, longest = 0.0;
  for (int leg = 0; leg < kFeet; ++leg) {
    const double len = std::hypot(slid.lift_slide_m[leg].x, slid.lift_slide_m[leg].y);
    longest = std::max(longest, len);
    assert_true(len <= 0.03 + 1e-12);
    worst = std::min(worst, lift[leg]);
    if (len == 0.0) assert_true(lift[leg] >= 0.003);  // no slide only where the plain lift meets the target
  }
  assert_true(longest > 0.02);
  assert_true(worst > 0.0015);  // every foot now lifts with the CoM inside (the plain lift: -3.2 mm)
  // transition_margins judges the lift where the slide ends; the cycle stays feasible, the slide
  // samples are on the floor and neither fail nor count as tipping.
  const TransitionMargins with = transition_margins(kin(), ccw_feet(), ccw, slid);
  assert_near(with.lift_m, worst, 1e-9);
  const PathResult r = evaluate_cycle(kin(), ccw_feet(), ccw, slid, quick());
  if (!r.feasible) fail_msg("infeasible: %s", r.failure.c_str());
  assert_true(r.closure_error_rad < 1e-9);
  int sliding = 0;
  for (const PathSample& s : r.samples) {
    if (!s.sliding) continue;
    ++sliding;
    assert_false(s.tipping);
    assert_near(s.swing_foot_m.z, 0.0, 1e-12);
  }
  assert_true(sliding >= 3 * 2);  // three feet slide, >= 2 samples each at 5 per part
  // The same cycle without slides lifts foot 1 at -3.2 mm: its first lift sample tips.
  const PathResult p = evaluate_cycle(kin(), ccw_feet(), ccw, ccw_motion(), quick());
  assert_true(p.samples.front().margin_m < -0.003);
}

void known_crawl_cycle_is_feasible_and_closes(void**) {
  // The best transition-margin candidate for [1,3,4,2], a = (0.06, 0) m (test_search_stance).
  const std::array<Vec2, kFeet> feet = grid_feet(GridCoords{8, 8, 6, 8, 5, 6});
  CycleMotion m;
  m.step_m = {4 * make_grid(kin().description(), GridParams{}).spacing_m, 0.0};
  const PathResult r = evaluate_cycle(kin(), feet, GaitSequence{1, 3, 4, 2}, m, quick());
  if (!r.feasible) fail_msg("infeasible: %s", r.failure.c_str());
  assert_int_equal(r.samples.size(), 1 + 4 * 15);
  assert_true(r.closure_error_rad < 1e-9);
  assert_true(r.max_stance_drift_m < 1e-9);
  assert_true(r.min_clearance_m >= kin().description().min_clearance_m);
  // A crossing gait tips before the opposing-foot transitions: in the swings of foot 1 (before
  // foot 3 lifts) and of foot 4 (before foot 2), and nowhere else.
  bool tipped_in[4] = {false, false, false, false};
  for (const PathSample& s : r.samples) tipped_in[s.step] = tipped_in[s.step] || s.tipping;
  assert_true(tipped_in[0]);
  assert_false(tipped_in[1]);
  assert_true(tipped_in[2]);
  assert_false(tipped_in[3]);
  assert_true(r.tipping_fraction > 0 && r.tipping_fraction < 0.5);
  assert_true(r.avg_margin_tip_zero_m > r.avg_margin_m);
  assert_true(r.avg_margin_m > 0.005 && r.avg_margin_m < 0.02);
  assert_false(r.meets_avg_margin);
  // Periodic joint trajectory: the last sample repeats the first.
  for (int j = 0; j < 6; ++j) assert_near(r.samples.front().q_rad[j], r.samples.back().q_rad[j], 1e-9);
}

void clockwise_spin_closes_its_cycle(void**) {
  // Found by `crawl6-gait spin --beta-deg 22.5` on the full 9^6 table.
  const std::array<Vec2, kFeet> feet = grid_feet(GridCoords{5, 1, 4, 2, 6, 5});
  CycleMotion m;
  m.spin = true;
  m.beta_rad = -kPi / 8;
  const PathResult r = evaluate_cycle(kin(), feet, GaitSequence{1, 4, 3, 2}, m, quick());
  if (!r.feasible) fail_msg("infeasible: %s", r.failure.c_str());
  assert_true(r.closure_error_rad < 1e-9);
  for (int j = 0; j < 6; ++j) assert_near(r.samples.front().q_rad[j], r.samples.back().q_rad[j], 1e-9);
}

void failures_name_the_step_and_phase(void**) {
  const std::array<Vec2, kFeet> feet = grid_feet(GridCoords{8, 8, 6, 8, 5, 6});
  CycleMotion m;
  m.step_m = {4 * make_grid(kin().description(), GridParams{}).spacing_m, 0.0};
  m.lift_height_m = 0.12;  // far beyond the leg's reach with three feet down
  const PathResult r = evaluate_cycle(kin(), feet, GaitSequence{1, 3, 4, 2}, m, quick());
  assert_false(r.feasible);
  if (r.failure.find("step 1 (foot 1) at s = ") != 0) fail_msg("failure '%s'", r.failure.c_str());
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(swing_path_follows_eq_3_4_with_smoothing),
      cmocka_unit_test(lift_slide_moves_on_the_floor_then_lifts_and_fades_out),
      cmocka_unit_test(lift_slides_carry_the_com_into_the_triangle_before_lifting),
      cmocka_unit_test(known_crawl_cycle_is_feasible_and_closes),
      cmocka_unit_test(clockwise_spin_closes_its_cycle),
      cmocka_unit_test(failures_name_the_step_and_phase),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
