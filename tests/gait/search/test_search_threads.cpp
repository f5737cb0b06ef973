// Thread-count independence of gait/search (host only: qemu-arm in this project's armhf test runs
// crashes on the first std::thread, so the other search tests run single-threaded there): table
// bytes, an interrupted two-thread run resumed, sample counts, real-IK records (with the
// prefilter too, and resumed), path ranking.
#include <algorithm>
#include <atomic>
#include <string>
#include <utility>
#include <vector>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/config_eval.h"
#include "gait/search/path_eval.h"
#include "gait/search/sample_eval.h"
#include "gait/search/stance_solver.h"
#include "search_fixtures.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using namespace crawl6::gait::search::testing;

namespace {

const crawl6::gait::Kinematics& kin() {
  static const crawl6::gait::Kinematics k(crawl6::gait::test::reference());
  return k;
}

ConfigTable synthetic_run(int n, int threads, const std::atomic<bool>* stop = nullptr, ConfigTable* resume = nullptr) {
  ConfigTable t = resume ? *resume : make_table(TableIdentity{"00000000000000aa", small_grid(n)});
  EvalOptions opt;
  opt.threads = threads;
  opt.stop = stop;
  evaluate_configs(&t, synthetic_factory(t.id.grid), opt);
  return t;
}

void table_bytes_do_not_depend_on_thread_count(void**) {
  const ConfigTable a = synthetic_run(4, 1), b = synthetic_run(4, 2), c = synthetic_run(4, 5);
  const size_t bytes = a.records.size() * sizeof(ConfigRecord);
  assert_memory_equal(a.records.data(), b.records.data(), bytes);
  assert_memory_equal(a.records.data(), c.records.data(), bytes);
}

void interrupted_two_thread_run_resumes_to_the_same_bytes(void**) {
  const ConfigTable full = synthetic_run(4, 1);
  std::atomic<bool> stop{false};
  ConfigTable part = make_table(full.id);
  EvalOptions opt;
  opt.threads = 2;
  opt.stop = &stop;
  std::atomic<int> solves{0};
  class Counting : public SyntheticSolver {
   public:
    Counting(double s, std::atomic<int>* n, std::atomic<bool>* stop) : SyntheticSolver(s), n_(n), stop_(stop) {}
    ConfigRecord solve_warm(const FeetXY& f) override {
      if (++*n_ == 1500) *stop_ = true;
      return SyntheticSolver::solve_warm(f);
    }

   private:
    std::atomic<int>* n_;
    std::atomic<bool>* stop_;
  };
  const double spacing = part.id.grid.spacing_m;
  const EvalStats st =
      evaluate_configs(&part, [&] { return std::make_unique<Counting>(spacing, &solves, &stop); }, opt);
  assert_true(st.interrupted);
  assert_false(part.complete());
  const ConfigTable done = synthetic_run(4, 2, nullptr, &part);
  assert_true(done.complete());
  assert_memory_equal(done.records.data(), full.records.data(), full.records.size() * sizeof(ConfigRecord));
}

void sample_counts_do_not_depend_on_thread_count(void**) {
  const ConfigTable t = synthetic_table(4, 99);
  SampleOptions one;
  one.threads = 1;
  one.gaits = all_gait_sequences();
  SampleOptions three = one;
  three.threads = 3;
  const SampleResult a = evaluate_samples(t, one), b = evaluate_samples(t, three);
  assert_int_equal(a.cells.size(), b.cells.size());
  for (size_t i = 0; i < a.cells.size(); ++i) {
    assert_int_equal(a.cells[i].feasible, b.cells[i].feasible);
    assert_int_equal(a.cells[i].stable, b.cells[i].stable);
    assert_int_equal(a.cells[i].best_initial, b.cells[i].best_initial);
    assert_true(a.cells[i].best_margin_m == b.cells[i].best_margin_m);
  }
}

void real_ik_records_do_not_depend_on_thread_count(void**) {
  GridParams p;
  p.n = 3;
  const GridDefinition g = make_grid(kin().description(), p);
  auto run = [&](int threads) {
    ConfigTable t = make_table(TableIdentity{kin().description().content_hash, g});
    for (size_t c = 0; c < t.chunks.size(); ++c) t.chunk_done[c] = (c == 4) ? 0 : 1;  // one chunk: quick under ASan
    EvalOptions opt;
    opt.threads = threads;
    evaluate_configs(&t, stance_solver_factory(kin()), opt);
    return t;
  };
  const ConfigTable a = run(1), b = run(2);
  assert_int_equal(a.evaluated_count(), 81);
  assert_memory_equal(a.records.data(), b.records.data(), a.records.size() * sizeof(ConfigRecord));
}

void prefiltered_records_do_not_depend_on_thread_count_or_resume(void**) {
  GridParams p;
  p.n = 5;  // spacing 0.03 m: the prefilter predicts across one grid step
  const GridDefinition g = make_grid(kin().description(), p);
  const std::vector<size_t> chunks{2, 12, 20, 21};
  auto run = [&](int threads, const std::vector<size_t>& now, ConfigTable* resume) {
    ConfigTable t = resume ? *resume : make_table(TableIdentity{kin().description().content_hash, g});
    if (!resume) {
      for (size_t c = 0; c < t.chunks.size(); ++c) t.chunk_done[c] = 1;
      for (size_t c : chunks) t.chunk_done[c] = 0;
    }
    std::vector<uint8_t> later(t.chunks.size(), 0);
    for (size_t c : chunks)
      if (std::find(now.begin(), now.end(), c) == now.end() && !t.chunk_done[c]) later[c] = 1;
    for (size_t c = 0; c < t.chunks.size(); ++c)
      if (later[c]) t.chunk_done[c] = 1;  // held back: "not reached before the interruption"
    EvalOptions opt;
    opt.threads = threads;
    const EvalStats st = evaluate_configs(&t, stance_solver_factory(kin()), opt);
    for (size_t c = 0; c < t.chunks.size(); ++c)
      if (later[c]) t.chunk_done[c] = 0;
    return std::make_pair(t, st.rejected);
  };
  const auto [a, rejected] = run(1, chunks, nullptr);
  const auto [b, rejected_b] = run(2, chunks, nullptr);
  auto [part, r1] = run(2, {12, 21}, nullptr);
  const auto [resumed, r2] = run(2, chunks, &part);
  assert_true(rejected > 0);
  assert_int_equal(rejected, rejected_b);
  assert_int_equal(rejected, r1 + r2);
  assert_true(resumed.complete());
  const size_t bytes = a.records.size() * sizeof(ConfigRecord);
  assert_memory_equal(a.records.data(), b.records.data(), bytes);
  assert_memory_equal(a.records.data(), resumed.records.data(), bytes);
}

void path_ranking_does_not_depend_on_thread_count(void**) {
  const ConfigTable t = synthetic_table(5, 21);
  const GaitSequence g{1, 3, 4, 2};
  for (PathRanking ranking : {PathRanking::nominal, PathRanking::robust}) {
    PathOptions quick;
    quick.samples_per_part = 3;
    quick.ranking = ranking;
    const auto a = evaluate_paths(kin(), t, g, StepVector{1, 0}, 3, quick, 1);
    const auto b = evaluate_paths(kin(), t, g, StepVector{1, 0}, 3, quick, 2);
    assert_int_equal(a.size(), 3);
    assert_int_equal(b.size(), 3);
    for (size_t i = 0; i < a.size(); ++i) {
      assert_int_equal(a[i].initial, b[i].initial);
      assert_true(a[i].avg_margin_m == b[i].avg_margin_m);
      assert_true(a[i].robustness.robust_worst_margin_m == b[i].robustness.robust_worst_margin_m);
      assert_string_equal(a[i].failure.c_str(), b[i].failure.c_str());
      if (i > 0) assert_false(ranks_before(a[i], a[i - 1], ranking));
      if (ranking == PathRanking::nominal && i > 0 && a[i].feasible == a[i - 1].feasible)
        assert_true(a[i - 1].avg_margin_m >= a[i].avg_margin_m);
    }
  }
}

void spin_refinement_does_not_depend_on_thread_count(void**) {
  const std::array<Vec2, kFeet> home{{{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}}};
  SpinRefineOptions ro;
  ro.starts = 2;
  ro.samples_per_part = 1;
  ro.initial_step_m = 0.004;
  ro.final_step_m = 2e-3;
  PathOptions quick;
  quick.samples_per_part = 3;
  const SpinRefinement a = refine_spin(kin(), home, GaitSequence{1, 4, 3, 2}, -0.17, ro, quick, 1);
  const SpinRefinement b = refine_spin(kin(), home, GaitSequence{1, 4, 3, 2}, -0.17, ro, quick, 2);
  assert_true(a.worst_margin_m == b.worst_margin_m);
  assert_int_equal(a.evaluations, b.evaluations);
  for (int f = 0; f < kFeet; ++f)
    assert_true(a.best.initial_feet_m[f].x == b.best.initial_feet_m[f].x && a.best.initial_feet_m[f].y == b.best.initial_feet_m[f].y);
  assert_true(a.best.motion.centre_m.x == b.best.motion.centre_m.x && a.best.motion.centre_m.y == b.best.motion.centre_m.y);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(table_bytes_do_not_depend_on_thread_count),
      cmocka_unit_test(interrupted_two_thread_run_resumes_to_the_same_bytes),
      cmocka_unit_test(sample_counts_do_not_depend_on_thread_count),
      cmocka_unit_test(real_ik_records_do_not_depend_on_thread_count),
      cmocka_unit_test(prefiltered_records_do_not_depend_on_thread_count_or_resume),
      cmocka_unit_test(path_ranking_does_not_depend_on_thread_count),
      cmocka_unit_test(spin_refinement_does_not_depend_on_thread_count),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
