// Tests of host_sim/switch_matrix: the switch and stop timings on the hand-made wave fixture.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "host_sim/switch_matrix.h"
#include "tables/interpolate.h"
#include "tests/firmware/core_fixture.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;

namespace {

constexpr double kTick = 0.02;
constexpr int kPhases = 8;

// The wave fixture plus one direct switch wave TP0 -> wave_slow TP0 (same curve, so the two
// transition keyframes coincide; a 1 s detour through a raised pose makes it a real sequence).
struct SwitchFixture {
  test::WaveFixture f;
  tables::Pose detour[3];
  tables::PoseSequence seq;
  tables::GaitSwitch sw;
  tables::TableSet set;
  SwitchFixture() {
    detour[0] = f.keyframes[0];
    detour[1] = f.keyframes[0];
    for (double& a : detour[1].angle_rad) a += 0.02;
    detour[2] = f.keyframes[0];
    seq = {"wave_to_slow", detour, 3, 0.5};
    sw = {0, 0, 1, 0, &seq};
    set = f.set;
    set.switches = &sw;
    set.switch_count = 1;
  }
};

// The cases time walking on exactly: hurry only where asked.
host_sim::SwitchMatrixOptions options(bool rewind = true, bool hurry = false) {
  host_sim::SwitchMatrixOptions o;
  o.phases = kPhases;
  o.controller.rewind = rewind;
  o.controller.hurry = hurry;
  return o;
}

}  // namespace

static void the_stand_row_is_each_gaits_entry_and_one_ramp_tick(void**) {
  test::WaveFixture f;
  const host_sim::SwitchMatrix m = host_sim::compute_switch_matrix(f.set, options());
  for (int g = 0; g < 2; ++g) {
    const host_sim::SwitchCell c = host_sim::switch_cell(m, -1, g);
    assert_int_equal(c.count, 1);
    assert_int_equal(c.failed, 0);
    // The entry plays at scale max(1, period / default) = 1: its own 1.0 s, after the ramp's tick.
    assert_near(c.worst_s, tables::sequence_duration_s(*f.set.gaits[g]->entry) + kTick, 1e-9);
  }
}

static void every_pair_and_phase_is_timed_and_none_beats_the_sequences_it_plays(void**) {
  SwitchFixture s;
  const host_sim::SwitchMatrix m = host_sim::compute_switch_matrix(s.set, options());
  // 2 stand entries + 2 gaits x 8 phases x (1 switch + 1 stop).
  assert_int_equal(static_cast<int>(m.runs.size()), 2 + 2 * kPhases * 2);
  const double entry_slow = tables::sequence_duration_s(s.f.entry);  // wave_slow at its 8 s default: scale 1
  const double shortest_exit = std::min(tables::sequence_duration_s(s.f.exit0), tables::sequence_duration_s(s.f.exit2));
  for (const host_sim::SwitchRun& r : m.runs) {
    assert_true(r.ok);
    if (r.from < 0) continue;
    if (r.to < 0) {
      assert_true(r.seconds >= shortest_exit - 1e-9);
    } else if (r.direct) {
      assert_true(r.from == 0 && r.to == 1);  // the only direct switch of the set
      assert_true(r.seconds >= tables::sequence_duration_s(s.seq) - 1e-9);
    } else {
      assert_true(r.seconds >= shortest_exit + entry_slow - 1e-9);
    }
  }
  // wave -> wave_slow at phase 0 is at TP0: the direct switch at once, its 1 s, then the first tick.
  const host_sim::SwitchCell direct = host_sim::switch_cell(m, 0, 1);
  assert_true(direct.direct > 0);
  bool seen = false;
  for (const host_sim::SwitchRun& r : m.runs) {
    if (r.from == 0 && r.to == 1 && r.phase == 0.0) {
      seen = true;
      assert_true(r.direct);
      assert_near(r.seconds, tables::sequence_duration_s(s.seq) + kTick, kTick + 1e-9);
    }
  }
  assert_true(seen);
  // wave_slow has no switch back: every run through the stand pose.
  assert_int_equal(host_sim::switch_cell(m, 1, 0).direct, 0);
}

static void a_stop_runs_to_the_transition_point_with_an_exit_then_plays_it(void**) {
  test::WaveFixture f;
  const host_sim::SwitchMatrix m = host_sim::compute_switch_matrix(f.set, options(false));
  for (const host_sim::SwitchRun& r : m.runs) {
    if (r.to >= 0 || r.from != 1) continue;
    // wave_slow (8 s, exit only at TP0 = phase 0): to phase 1, then the 1 s exit.
    const double to_tp0_s = tables::wrap_phase(1.0 - r.phase) * 8.0;
    assert_near(r.seconds, to_tp0_s + tables::sequence_duration_s(f.exit0), kTick + 1e-9);
    assert_near(r.next_tp_s, std::fmod(tables::wrap_phase(0.25 - std::fmod(r.phase, 0.25)), 0.25) * 8.0, kTick + 1e-9);
  }
}

