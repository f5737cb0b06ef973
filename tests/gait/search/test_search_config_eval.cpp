// Tests of gait/search/config_eval with a synthetic solver: every configuration is evaluated once,
// warm starts come from a one-step neighbour, a stop
// leaves only whole chunks, resuming reproduces the uninterrupted result, and prefilter
// rejections (before a solve or from a solve that gives up) are stored as kRejected records with
// nothing else in them.
#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>

#include "gait/search/config_eval.h"
#include "search_fixtures.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using namespace crawl6::gait::search::testing;

namespace {

ConfigTable evaluated(int n, int threads) {
  ConfigTable t = make_table(TableIdentity{"00000000000000aa", small_grid(n)});
  EvalOptions opt;
  opt.threads = threads;
  const EvalStats st = evaluate_configs(&t, synthetic_factory(t.id.grid), opt);
  assert_int_equal(st.evaluated, t.records.size());
  assert_false(st.interrupted);
  return t;
}

void every_configuration_evaluated_from_a_neighbour(void**) {
  const ConfigTable t = evaluated(4, 1);
  assert_true(t.complete());
  uint64_t cold = 0;
  for (uint32_t I = 0; I < t.records.size(); ++I) {
    const ConfigRecord& r = t.records[I];
    assert_true(r.has(kEvaluated));
    // The synthetic solver stores foot 2's x: the record sits at its own index.
    const auto feet = t.id.grid.feet_xy_m(grid_coords(I, 4));
    assert_near(r.motor_rad[0], static_cast<float>(feet[1].x), 1e-6f);
    assert_int_equal(r.has(kFeasible), r.has(kWithinLimits));
    if (r.motor_rad[5] < 0) {
      ++cold;
    } else {
      assert_true(r.motor_rad[5] == 1.0f);  // warm start exactly one grid step away
    }
  }
  assert_int_equal(cold, snake_chunks(4).size());  // one cold start per chunk
}

// Stops the run from inside the solver after `after` solves, like a Ctrl-C arriving mid-run.
class StoppingSolver : public SyntheticSolver {
 public:
  StoppingSolver(double spacing, std::atomic<bool>* stop, std::atomic<int>* left)
      : SyntheticSolver(spacing), stop_(stop), left_(left) {}
  ConfigRecord solve_warm(const FeetXY& f) override {
    if (--*left_ <= 0) *stop_ = true;
    return SyntheticSolver::solve_warm(f);
  }

 private:
  std::atomic<bool>* stop_;
  std::atomic<int>* left_;
};

void stop_leaves_whole_chunks_and_resume_matches(void**) {
  const int n = 4;
  const ConfigTable full = evaluated(n, 1);
  ConfigTable t = make_table(full.id);
  std::atomic<bool> stop{false};
  std::atomic<int> left{1000};  // chunks are 256 configurations: stops inside the fourth or so
  EvalOptions opt;
  opt.threads = 1;  // the two-thread variant is in test_search_threads (host only)
  opt.stop = &stop;
  const double spacing = t.id.grid.spacing_m;
  const EvalStats st = evaluate_configs(
      &t, [&] { return std::make_unique<StoppingSolver>(spacing, &stop, &left); }, opt);
  assert_true(st.interrupted);
  assert_false(t.complete());
  uint64_t done_chunks = 0;
  for (size_t c = 0; c < t.chunks.size(); ++c) {
    for (uint64_t k = t.chunks[c].begin; k < t.chunks[c].end; ++k) {
      const ConfigRecord& r = t.records[config_index(snake_coords(k, n), n)];
      if (t.chunk_done[c]) {
        assert_true(r.has(kEvaluated));
      } else {
        assert_int_equal(r.flags, 0);  // abandoned chunks are cleared, not half-filled
      }
    }
    done_chunks += t.chunk_done[c];
  }
  assert_true(done_chunks > 0 && done_chunks < t.chunks.size());
  assert_int_equal(st.evaluated, t.evaluated_count());
  // Resume: only the missing chunks are solved and the result equals the uninterrupted run.
  EvalOptions one;
  one.threads = 1;
  const EvalStats rest = evaluate_configs(&t, synthetic_factory(t.id.grid), one);
  assert_int_equal(rest.to_do, t.records.size() - st.evaluated);
  assert_true(t.complete());
  assert_memory_equal(t.records.data(), full.records.data(), t.records.size() * sizeof(ConfigRecord));
}

// Rejects what SyntheticSolver finds outside the limits (foot 4 at x >= 0.15 m) and counts the
// questions; solving afterwards is what the synthetic solver always does.
class RejectingSolver : public SyntheticSolver {
 public:
  RejectingSolver(double spacing, std::atomic<int>* asked) : SyntheticSolver(spacing), asked_(asked) {}
  bool rejects(const FeetXY& f) override {
    ++*asked_;
    return f[3].x >= 0.15;
  }

