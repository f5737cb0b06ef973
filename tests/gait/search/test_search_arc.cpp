// Tests of the arc (turning crawl) gaits: where the centre goes, the rigid motion relating the four
// transition points, and the arc search on a small real grid (grid layouts and the refinement).
#include <algorithm>
#include <cmath>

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

double wrap_pi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The floor point at `off` (base frame) from the base of stance r.
Vec2 body_point(const IkResult& r, const Vec2& off) {
  const double y = yaw_rad(r);
  return {r.base.position_m.x() + std::cos(y) * off.x - std::sin(y) * off.y,
          r.base.position_m.y() + std::sin(y) * off.x + std::cos(y) * off.y};
}

const std::array<Vec2, kFeet> kHome{{{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}}};

void the_centre_lies_on_the_side_the_base_turns_toward_at_the_chord_radius(void**) {
  const double step = 0.06, turn = 10 * kPi / 180;
  const double r = step / (2 * std::sin(turn / 2));
  struct Case {
    double step_m, turn_rad, want_y;
  };
  for (const Case& c : {Case{step, turn, r}, Case{step, -turn, -r}, Case{-step, turn, -r}, Case{-step, -turn, r}}) {
    const Vec2 o = arc_centre_offset_m(c.step_m, c.turn_rad);
    assert_near(o.x, 0.0, 0.0);
    assert_near(o.y, c.want_y, 1e-12);
  }
  // The base point at the origin turned about that centre moves the chord |step| along +-x first.
  const Vec2 o = arc_centre_offset_m(step, turn);
  const Vec2 moved = turned({0, 0}, o, turn);
  assert_near(std::hypot(moved.x, moved.y), step, 1e-12);
  assert_true(moved.x > 0 && moved.y > 0);  // forward, drifting to the left it turns toward
  const Vec2 back = turned({0, 0}, arc_centre_offset_m(-step, turn), turn);
  assert_true(back.x < 0);
  for (const auto& bad : {std::array<double, 2>{0.0, turn}, std::array<double, 2>{step, 0.0}}) {
    bool threw = false;
    try {
      arc_centre_offset_m(bad[0], bad[1]);
    } catch (const std::invalid_argument&) {
      threw = true;
    }
    assert_true(threw);
  }
}

// Each swing moves one foot by the same rigid motion (a turn about the centre); after the four
// steps the whole stance, and with it the base, has moved by that motion: the base turns by the
// turn per cycle and moves the chord, and the motor angles repeat (the cycle closes).
void the_four_transition_points_are_related_by_one_rigid_motion(void**) {
  const double step = 0.06;
  for (double turn_deg : {10.0, -10.0, 5.0}) {
    for (const char* seq_name : {"1342", "1243"}) {
      const double s = seq_name[1] == '3' ? step : -step;
      const double turn = turn_deg * kPi / 180;
      const IkResult tp0 = stance(kHome);
      assert_true(tp0.feasible());
      CycleMotion m;
      m.spin = true;
      m.beta_rad = turn;
      m.centre_m = body_point(tp0, arc_centre_offset_m(s, turn));
      const GaitSequence seq = parse_gait(seq_name);
      std::array<Vec2, kFeet> feet = kHome;
      for (int k = 0; k < kFeet; ++k) {
        const int leg = seq[k] - 1;
        const Vec2 want = turned(feet[leg], m.centre_m, turn);
        feet[leg] = m.land(feet[leg]);
        assert_near(feet[leg].x, want.x, 1e-12);
        assert_near(feet[leg].y, want.y, 1e-12);
        // Transition point k+1: feet already moved are turned, the others where they were.
        for (int f = 0; f < kFeet; ++f) {
          const bool moved = std::find(seq.begin(), seq.begin() + k + 1, f + 1) != seq.begin() + k + 1;
          const Vec2 w = moved ? turned(kHome[f], m.centre_m, turn) : kHome[f];
          assert_near(feet[f].x, w.x, 1e-12);
          assert_near(feet[f].y, w.y, 1e-12);
        }
      }
      // Rigid: every pairwise distance kept.
      for (int a = 0; a < kFeet; ++a)
        for (int b = a + 1; b < kFeet; ++b)
          assert_near(std::hypot(feet[a].x - feet[b].x, feet[a].y - feet[b].y),
                      std::hypot(kHome[a].x - kHome[b].x, kHome[a].y - kHome[b].y), 1e-12);
      const IkResult tp4 = stance(feet);
      assert_true(tp4.feasible());
      for (int j = 0; j < 6; ++j) assert_near(tp4.q_rad[j], tp0.q_rad[j], 1e-8);
      assert_near(wrap_pi(yaw_rad(tp4) - yaw_rad(tp0)), turn, 1e-8);
      const Vec2 d{tp4.base.position_m.x() - tp0.base.position_m.x(), tp4.base.position_m.y() - tp0.base.position_m.y()};
      assert_near(std::hypot(d.x, d.y), step, 1e-8);
      // In the TP0 base frame the chord points along +-x, turned by half the turn.
      const double y0 = yaw_rad(tp0);
      const double fx = std::cos(y0) * d.x + std::sin(y0) * d.y, fy = -std::sin(y0) * d.x + std::cos(y0) * d.y;
      assert_true(s > 0 ? fx > 0.99 * step : fx < -0.99 * step);
      assert_near(std::atan2(fy, fx), s > 0 ? turn / 2 : wrap_pi(kPi + turn / 2), 1e-8);
    }
  }
}

