// Tests of gait/search/sample_eval: counts per gait and step vector equal a brute-force walk over
// synthetic tables (n = 3, 4), a planted gait is found alone, and the candidate ranking is the
// documented order (thread-count independence: test_search_threads).
#include <cmath>
#include <stdexcept>
#include <string>

#include "gait/search/sample_eval.h"
#include "search_fixtures.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using namespace crawl6::gait::search::testing;

namespace {

void counts_match_brute_force(void**) {
  for (int n : {3, 4}) {
    const ConfigTable t = synthetic_table(n, 11 + n);
    SampleOptions opt;
    opt.gaits = all_gait_sequences();
    opt.threads = 1;  // thread counts: test_search_threads (host only)
    const SampleResult res = evaluate_samples(t, opt);
    const auto steps = all_step_vectors(n);
    assert_int_equal(res.cells.size(), opt.gaits.size() * steps.size());
    uint64_t total_feasible = 0;
    for (const SampleCell& cell : res.cells) {
      uint64_t searchable = 0, reachable = 0, stable = 0, feasible = 0;
      float best = -1e9f;
      uint32_t best_i = kNoConfig;
      for (uint32_t I = 0; I < t.records.size(); ++I) {
        std::array<uint32_t, 4> idx{};
        if (!brute_force_transitions(I, cell.step, cell.gait, n, &idx)) continue;
        ++searchable;
        bool r = true, s = true;
        float m = 1e9f;
        for (int k = 0; k < 4; ++k) {
          const ConfigRecord& rec = t.records[idx[k]];
          r = r && (rec.flags & kFeasible);
          s = s && (rec.flags & kIkOk) && ((rec.in_sp >> (cell.gait[k] - 1)) & 1);
          m = std::fmin(m, rec.margin_m[cell.gait[k] - 1]);
        }
        reachable += r;
        stable += s;
        if (r && s) {
          ++feasible;
          if (m > best) {
            best = m;
            best_i = I;
          }
        }
        const SampleVerdict v = judge_sample(t, I, cell.step, cell.gait);
        assert_true(v.searchable);
        assert_int_equal(v.reachable, r);
        assert_int_equal(v.stable, s);
      }
      assert_int_equal(cell.searchable, searchable);
      assert_int_equal(cell.reachable, reachable);
      assert_int_equal(cell.stable, stable);
      assert_int_equal(cell.feasible, feasible);
      assert_int_equal(cell.best_initial, best_i);
      if (feasible) assert_true(cell.best_margin_m == best);
      total_feasible += feasible;
    }
    assert_true(total_feasible > 0);
  }
}

void planted_gait_is_the_only_feasible_sample(void**) {
  const int n = 5;
  ConfigTable t = synthetic_table(n, 3);
  for (ConfigRecord& r : t.records) {
    r.flags = kEvaluated | kIkOk;  // reachable nowhere ...
    r.in_sp = 0xf;
  }
  const GaitSequence g = parse_gait("1342");
  const StepVector a{2, 0};
  const uint32_t I0 = config_index(GridCoords{3, 2, 2, 1, 4, 3}, n);
  Transitions tr;
  assert_true(transition_indices(I0, a, g, n, &tr));
  for (int k = 0; k < 4; ++k) {  // ... except at the planted cycle's four transitions
    ConfigRecord& r = t.records[tr.index[k]];
    r.flags = kEvaluated | kIkOk | kWithinLimits | kClearanceOk | kFeasible;
    r.in_sp = static_cast<uint8_t>(1u << (g[k] - 1));
    for (int f = 0; f < 4; ++f) r.margin_m[f] = (f == g[k] - 1) ? 0.01f + 0.001f * k : -0.5f;
  }
  SampleOptions one;
  one.threads = 1;
  const SampleResult res = evaluate_samples(t, one);
  uint64_t feasible = 0;
  for (const SampleCell& c : res.cells) {
    feasible += c.feasible;
    if (c.feasible) {
      assert_string_equal(gait_name(c.gait).c_str(), "1342");
      assert_int_equal(c.step.mx, 2);
      assert_int_equal(c.step.my, 0);
      assert_int_equal(c.best_initial, I0);
      assert_near(c.best_margin_m, 0.01f, 1e-7f);  // smallest of the four
    }
  }
  assert_int_equal(feasible, 1);
  const auto cands = best_candidates(t, g, a, 50);
  assert_int_equal(cands.size(), 1);
  assert_int_equal(cands[0].initial, I0);
  for (int k = 0; k < 4; ++k) assert_int_equal(cands[0].transitions.index[k], tr.index[k]);
}

void candidates_are_ranked_by_margin_then_index(void**) {
  const ConfigTable t = synthetic_table(4, 5);
  const GaitSequence g = parse_gait("1342");
  const StepVector a{1, 0};
  const auto all = best_candidates(t, g, a, 1 << 20);
  assert_true(all.size() > 10);
  bool tie_seen = false;
  for (size_t i = 1; i < all.size(); ++i) {
    assert_true(all[i - 1].margin_m >= all[i].margin_m);
    if (all[i - 1].margin_m == all[i].margin_m) {
      tie_seen = true;
      assert_true(all[i - 1].initial < all[i].initial);
    }
  }
  assert_true(tie_seen);
  const auto top = best_candidates(t, g, a, 5);
  assert_int_equal(top.size(), 5);
  for (int i = 0; i < 5; ++i) assert_int_equal(top[i].initial, all[i].initial);
  SampleOptions opt;
  opt.gaits = {g};
  opt.threads = 1;
  const SampleResult res = evaluate_samples(t, opt);
  for (const SampleCell& c : res.cells) {
    if (c.step.mx == 1 && c.step.my == 0) {
      assert_int_equal(c.feasible, all.size());
      assert_int_equal(c.best_initial, all[0].initial);
    }
  }
}

void partial_table_and_bad_options_are_rejected(void**) {
  ConfigTable t = synthetic_table(3, 1);
  SampleOptions bad;
  bad.threads = 0;
  bool threw = false;
  try {
    evaluate_samples(t, bad);
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("threads must be >= 1") != std::string::npos;
  }
  assert_true(threw);
  t.chunk_done[0] = 0;
  threw = false;
  try {
    evaluate_samples(t, SampleOptions{});
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("complete configuration table") != std::string::npos;
  }
  assert_true(threw);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(counts_match_brute_force),
      cmocka_unit_test(planted_gait_is_the_only_feasible_sample),
      cmocka_unit_test(candidates_are_ranked_by_margin_then_index),
      cmocka_unit_test(partial_table_and_bad_options_are_rejected),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
