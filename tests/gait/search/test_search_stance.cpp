// Tests of gait/search/stance_solver with the real kinematics of the reference robot: the standing
// configuration, a small grid with foot errors below
// 1e-6 m, and a known feasible crawl ([1,3,4,2], a = (0.06, 0) m) reproduced at its four
// transition configurations; the prefilter against the full evaluation, record by record.
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/config_eval.h"
#include "gait/search/stance_solver.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;

namespace {

const crawl6::gait::RobotDescription& robot() { return crawl6::gait::test::reference(); }

const crawl6::gait::Kinematics& kin() {
  static const crawl6::gait::Kinematics k(robot());
  return k;
}

void standing_configuration_solves_to_the_standing_pose(void**) {
  GridParams p;
  p.n = 3;
  const GridDefinition g = make_grid(robot(), p);
  StanceSolver s(kin());
  const ConfigRecord r = s.solve_cold(g.feet_xy_m(GridCoords{1, 1, 1, 1, 1, 1}));
  assert_true(r.has(kIkOk) && r.has(kWithinLimits) && r.has(kClearanceOk));
  assert_int_equal(r.limit_mask, 0);
  assert_int_equal(r.branch, 0);
  for (int j = 0; j < 6; ++j) assert_near(r.motor_rad[j], robot().standing_pose_rad[j], 1e-4);
  assert_true(r.ik_residual_m < 1e-6f);
  // The masses are 180-degree symmetric, so the CoM sits where the diagonals cross: on the long
  // diagonal of every support triangle.
  for (int f = 0; f < 4; ++f) assert_near(r.margin_m[f], 0.0, 1e-3f);
}

void small_grid_solves_exactly(void**) {
  GridParams p;
  p.n = 3;
  const GridDefinition g = make_grid(robot(), p);
  // Two of the nine snake chunks (162 configurations): enough to cross from reachable stances into
  // the joint limits, few enough for ASan and qemu runs.
  auto run = [&](int threads) {
    ConfigTable t = make_table(TableIdentity{robot().content_hash, g});
    for (size_t c = 0; c < t.chunks.size(); ++c) t.chunk_done[c] = (c == 3 || c == 4) ? 0 : 1;
    EvalOptions opt;
    opt.threads = threads;
    evaluate_configs(&t, stance_solver_factory(kin()), opt);
    return t;
  };
  const ConfigTable a = run(1);  // 1 vs 2 threads: test_search_threads (host only)
  assert_true(a.complete());
  assert_int_equal(a.evaluated_count(), 162);
  uint64_t feasible = 0, outside = 0;
  for (const ConfigRecord& r : a.records) {
    if (!r.has(kEvaluated)) continue;
    if (!r.has(kFeasible)) {
      outside += r.has(kIkOk) && !r.has(kWithinLimits);
      continue;
    }
    ++feasible;
    if (!(r.ik_residual_m <= 1e-6f)) fail_msg("foot error %g m", static_cast<double>(r.ik_residual_m));
  }
  print_message("%llu feasible, %llu beyond the limits\n", static_cast<unsigned long long>(feasible),
                static_cast<unsigned long long>(outside));
  assert_true(feasible > 10);  // the 3^6 grid spans +-0.06 m around the standing feet
  assert_true(outside > 0);    // and reaches past the joint limits somewhere
}

void known_feasible_crawl_is_reproduced(void**) {
  // Found by `crawl6-gait candidates --gait 1342 --step 4,0` on the full 9^6 grid: the best
  // transition-point margin of the reference robot for a = (0.06, 0) m, about 2.7 mm.
  const GridDefinition g = make_grid(robot(), GridParams{});
  const uint32_t initial = config_index(GridCoords{8, 8, 6, 8, 5, 6}, 9);
  const GaitSequence gait{1, 3, 4, 2};
  Transitions tr;
  assert_true(transition_indices(initial, StepVector{4, 0}, gait, 9, &tr));
  float worst = 1.0f;
  for (int k = 0; k < 4; ++k) {
    StanceSolver s(kin());
    const ConfigRecord r = s.solve_cold(g.feet_xy_m(grid_coords(tr.index[k], 9)));
    assert_true(r.has(kIkOk) && r.has(kWithinLimits) && r.has(kClearanceOk));
    assert_true(r.in_support(tr.next_foot[k]));
    worst = std::fmin(worst, r.margin_m[tr.next_foot[k] - 1]);
  }
  assert_true(worst > 0.002f && worst < 0.0035f);
}

// Evaluates the given chunks of `g` with and without the prefilter (one thread) and checks the
// contract record by record: a rejected configuration is one the full evaluation finds infeasible
// and stores nothing else; every other record is the same bytes. Returns the rejected count.
uint64_t prefilter_matches_full_evaluation(const GridDefinition& g, const std::vector<size_t>& chunks) {
  auto run = [&](bool prefilter) {
    ConfigTable t = make_table(TableIdentity{robot().content_hash, g});
    for (size_t c = 0; c < t.chunks.size(); ++c) t.chunk_done[c] = 1;
    for (size_t c : chunks) t.chunk_done[c] = 0;
    EvalOptions opt;
    opt.threads = 1;
    opt.prefilter = prefilter;
    const EvalStats st = evaluate_configs(&t, stance_solver_factory(kin()), opt);
    if (!prefilter) assert_int_equal(st.rejected, 0);
    return std::make_pair(std::move(t), st);
  };
  const auto [full, full_st] = run(false);
  const auto [fast, fast_st] = run(true);
  uint64_t rejected = 0, infeasible = 0, feasible = 0;
  for (size_t i = 0; i < full.records.size(); ++i) {
    const ConfigRecord& a = full.records[i];
    const ConfigRecord& b = fast.records[i];
    assert_int_equal(a.has(kEvaluated), b.has(kEvaluated));
    if (!a.has(kEvaluated)) continue;
    assert_int_equal(a.has(kFeasible), b.has(kFeasible));
    infeasible += !a.has(kFeasible);
    feasible += a.has(kFeasible);
    assert_false(a.has(kRejected));
    if (b.has(kRejected)) {
      ++rejected;
      ConfigRecord expect;
      expect.flags = kEvaluated | kRejected;
      assert_memory_equal(&b, &expect, sizeof b);
    } else {
      if (std::memcmp(&a, &b, sizeof a) != 0) fail_msg("record %zu differs with the prefilter", i);
    }
  }
  assert_int_equal(fast_st.rejected, rejected);
  print_message("%zu chunks: %llu feasible, %llu infeasible, %llu rejected by the prefilter\n", chunks.size(),
                static_cast<unsigned long long>(feasible), static_cast<unsigned long long>(infeasible),
                static_cast<unsigned long long>(rejected));
  assert_true(feasible > 0);
  return rejected;
}

void prefilter_keeps_every_feasible_record(void**) {
  GridParams p;
  p.n = 5;  // spacing 0.03 m: one grid step is within the prefilter's reach
  const GridDefinition g = make_grid(robot(), p);
  const uint64_t rejected = prefilter_matches_full_evaluation(g, {2, 12, 20});
  assert_true(rejected > 10);  // exercised, if rarely: most 0.03 m steps are too long to predict
}

void prefilter_keeps_every_feasible_record_on_a_shifted_wide_grid(void**) {
  // The 9^6 grid's spacing (0.015 m) over a 0.09 m range, every foot grid shifted outward by
  // 0.04 m: most configurations lie beyond the limits, where the prefilter does its work.
  GridParams p;
  p.n = 7;
  p.range_m = 0.09;
  GridDefinition g = make_grid(robot(), p);
  for (Vec2& o : g.origin_m) {
    o.x += o.x < 0 ? -0.04 : 0.04;
    o.y += o.y < 0 ? -0.04 : 0.04;
  }
  const uint64_t rejected = prefilter_matches_full_evaluation(g, {0, 17, 30});
  assert_true(rejected > 1000);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(standing_configuration_solves_to_the_standing_pose),
      cmocka_unit_test(small_grid_solves_exactly),
      cmocka_unit_test(known_feasible_crawl_is_reproduced),
      cmocka_unit_test(prefilter_keeps_every_feasible_record),
      cmocka_unit_test(prefilter_keeps_every_feasible_record_on_a_shifted_wide_grid),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