 private:
  std::atomic<int>* asked_;
};

void prefilter_rejections_are_stored_as_rejected_records(void**) {
  const int n = 4;
  ConfigTable t = make_table(TableIdentity{"00000000000000aa", small_grid(n)});
  std::atomic<int> asked{0};
  const double spacing = t.id.grid.spacing_m;
  auto factory = [&] { return std::make_unique<RejectingSolver>(spacing, &asked); };
  EvalOptions opt;
  opt.threads = 1;
  opt.prefilter = false;
  ConfigTable off = t;
  const EvalStats st_off = evaluate_configs(&off, factory, opt);
  assert_int_equal(asked.load(), 0);  // off: never asked
  assert_int_equal(st_off.rejected, 0);
  opt.prefilter = true;
  const EvalStats st = evaluate_configs(&t, factory, opt);
  // Asked for every configuration but each chunk's first (a cold start has nothing to go by).
  assert_int_equal(asked.load(), t.records.size() - t.chunks.size());
  uint64_t rejected = 0;
  for (const Chunk& ch : t.chunks) {
    for (uint64_t k = ch.begin; k < ch.end; ++k) {
      const uint32_t I = config_index(snake_coords(k, n), n);
      const ConfigRecord& r = t.records[I];
      const bool outside = t.id.grid.feet_xy_m(grid_coords(I, n))[3].x >= 0.15;
      if (k == ch.begin || !outside) {
        assert_false(r.has(kRejected));
        assert_memory_equal(&r, &off.records[I], sizeof r);
        continue;
      }
      ++rejected;
      ConfigRecord expect;  // flags only: nothing the solver might have filled in
      expect.flags = kEvaluated | kRejected;
      assert_memory_equal(&r, &expect, sizeof r);
      assert_false(off.records[I].has(kFeasible));
    }
  }
  assert_true(rejected > 0);
  assert_int_equal(st.rejected, rejected);
  assert_int_equal(st.evaluated, t.records.size());
}

// A solver may give up inside a solve (ConfigSolver::set_prefilter): told whether the prefilter is
// on, it returns kRejected with stray fields for foot 4 at x >= 0.15 m; the driver stores
// flags only and counts it.
class GivingUpSolver : public SyntheticSolver {
 public:
  using SyntheticSolver::SyntheticSolver;
  void set_prefilter(bool on) override { on_ = on; }
  ConfigRecord solve_warm(const FeetXY& f) override {
    ConfigRecord r = SyntheticSolver::solve_warm(f);
    if (on_ && f[3].x >= 0.15) r.flags |= kRejected;  // motor_rad etc. left filled in
    return r;
  }

 private:
  bool on_ = false;
};

void solves_that_give_up_are_stored_as_rejected_records(void**) {
  const int n = 4;
  ConfigTable t = make_table(TableIdentity{"00000000000000aa", small_grid(n)});
  const double spacing = t.id.grid.spacing_m;
  auto factory = [spacing] { return std::make_unique<GivingUpSolver>(spacing); };
  EvalOptions opt;
  opt.threads = 2;
  opt.prefilter = false;
  ConfigTable off = t;
  assert_int_equal(evaluate_configs(&off, factory, opt).rejected, 0);
  opt.prefilter = true;
  const EvalStats st = evaluate_configs(&t, factory, opt);
  uint64_t rejected = 0;
  for (size_t I = 0; I < t.records.size(); ++I) {
    const ConfigRecord& r = t.records[I];
    assert_false(off.records[I].has(kRejected));
    const bool outside = t.id.grid.feet_xy_m(grid_coords(static_cast<uint32_t>(I), n))[3].x >= 0.15;
    if (!r.has(kRejected)) {
      assert_memory_equal(&r, &off.records[I], sizeof r);
      continue;
    }
    assert_true(outside);
    ++rejected;
    ConfigRecord expect;
    expect.flags = kEvaluated | kRejected;
    assert_memory_equal(&r, &expect, sizeof r);
  }
  assert_true(rejected > 0);
  assert_int_equal(st.rejected, rejected);
}

void solver_errors_reach_the_caller(void**) {
  class Throwing : public SyntheticSolver {
   public:
    using SyntheticSolver::SyntheticSolver;
    ConfigRecord solve_warm(const FeetXY&) override { throw std::runtime_error("solver exploded"); }
  };
  ConfigTable t = make_table(TableIdentity{"00000000000000aa", small_grid(3)});
  bool threw = false;
  try {
    EvalOptions one;
    one.threads = 1;
    evaluate_configs(&t, [] { return std::make_unique<Throwing>(0.01); }, one);
  } catch (const std::runtime_error& e) {
    threw = std::string(e.what()) == "solver exploded";
  }
  assert_true(threw);
  assert_false(t.complete());
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(every_configuration_evaluated_from_a_neighbour),
      cmocka_unit_test(stop_leaves_whole_chunks_and_resume_matches),
      cmocka_unit_test(prefilter_rejections_are_stored_as_rejected_records),
      cmocka_unit_test(solves_that_give_up_are_stored_as_rejected_records),
      cmocka_unit_test(solver_errors_reach_the_caller),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
