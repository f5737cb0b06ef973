// Tests of the spinning gaits (5.1.2): the sign of beta, time reversal of a spin cycle, and the
// spin search's transition criterion checked by brute force against the cycle simulation.
//
// Why they exist: the 9^6 search finds clockwise [1,4,3,2] spins but no anticlockwise [1,2,3,4]
// one. These tests separate a bug (sign, rotation, which triangle is checked) from the robot's
// chirality: a quasi-static cycle played backwards is quasi-static with the same poses, but the
// thesis's transition criterion (CoM at TP_k in SP of the next foot to lift) becomes "CoM at
// touch-down in SP of the foot that just landed" -- the reverse fails where the forward tips.
#include <cmath>
#include <string>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/config_eval.h"
#include "gait/search/path_eval.h"
#include "gait/search/stance_solver.h"
#include "gait/statics.h"
#include "tests/gait/gait_test_support.h"
#include "tests/gait/search/rotation_fixtures.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using crawl6::gait::IkResult;
using namespace crawl6::gait::search::testing;

namespace {

constexpr double kPi = 3.14159265358979323846;

PathOptions quick() {
  PathOptions o;
  o.samples_per_part = 5;
  return o;
}

void positive_beta_turns_anticlockwise_seen_from_above(void**) {
  CycleMotion m;
  m.spin = true;
  m.beta_rad = kPi / 2;
  m.centre_m = {0.01, -0.02};
  const Vec2 l = m.land({0.11, -0.02});  // on +x of the centre -> on +y of it
  assert_near(l.x, 0.01, 1e-12);
  assert_near(l.y, 0.08, 1e-12);
  // The whole stance turned by +beta: the base yaws by +beta about +z (z up), same motor angles.
  const std::array<Vec2, kFeet> home{{{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}}};
  std::array<Vec2, kFeet> t = home;
  m.beta_rad = 0.2;
  for (Vec2& f : t) f = m.land(f);
  const IkResult a = stance(home), b = stance(t);
  assert_true(a.feasible() && b.feasible());
  assert_near(yaw_rad(b) - yaw_rad(a), 0.2, 1e-9);
  for (int j = 0; j < 6; ++j) assert_near(a.q_rad[j], b.q_rad[j], 1e-9);
}

// The chirality behind the asymmetry: turning foot 1 of the home stance by +-22.5 deg about the
// centre leaves the CoM within 2 mm of the long diagonal through foot 1 (so the transition margin of
// the neighbour that lifts next is tiny either way), and the base yaws differently in the two
// directions (no mirror symmetry).
void turning_one_foot_keeps_the_com_near_its_diagonal_and_yaws_the_base_asymmetrically(void**) {
  const std::array<Vec2, kFeet> home{{{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}}};
  double yaw[2];
  for (int i = 0; i < 2; ++i) {
    const double beta = (i == 0 ? 1 : -1) * kPi / 8;
    std::array<Vec2, kFeet> f = home;
    f[0] = turned(f[0], {0, 0}, beta);
    const IkResult r = stance(f);
    assert_true(r.feasible());
    const auto st = crawl6::gait::stability(kin().description(), r);
    // SP2 and SP4 share the diagonal 1-3: their margins are the CoM's distance to it.
    assert_near(st.sp[1].margin_m, 0.0, 0.002);
    assert_near(st.sp[3].margin_m, 0.0, 0.002);
    assert_true(std::fabs(st.sp[0].margin_m) > 0.01);  // while it is far from the diagonal 2-4
    yaw[i] = yaw_rad(r);
  }
  print_message("base yaw: %+.2f deg (foot 1 +22.5 deg), %+.2f deg (-22.5 deg)\n", yaw[0] * 180 / kPi, yaw[1] * 180 / kPi);
  assert_true(yaw[0] > 0 && yaw[1] < 0);
  assert_true(std::fabs(yaw[0] + yaw[1]) > 2 * kPi / 180);  // a mirror-symmetric robot would give 0
}

// The clockwise spin of test_search_path (from `crawl6-gait spin --beta-deg 22.5`).
std::array<Vec2, kFeet> clockwise_feet() {
  return make_grid(kin().description(), GridParams{}).feet_xy_m(GridCoords{5, 1, 4, 2, 6, 5});
}

void time_reversed_clockwise_spin_is_the_same_motion_anticlockwise(void**) {
  const std::array<Vec2, kFeet> f0 = clockwise_feet();
  const GaitSequence cw{1, 4, 3, 2}, ccw{1, 2, 3, 4};
  CycleMotion m;
  m.spin = true;
  m.beta_rad = -kPi / 8;
  const PathResult fwd = evaluate_cycle(kin(), f0, cw, m, quick());
  if (!fwd.feasible) fail_msg("forward: %s", fwd.failure.c_str());
  // Played backwards the cycle starts at TP1 (foot 1 already turned), lifts 1, 2, 3, 4 and turns
  // each by +beta: [1,2,3,4] anticlockwise.
  std::array<Vec2, kFeet> f1 = f0;
  f1[0] = turned(f0[0], {0, 0}, -kPi / 8);
  CycleMotion r = m;
  r.beta_rad = kPi / 8;
  const PathResult rev = evaluate_cycle(kin(), f1, ccw, r, quick());
  if (!rev.feasible) fail_msg("reversed: %s", rev.failure.c_str());
  const int n = static_cast<int>(fwd.samples.size()) - 1;  // samples per cycle, last = first
  const int per_step = n / 4;
  assert_int_equal(rev.samples.size(), fwd.samples.size());
  for (int i = 0; i <= n; ++i) {
    const PathSample& a = rev.samples[i];
    const PathSample& b = fwd.samples[((per_step - i) % n + n) % n];
    for (int j = 0; j < 6; ++j)
      if (std::fabs(a.q_rad[j] - b.q_rad[j]) > 1e-8) fail_msg("sample %d servo %d: %.12f vs %.12f", i, j + 1, a.q_rad[j], b.q_rad[j]);
    // Between transitions the same foot is in the air: same support triangle, same margin.
    if (i % per_step != 0) {
      assert_int_equal(a.swing_foot, b.swing_foot);
      assert_near(a.margin_m, b.margin_m, 1e-9);
      assert_int_equal(a.tipping, b.tipping);
    }
  }
  // The transition criterion does not survive the reversal: at TP_k the reversed gait lifts the
  // foot the forward one just landed, so it needs the forward's touch-down to be tip-free.
  std::array<Vec2, kFeet> feet = f0;
  double fwd_lift = 1, fwd_touchdown = 1;
  for (int k = 1; k <= 4; ++k) {
    feet[cw[k - 1] - 1] = turned(feet[cw[k - 1] - 1], {0, 0}, -kPi / 8);
    const auto st = crawl6::gait::stability(kin().description(), stance(feet));
    fwd_lift = std::min(fwd_lift, st.sp[cw[k % 4] - 1].margin_m);
    fwd_touchdown = std::min(fwd_touchdown, st.sp[cw[k - 1] - 1].margin_m);
  }
  assert_true(fwd_lift > 0);        // forward: the thesis criterion holds (it was found by it)
  assert_true(fwd_touchdown < -0.01);  // ... because it tips onto every landing foot
}

// search_spin's transition criterion, recomputed from scratch on a small real table: the same
// number of trials pass, and each simulated candidate's margin is the brute-force one.
void spin_search_transition_criterion_matches_brute_force(void**) {
  const ConfigTable t = small_real_table(3);
  const GridDefinition& g = t.id.grid;
  for (const char* name : {"1432", "1234"}) {
    const GaitSequence seq = parse_gait(name);
    const double sign = seq[1] == 2 ? 1.0 : -1.0;
    const std::vector<double> betas{sign * 0.1};
    const std::vector<Vec2> centres{{0, 0}, {g.spacing_m, -g.spacing_m}};
    uint64_t expect = 0, trials = 0;
    for (double beta : betas)
      for (const Vec2& c : centres)
        for (uint32_t I = 0; I < t.records.size(); ++I) {
          const std::array<Vec2, kFeet> f = g.feet_xy_m(grid_coords(I, g.n));
          // The initial layout as the search defines it: feasible on the table with the CoM in SP_1
          // (symmetric layouts put the CoM on a diagonal, margin +-1e-17: the record decides).
          if (!t.records[I].has(kFeasible) || !t.records[I].in_support(1)) continue;
          ++trials;
          expect += turned_transitions_pass(f, seq, c, beta);
        }
    const SpinSearch s = search_spin(kin(), t, seq, betas, centres, 1000, quick(), 1);
    print_message("%s: %llu trials, %llu pass the transition criterion\n", name, static_cast<unsigned long long>(s.trials),
                  static_cast<unsigned long long>(s.transition_feasible));
    assert_int_equal(s.trials, trials);
    assert_int_equal(s.transition_feasible, expect);
    assert_int_equal(s.paths.size(), expect);
  }
}

// The continuous refinement (small budget, objective `cycle`): an anticlockwise [1,2,3,4] cycle that
// passes the path evaluation, whose reported worst margin is the smallest of its samples' and
// transitions' margins.
void refined_anticlockwise_spin_is_feasible_and_reports_its_worst_margin(void**) {
  const std::array<Vec2, kFeet> home{{{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}}};
  SpinRefineOptions ro;
  ro.starts = 2;  // short under ASan and qemu; bench_search runs the real budget
  ro.samples_per_part = 1;
  ro.initial_step_m = 0.004;
  ro.final_step_m = 1e-3;
  ro.objective = SpinObjective::cycle;
  const GaitSequence ccw{1, 2, 3, 4};
  const SpinRefinement r = refine_spin(kin(), home, ccw, 10 * kPi / 180, ro, quick(), 1);
  if (!r.found || !r.best.feasible) fail_msg("not found: %s", r.best.failure.c_str());
  print_message("refined: worst margin %.4f m after %llu evaluations\n", r.worst_margin_m, static_cast<unsigned long long>(r.evaluations));
  assert_true(r.evaluations > 10);
  assert_true(r.best.initial_feet_m[0].x == home[0].x && r.best.initial_feet_m[0].y == home[0].y);
  assert_true(r.best.motion.spin && r.best.motion.beta_rad > 0);
  const TransitionMargins tm = transition_margins(kin(), r.best.initial_feet_m, ccw, r.best.motion);
  assert_true(tm.feasible);
  assert_near(tm.lift_m, r.best.transition_margin_m, 1e-6);
  assert_near(tm.touchdown_m, r.touchdown_margin_m, 1e-12);
  // The objective was evaluated at ro.samples_per_part; re-simulated at that density it is the
  // minimum over the samples and both margins at each transition.
  PathOptions o = quick();
  o.samples_per_part = ro.samples_per_part;
  const PathResult p = evaluate_cycle(kin(), r.best.initial_feet_m, ccw, r.best.motion, o);
  assert_near(std::min({p.min_margin_m, tm.lift_m, tm.touchdown_m}), r.worst_margin_m, 1e-12);
  // Better than the grid's best clockwise spin, which tips by 46 mm.
  assert_true(r.worst_margin_m > -0.02);
  for (int j = 0; j < 6; ++j) assert_near(r.best.samples.front().q_rad[j], r.best.samples.back().q_rad[j], 1e-9);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(positive_beta_turns_anticlockwise_seen_from_above),
      cmocka_unit_test(turning_one_foot_keeps_the_com_near_its_diagonal_and_yaws_the_base_asymmetrically),
      cmocka_unit_test(time_reversed_clockwise_spin_is_the_same_motion_anticlockwise),
      cmocka_unit_test(spin_search_transition_criterion_matches_brute_force),
      cmocka_unit_test(refined_anticlockwise_spin_is_feasible_and_reports_its_worst_margin),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