namespace {

// Calls f(a, b) for each run of `on` and the same run (pair and phase) of `off`.
template <typename F>
void for_each_paired_run(const host_sim::SwitchMatrix& on, const host_sim::SwitchMatrix& off, F f) {
  assert_int_equal(static_cast<int>(on.runs.size()), static_cast<int>(off.runs.size()));
  for (std::size_t i = 0; i < on.runs.size(); ++i) {
    const host_sim::SwitchRun& a = on.runs[i];
    const host_sim::SwitchRun& b = off.runs[i];
    assert_true(a.from == b.from && a.to == b.to && a.phase == b.phase);
    f(a, b);
  }
}

}  // namespace

static void rewinding_is_never_slower_and_sooner_where_it_happens(void**) {
  SwitchFixture s;
  const host_sim::SwitchMatrix on = host_sim::compute_switch_matrix(s.set, options(true));
  const host_sim::SwitchMatrix off = host_sim::compute_switch_matrix(s.set, options(false));
  int rewound = 0;
  for_each_paired_run(on, off, [&](const host_sim::SwitchRun& a, const host_sim::SwitchRun& b) {
    assert_false(b.rewound);
    if (a.rewound) {
      ++rewound;
      if (!(a.seconds < b.seconds)) fail_msg("%d -> %d at %g: %g s rewinding, %g s not", a.from, a.to, a.phase, a.seconds, b.seconds);
    } else {
      assert_near(a.seconds, b.seconds, 1e-9);
    }
  });
  // wave_slow stops at 0.125 (TP0 just passed, the only exit): back 1.5 x 0.125 cycle at a pace
  // between its shortest period (4 s) and its own (8 s), then the 1 s exit; not 7 s + 1 s ahead.
  assert_true(rewound > 0);
  bool seen = false;
  for (const host_sim::SwitchRun& r : on.runs) {
    if (r.from == 1 && r.to < 0 && r.phase == 0.125) {
      seen = true;
      assert_true(r.rewound);
      if (!(r.seconds >= 1.5 * 0.125 * 4.0 + 1.0 - 1e-9 && r.seconds <= 1.5 * 0.125 * 8.0 + 1.0 + kTick + 1e-9))
        fail_msg("wave_slow stop at 0.125: %g s", r.seconds);
    }
  }
  assert_true(seen);
}

static void hurrying_is_never_slower_and_sooner_somewhere(void**) {
  // Against walking on at the gait's period, both with rewinding: the same choice or a sooner one.
  SwitchFixture s;
  const host_sim::SwitchMatrix on = host_sim::compute_switch_matrix(s.set, options(true, true));
  const host_sim::SwitchMatrix off = host_sim::compute_switch_matrix(s.set, options(true, false));
  int sooner = 0;
  for_each_paired_run(on, off, [&](const host_sim::SwitchRun& a, const host_sim::SwitchRun& b) {
    assert_true(a.ok && b.ok);
    // Each way's estimate is exact up to the 20 ms tick at each join.
    if (a.seconds > b.seconds + 2 * kTick + 1e-9)
      fail_msg("%d -> %d at %g: %g s hurrying, %g s not", a.from, a.to, a.phase, a.seconds, b.seconds);
    if (a.seconds < b.seconds - 0.1) ++sooner;
  });
  // wave_slow (8 s) walks to its transition points at a pace between 4 and 8 s a cycle.
  assert_true(sooner > 0);
}

static void the_csv_has_one_line_a_run(void**) {
  test::WaveFixture f;
  test::TempDir dir;
  const host_sim::SwitchMatrix m = host_sim::compute_switch_matrix(f.set, options());
  host_sim::write_switch_matrix_csv(m, dir.file("m.csv"));
  std::ifstream in(dir.file("m.csv"));
  std::string line;
  int lines = 0;
  std::getline(in, line);
  assert_string_equal(line.c_str(), "kind,from,to,phase,seconds,next_tp_s,direct,rewound,ok");
  while (std::getline(in, line)) ++lines;
  assert_int_equal(lines, static_cast<int>(m.runs.size()));
  const std::string text = host_sim::format_switch_matrix(m, kPhases);
  expect_contains(text, "| stand |");
  expect_contains(text, "| wave_slow |");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_stand_row_is_each_gaits_entry_and_one_ramp_tick),
      cmocka_unit_test(every_pair_and_phase_is_timed_and_none_beats_the_sequences_it_plays),
      cmocka_unit_test(a_stop_runs_to_the_transition_point_with_an_exit_then_plays_it),
      cmocka_unit_test(rewinding_is_never_slower_and_sooner_where_it_happens),
      cmocka_unit_test(hurrying_is_never_slower_and_sooner_somewhere),
      cmocka_unit_test(the_csv_has_one_line_a_run),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