// The grid trials' transition criterion recomputed from scratch (as the spin test does): every
// feasible layout with the CoM in SP_1, the centre at the offset from its own TP0 base, the three
// turned transitions feasible with the CoM in SP of the next foot.
uint64_t brute_force_passes(const ConfigTable& t, const GaitSequence& seq, double step, double turn) {
  const GridDefinition& g = t.id.grid;
  uint64_t n = 0;
  for (uint32_t I = 0; I < t.records.size(); ++I) {
    if (!t.records[I].has(kFeasible) || !t.records[I].in_support(1)) continue;
    const std::array<Vec2, kFeet> f = g.feet_xy_m(grid_coords(I, g.n));
    n += turned_transitions_pass(f, seq, body_point(stance(f), arc_centre_offset_m(step, turn)), turn);
  }
  return n;
}

// On a 3^6 table of the reference robot: the grid trials pass by the criterion above, the grid
// candidates carry a centre at the arc's offset from their own TP0 base, the refined one (off the
// grid, kNoConfig) too, and the list is ranked.
void arc_search_centres_every_candidate_on_its_body_and_ranks_them(void**) {
  const ConfigTable t = small_real_table(3);
  const GridDefinition& g = t.id.grid;
  ArcOptions ao;
  ao.grid_k = 6;
  ao.refine.starts = 2;  // short under ASan and qemu
  ao.refine.samples_per_part = 1;
  ao.refine.initial_step_m = 0.004;
  ao.refine.final_step_m = 1e-3;
  ao.refine.objective = SpinObjective::liftoff;
  PathOptions o;
  o.samples_per_part = 4;
  o.ranking = PathRanking::nominal;
  // Short and gentle: the 3^6 grid is coarse (6 cm spacing) and few of its layouts pass. 2 cm and
  // 3 deg pass several both on the host (4) and on armhf (3): at 1 cm and 2 deg only one layout
  // passed on the host and none under qemu-arm (the table's round-off differs between the two).
  const double step = 0.02, turn = 3 * kPi / 180;
  const Vec2 off = arc_centre_offset_m(step, turn);
  GridCoords c;
  c.fill(g.n / 2);
  const ArcSearch a = search_arc(kin(), t, g.feet_xy_m(c), parse_gait("1342"), step, turn, ao, o, 1);
  const uint64_t want = brute_force_passes(t, parse_gait("1342"), step, turn);
  print_message("grid: %llu trials, %llu pass (brute force %llu), %zu simulated; refined %s\n",
                static_cast<unsigned long long>(a.grid_trials), static_cast<unsigned long long>(a.grid_transition_feasible),
                static_cast<unsigned long long>(want), a.grid_paths, a.refined.found ? "feasible" : "none");
  assert_true(want > 0);
  assert_int_equal(a.grid_transition_feasible, want);
  assert_int_equal(a.grid_paths, std::min<uint64_t>(want, 6));
  assert_true(a.grid_trials > 0);
  assert_int_equal(a.paths.size(), a.grid_paths + 1);
  assert_true(a.grid_paths <= 6);
  int refined = 0;
  for (size_t i = 0; i < a.paths.size(); ++i) {
    const PathResult& r = a.paths[i];
    assert_true(r.motion.spin);
    assert_near(r.motion.beta_rad, turn, 0.0);
    refined += r.initial == kNoConfig;
    const Vec2 want = body_point(stance(r.initial_feet_m), off);
    assert_near(r.motion.centre_m.x, want.x, 1e-9);
    assert_near(r.motion.centre_m.y, want.y, 1e-9);
    if (i > 0) assert_false(ranks_before(r, a.paths[i - 1], o.ranking));
  }
  assert_int_equal(refined, 1);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_centre_lies_on_the_side_the_base_turns_toward_at_the_chord_radius),
      cmocka_unit_test(the_four_transition_points_are_related_by_one_rigid_motion),
      cmocka_unit_test(arc_search_centres_every_candidate_on_its_body_and_ranks_them),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
