// Tests of firmware/controller: state transitions, stops at transition points, ramps, rejections.
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/controller.h"
#include "tests/firmware/core_fixture.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using firmware::CoreCommand;
using firmware::CommandKind;
using firmware::Controller;
using firmware::Stage;
using firmware::State;

namespace {

constexpr double kDt = 0.02;

struct ControllerHarness {
  test::WaveFixture f;
  firmware::ControllerConfig cfg;
  Controller c;
  char err[firmware::kErrorChars] = {};
  ControllerHarness() : c(f.set, cfg) {}
  explicit ControllerHarness(const firmware::ControllerConfig& config) : cfg(config), c(f.set, cfg) {}
  bool ok(const CoreCommand& cmd) { return c.apply(cmd, err, sizeof err); }
  // Steps until pred() or max ticks; returns ticks used, asserting the slew limit throughout.
  template <typename P>
  int run_until(P pred, int max_ticks) {
    for (int i = 0; i < max_ticks; ++i) {
      if (pred()) return i;
      double before[6];
      std::memcpy(before, c.angle_rad(), sizeof before);
      c.step(kDt);
      for (int j = 0; j < 6; ++j) {
        assert_near(c.angle_rad()[j], before[j], cfg.max_slew_rad_per_s * kDt + 1e-12);
      }
    }
    return pred() ? max_ticks : -1;
  }
  bool pose_is(const tables::Pose& p, double tol = 1e-12) const {
    for (int j = 0; j < 6; ++j) {
      if (std::fabs(c.angle_rad()[j] - p.angle_rad[j]) > tol) return false;
    }
    return true;
  }
  void to_standing() {
    assert_true(ok(CoreCommand::simple(CommandKind::stand)));
    assert_true(run_until([&] { return c.stage() == Stage::hold; }, 500) >= 0);
  }
  // Runs to standing still without ever walking gait `never`; it stays there, in the stand pose.
  void stand_never_walking(int never) {
    const int t = run_until(
        [&] {
          assert_true(c.gait_index() != never);
          return c.state() == State::standing && c.stage() == Stage::hold;
        },
        500);
    assert_true(t >= 0);
    for (int i = 0; i < 20; ++i) c.step(kDt);
    assert_true(c.state() == State::standing && pose_is(f.set.stand, 0.0));
  }
  void to_cycle(const char* gait = "wave", double period = 0, std::int64_t cycles = 0) {
    to_standing();
    assert_true(ok(CoreCommand::walk(gait, period, cycles)));
    assert_true(run_until([&] { return c.stage() == Stage::cycle; }, 2000) >= 0);
  }
};

// Everything a rejected command must leave alone.
struct Snapshot {
  State state;
  Stage stage;
  int gait;
  double phase, period;
  double angle[6];
  explicit Snapshot(const Controller& c)
      : state(c.state()), stage(c.stage()), gait(c.gait_index()), phase(c.phase()), period(c.period_s()) {
    std::memcpy(angle, c.angle_rad(), sizeof angle);
  }
  bool operator==(const Snapshot& o) const {
    return state == o.state && stage == o.stage && gait == o.gait && phase == o.phase && period == o.period &&
           std::memcmp(angle, o.angle, sizeof angle) == 0;
  }
};

}  // namespace

static void starts_off_and_stand_ramps_to_the_stand_pose_within_the_slew_limit(void**) {
  firmware::ControllerConfig cfg;
  cfg.has_initial_pose = true;
  for (int j = 0; j < 6; ++j) cfg.initial_pose.angle_rad[j] = 0.4 - 0.15 * j;  // far from stand
  ControllerHarness b(cfg);
  assert_true(b.c.state() == State::off);
  assert_false(b.c.outputs_enabled());
  assert_true(b.ok(CoreCommand::simple(CommandKind::stand)));
  assert_true(b.c.state() == State::standing && b.c.stage() == Stage::ramp);
  assert_true(b.c.outputs_enabled());
  // The largest distance is 0.5 rad (servo 1); at 2 rad/s * 20 ms = 0.04 rad a tick: 13 ticks.
  const int ticks = b.run_until([&] { return b.c.stage() == Stage::hold; }, 100);
  assert_int_equal(ticks, 13);
  assert_true(b.pose_is(b.f.set.stand, 0.0));
}

static void walking_plays_entry_then_the_table_at_the_requested_period(void**) {
  ControllerHarness b;
  b.to_standing();
  assert_true(b.ok(CoreCommand::walk("wave", 4.0)));
  assert_true(b.c.state() == State::walking);
  // Entry: 1 s at scale 1, played at 4/2 = 2x slower -> 100 ticks.
  const int t = b.run_until([&] { return b.c.stage() == Stage::cycle; }, 1000);
  assert_true(t >= 99 && t <= 101);
  assert_true(b.pose_is(b.f.keyframes[0]));
  for (int i = 1; i <= 150; ++i) {
    b.c.step(kDt);
    const double phase = i * kDt / 4.0;
    assert_near(b.c.phase(), tables::wrap_phase(phase), 1e-9);
    for (int j = 0; j < 6; ++j) {
      // The table interpolant, within its accuracy of the exact curve (24 keyframes).
      assert_near(b.c.angle_rad()[j], test::wave_angle_rad(j, phase), 1e-3);
      const double rate = test::wave_rate_per_cycle(j, phase) / 4.0;
      assert_near(b.c.rate_rad_s()[j], rate, 0.02);
    }
  }
  assert_int_equal(b.c.cycle(), 0);
}

static void a_walk_of_n_cycles_exits_and_ends_standing_exactly(void**) {
  ControllerHarness b;
  b.to_standing();
  assert_true(b.ok(CoreCommand::walk("wave", 2.0, 2)));
  std::int64_t max_cycle = 0;
  bool saw_exit = false;
  const int t = b.run_until(
      [&] {
        max_cycle = std::max(max_cycle, b.c.cycle());
        saw_exit = saw_exit || b.c.stage() == Stage::exit;
        return b.c.state() == State::standing;
      },
      2000);
  assert_true(t > 0);
  assert_true(saw_exit);
  assert_int_equal(max_cycle, 2);
  assert_true(b.c.stage() == Stage::hold);
  assert_true(b.pose_is(b.f.set.stand, 0.0));
  // entry 50 + 2 cycles 200 + exit 50 ticks (+ ramp 0).
  assert_true(t >= 298 && t <= 303);
}

// walk G while G is stopping is not "already walking G": G is walked again after the stop.
static void walking_the_gait_that_is_stopping_walks_it_again_after_the_stop(void**) {
  ControllerHarness b;
  b.to_cycle("wave", 2.0);
  assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
  assert_true(b.c.state() == State::stopping);
  if (!b.ok(CoreCommand::walk("wave", 2.0))) fail_msg("walk wave while stopping wave refused: %s", b.err);
  assert_true(b.run_until([&] { return b.c.stage() == Stage::exit; }, 2000) >= 0);  // the stop runs on
  assert_true(b.run_until([&] { return b.c.state() == State::walking && b.c.stage() == Stage::cycle; }, 2000) >= 0);
  assert_string_equal(b.c.gait_name(), "wave");
}

static void stop_always_ends_on_a_transition_point_that_has_an_exit(void**) {
  // Fuzz the moment of the stop over two cycles in uneven steps, with and without rewinding.
  for (int wait = 0; wait < 400; wait += 7) {
    const bool rewind = wait >= 200;
    firmware::ControllerConfig cfg;
    cfg.rewind = rewind;
    ControllerHarness b(cfg);
    b.to_cycle("wave", 2.0);
    for (int i = 0; i < wait % 200; ++i) b.c.step(kDt);
    const double phase_at_stop = b.c.phase();
    assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
    assert_true(b.c.state() == State::stopping);
    b.run_until([&] { return b.c.stage() == Stage::exit; }, 500);
    // The exit starts on a transition point: phase exactly there, and the first exit tick is
    // at most one tick of motion (0.2 * 2 pi / 2 s * 20 ms = 0.0126 rad) past its keyframe,
    // because the time left over from the arrival tick is already spent in the exit.
    const double ph = b.c.phase();
    const bool at0 = std::fabs(ph - 0.0) < 1e-12 && b.pose_is(b.f.keyframes[0], 0.0126);
    const bool at2 = std::fabs(ph - 0.5) < 1e-12 && b.pose_is(b.f.keyframes[12], 0.0126);
    if (!(at0 || at2)) fail_msg("wait %d: exit began at phase %g", wait, ph);
    // ... and it is the next one with an exit: 0 and 0.5 only (1 and 3 have none); rewinding,
    // the one just passed may be it too.
    const double expect = phase_at_stop <= 0.5 + 1e-12 && phase_at_stop > 1e-12 ? 0.5 : 0.0;
    if (!rewind) assert_near(ph, expect, 1e-12);
    b.run_until([&] { return b.c.state() == State::standing; }, 500);
    assert_true(b.pose_is(b.f.set.stand, 0.0));
  }
}

// Largest tick-to-tick change of the commanded rate at the entry->cycle and cycle->exit joins
// for one cycle of the wave walked with tick dt.
static double worst_join_rate_change(double dt, double period_s = 2.0) {
  ControllerHarness b;
  b.to_standing();
  assert_true(b.ok(CoreCommand::walk("wave", period_s, 1)));
  double prev_rate[6] = {0, 0, 0, 0, 0, 0};
  double worst = 0;
  Stage prev_stage = b.c.stage();
  for (int i = 0; i < 20000 && b.c.state() != State::standing; ++i) {
    b.c.step(dt);
    double jump = 0;
    for (int j = 0; j < 6; ++j) jump = std::fmax(jump, std::fabs(b.c.rate_rad_s()[j] - prev_rate[j]));
    if ((prev_stage == Stage::entry && b.c.stage() == Stage::cycle) ||
        (prev_stage == Stage::cycle && b.c.stage() == Stage::exit)) {
      worst = std::fmax(worst, jump);
    }
    std::memcpy(prev_rate, b.c.rate_rad_s(), sizeof prev_rate);
    prev_stage = b.c.stage();
  }
  assert_true(b.c.state() == State::standing);
  return worst;
}

static void entry_and_exit_join_the_cycle_without_a_velocity_jump(void**) {
  // C1 joins: the rate change across a join is acceleration * dt, so it shrinks with the tick.
  // A velocity jump (an entry ending at rest while the cycle moves: up to 0.63 rad/s here)
  // would stay the same size whatever the tick.
  const double coarse = worst_join_rate_change(0.02);
  const double fine = worst_join_rate_change(0.005);
  if (!(fine < coarse / 3.0 && coarse < 0.15)) fail_msg("join rate change %g (20 ms) vs %g (5 ms)", coarse, fine);
  // At half the default period the cycle runs twice as fast but the sequences keep their own
  // pace: their end tangents must take the cycle's real velocity, not its scale-1 one.
  const double coarse_fast = worst_join_rate_change(0.02, 1.0);
  const double fine_fast = worst_join_rate_change(0.005, 1.0);
  if (!(fine_fast < coarse_fast / 3.0 && coarse_fast < 0.3))
    fail_msg("period 1 s: join rate change %g (20 ms) vs %g (5 ms)", coarse_fast, fine_fast);
}

static void sequences_keep_their_own_pace_at_a_shorter_period_and_slow_with_a_longer_one(void**) {
  // wave's entry lasts 1 s at time scale 1 (default period 2 s).
  for (const double period : {1.0, 2.0, 4.0}) {
    ControllerHarness b;
    b.to_standing();
    assert_true(b.ok(CoreCommand::walk("wave", period)));
    const int t = b.run_until([&] { return b.c.stage() == Stage::cycle; }, 1000);
    const int want = static_cast<int>(std::lround(std::fmax(1.0, period / 2.0) / kDt));
    if (std::abs(t - want) > 1) fail_msg("period %g: entry took %d ticks, want %d", period, t, want);
  }
}

// The wave with its entry ending on transition point 2 (the stored exit 2, played backwards) and
// a slow exit 0 (4 s): walking starts at phase 0.5, and a stop takes the transition point that
// stands soonest, not the nearest.
struct StartAtTp2 {
  test::WaveFixture f;
  tables::PoseSequence entry2;
  firmware::ControllerConfig cfg;
  std::unique_ptr<Controller> c;
  char err[firmware::kErrorChars] = {};
  StartAtTp2() {
    entry2 = {"wave_entry2", f.exit2_poses, 2, 0.5, true};
    f.wave.entry = &entry2;
    f.wave.entry_transition = 2;
    f.exit0.segment_s = 2.0;
    std::string why;
    if (!tables::validate(f.set, &why)) fail_msg("fixture: %s", why.c_str());
    c = std::make_unique<Controller>(f.set, cfg);
  }
  bool ok(const CoreCommand& cmd) { return c->apply(cmd, err, sizeof err); }
  template <typename P>
  void run_until(P pred, int max_ticks) {
    for (int i = 0; i < max_ticks && !pred(); ++i) c->step(kDt);
    assert_true(pred());
  }
};

static void walking_starts_on_the_transition_point_the_entry_ends_on(void**) {
  StartAtTp2 s;
  assert_true(s.ok(CoreCommand::simple(CommandKind::stand)));
  s.run_until([&] { return s.c->stage() == Stage::hold; }, 500);
  assert_true(s.ok(CoreCommand::walk("wave", 2.0)));
  s.run_until([&] { return s.c->stage() == Stage::cycle; }, 500);
  assert_near(s.c->phase(), 0.5, 0.011);  // one tick into the cycle
  for (int j = 0; j < 6; ++j) assert_near(s.c->angle_rad()[j], test::wave_angle_rad(j, s.c->phase()), 1e-3);
  // One cycle later it is back at phase 0.5, cycle 1.
  s.run_until([&] { return s.c->cycle() == 1; }, 200);
  assert_near(s.c->phase(), 0.5, 0.011);
}

static void a_stop_takes_the_transition_point_that_stands_soonest(void**) {
  // Stop at phase p (period 2 s): TP0 is ahead by (1 - p) cycles and exits in 4 s, TP2 by
  // (1.5 - p) and exits in 1 s at 0.5 s.
  struct Case {
    double phase;
    double want_exit_phase;
  } cases[] = {{0.9, 0.5}, {0.6, 0.5}, {0.2, 0.5}};
  for (const Case& k : cases) {
    StartAtTp2 s;
    assert_true(s.ok(CoreCommand::simple(CommandKind::stand)));
    s.run_until([&] { return s.c->stage() == Stage::hold; }, 500);
    assert_true(s.ok(CoreCommand::walk("wave", 2.0)));
    s.run_until([&] { return s.c->stage() == Stage::cycle; }, 500);
    s.run_until([&] { return std::fabs(s.c->phase() - k.phase) < 0.006; }, 200);
    assert_true(s.ok(CoreCommand::simple(CommandKind::stop)));
    s.run_until([&] { return s.c->stage() == Stage::exit; }, 500);
    if (std::fabs(s.c->phase() - k.want_exit_phase) > 1e-12)
      fail_msg("stop at %.2f exited at %.3f, want %.3f", k.phase, s.c->phase(), k.want_exit_phase);
    s.run_until([&] { return s.c->state() == State::standing; }, 500);
  }
  // With exit 0 as quick as exit 2, the nearer one wins: at 0.9 that is TP0 (0.2 s + 1 s).
  StartAtTp2 s;
  s.f.exit0.segment_s = 0.5;
  s.c = std::make_unique<Controller>(s.f.set, s.cfg);
  assert_true(s.ok(CoreCommand::simple(CommandKind::stand)));
  s.run_until([&] { return s.c->stage() == Stage::hold; }, 500);
  assert_true(s.ok(CoreCommand::walk("wave", 2.0)));
  s.run_until([&] { return s.c->stage() == Stage::cycle; }, 500);
  s.run_until([&] { return std::fabs(s.c->phase() - 0.9) < 0.006; }, 200);
  assert_true(s.ok(CoreCommand::simple(CommandKind::stop)));
  s.run_until([&] { return s.c->stage() == Stage::exit; }, 500);
  assert_near(s.c->phase(), 0.0, 1e-12);
}

static void stop_during_entry_finishes_it_then_exits(void**) {
  ControllerHarness b;
  b.to_standing();
  assert_true(b.ok(CoreCommand::walk("wave")));
  b.run_until([&] { return b.c.stage() == Stage::entry; }, 10);
  for (int i = 0; i < 10; ++i) b.c.step(kDt);
  assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
  assert_true(b.c.state() == State::stopping && b.c.stage() == Stage::entry);
  b.run_until([&] { return b.c.stage() != Stage::entry; }, 500);
  assert_true(b.c.stage() == Stage::exit);  // straight into exit[0], no cycle played
  assert_true(b.pose_is(b.f.keyframes[0]));
}

static void walking_another_gait_switches_through_the_stand_pose(void**) {
  ControllerHarness b;
  b.to_cycle("wave", 2.0);
  for (int i = 0; i < 30; ++i) b.c.step(kDt);  // phase 0.3
  assert_true(b.ok(CoreCommand::walk("wave_slow", 8.0, 1)));
  assert_true(b.c.state() == State::stopping);
  assert_string_equal(b.c.pending_gait_name(), "wave_slow");
  const int t = b.run_until([&] { return b.c.state() == State::walking && b.c.gait_index() == 1; }, 1000);
  assert_true(t > 0);
  // The switch happened standing: exactly the stand pose, the new gait's entry about to start.
  assert_true(b.c.stage() == Stage::ramp);
  assert_true(b.pose_is(b.f.set.stand, 0.0));
  assert_string_equal(b.c.pending_gait_name(), "");
  assert_true(b.c.period_s() == 8.0);
  // A stop before the switch happens cancels it.
  ControllerHarness c;
  c.to_cycle("wave", 2.0);
  assert_true(c.ok(CoreCommand::walk("wave_slow")));
  assert_true(c.ok(CoreCommand::simple(CommandKind::stop)));
  c.run_until([&] { return c.c.state() == State::standing && c.c.stage() == Stage::hold; }, 1000);
  for (int i = 0; i < 10; ++i) c.c.step(kDt);
  assert_true(c.c.state() == State::standing);
}

static void rejected_commands_name_the_problem_and_change_nothing(void**) {
  ControllerHarness b;
  struct Case {
    CoreCommand cmd;
    const char* expect;
  };
  // From off.
  const Case off_cases[] = {
      {CoreCommand::walk("trot"), "unknown gait 'trot' (known: wave, wave_slow)"},
      {CoreCommand::walk("wave", 0.5), "period_s 0.5 outside the gait's range [1, 20] s"},
      {CoreCommand::walk("wave", 2.0, -1), "cycles -1 must be >= 0"},
      {CoreCommand::walk("wave"), "walk: not allowed in state off (send stand first)"},
      {CoreCommand::jog(7, 0.0), "jog: servo 7 outside 1..6"},
      {CoreCommand::jog(3, 0.6), "servo 3 angle 0.6 rad beyond its joint limits [-0.5236, 0.5236] rad"},
      {CoreCommand::jog(3, NAN), "servo 3 angle nan rad beyond"},
      {CoreCommand::jog(3, 0.1), "jog: not allowed in state off (send stand first)"},
      {CoreCommand::simple(CommandKind::reset), "reset: only allowed in state fault (state is off)"},
      {CoreCommand::simple(CommandKind::stop), "stop: not allowed in state off"},
      {CoreCommand::set_period(3.0), "set_period: not allowed in state off"},
      {CoreCommand::set_period(-1.0), "set_period: period_s -1 must be a positive number"},
      {CoreCommand::relax(2), "relax: not allowed in state off (only standing still or jogging)"},
      {CoreCommand::relax(0), "relax: servo 0 outside 1..6"},
      {CoreCommand::hold(2), "hold: not allowed in state off (no servo is relaxed)"},
      {CoreCommand::hold(7), "hold: servo 7 outside 1..6"},
  };
  for (const Case& k : off_cases) {
    const Snapshot before(b.c);
    assert_false(b.ok(k.cmd));
    if (std::strstr(b.err, k.expect) == nullptr) fail_msg("got '%s', want '%s'", b.err, k.expect);
    assert_true(Snapshot(b.c) == before);
  }
  // While walking.
  b.to_cycle();
  for (int i = 0; i < 13; ++i) b.c.step(kDt);
  const Case walk_cases[] = {
      {CoreCommand::walk("wave"), "walk: already walking wave (use period S to change its period)"},
      {CoreCommand::simple(CommandKind::stand), "stand: not allowed in state walking (send stop)"},
      {CoreCommand::jog(1, 0.0), "jog: not allowed in state walking"},
      {CoreCommand::set_period(25.0), "set_period: period 25 is outside [1, 20] s for gait wave"},
      {CoreCommand::set_period(0.5), "set_period: period 0.5 is outside [1, 20] s for gait wave"},
      {CoreCommand::relax(3), "relax: not allowed in state walking (only standing still or jogging)"},
      {CoreCommand::hold(3), "hold: not allowed in state walking (no servo is relaxed)"},
  };
  for (const Case& k : walk_cases) {
    const Snapshot before(b.c);
    assert_false(b.ok(k.cmd));
    if (std::strstr(b.err, k.expect) == nullptr) fail_msg("got '%s', want '%s'", b.err, k.expect);
    assert_true(Snapshot(b.c) == before);
  }
}

static void a_period_the_slew_limit_cannot_follow_is_refused(void**) {
  firmware::ControllerConfig cfg;
  cfg.max_slew_rad_per_s = 1.0;  // the wave needs 0.2 * 2 pi / 1 s = 1.26 rad/s at 1 s
  ControllerHarness b(cfg);
  b.to_standing();
  assert_false(b.ok(CoreCommand::walk("wave", 1.0)));
  assert_non_null(std::strstr(b.err, "above max_slew_rad_per_s 1 (use a longer period)"));
  assert_true(b.ok(CoreCommand::walk("wave", 2.0)));
}

static void set_period_eases_the_phase_rate_without_a_jump(void**) {
  ControllerHarness b;
  b.to_cycle("wave", 2.0);
  for (int i = 0; i < 10; ++i) b.c.step(kDt);
  assert_true(b.ok(CoreCommand::set_period(10.0)));
  assert_true(b.c.period_target_s() == 10.0);
  // The phase step per tick falls from dt/2 to dt/10 monotonically, by at most 4% a tick.
  double prev_step = kDt / 2.0, prev_phase = b.c.phase();
  double prev_rate[6];
  std::memcpy(prev_rate, b.c.rate_rad_s(), sizeof prev_rate);
  double worst_rate_change = 0;
  for (int i = 0; i < 300; ++i) {  // 6 s = 12 time constants
    b.c.step(kDt);
    const double step = tables::wrap_phase(b.c.phase() - prev_phase);
    assert_true(step <= prev_step + 1e-12 && step >= kDt / 10.0 - 1e-12);
    assert_true(prev_step - step <= 0.04 * (kDt / 2.0) + 1e-12);
    for (int j = 0; j < 6; ++j) worst_rate_change = std::fmax(worst_rate_change, std::fabs(b.c.rate_rad_s()[j] - prev_rate[j]));
    std::memcpy(prev_rate, b.c.rate_rad_s(), sizeof prev_rate);
    prev_step = step;
    prev_phase = b.c.phase();
  }
  assert_true(b.c.period_s() == 10.0);  // arrived (snapped within 1e-4)
  assert_near(prev_step, kDt / 10.0, 1e-12);
  // A stepped period would change the rate by up to 0.63 - 0.126 = 0.5 rad/s in one tick.
  assert_true(worst_rate_change < 0.06);
}

// The wave fixture with two direct switches: wave TP1 -> wave_slow TP3 by a 1 s sequence, and
// wave_slow TP2 -> wave TP2 with no sequence (both gaits share their keyframes).
struct Switches {
  test::WaveFixture f;
  tables::Pose poses[3];
  tables::PoseSequence seq;
  tables::GaitSwitch sw[2];
  firmware::ControllerConfig cfg;
  std::unique_ptr<Controller> c;
  char err[firmware::kErrorChars] = {};
  int ticks = 0;
  // The switch tests time walking on exactly; hurry only where a case asks for it.
  explicit Switches(bool rewind = true, bool hurry = false) {
    cfg.rewind = rewind;
    cfg.hurry = hurry;
    poses[0] = f.keyframes[6];
    poses[2] = f.keyframes[18];
    for (int j = 0; j < 6; ++j) poses[1].angle_rad[j] = 0.5 * (poses[0].angle_rad[j] + poses[2].angle_rad[j]);
    seq = {"wave_tp1_to_wave_slow_tp3", poses, 3, 0.5};
    sw[0] = {0, 1, 1, 3, &seq};
    sw[1] = {1, 2, 0, 2, nullptr};
    f.set.switches = sw;
    f.set.switch_count = 2;
    std::string why;
    if (!tables::validate(f.set, &why)) fail_msg("fixture: %s", why.c_str());
    c = std::make_unique<Controller>(f.set, cfg);
  }
  bool ok(const CoreCommand& cmd) { return c->apply(cmd, err, sizeof err); }
  // Steps until pred(), asserting the slew limit; counts ticks.
  template <typename P>
  void run_until(P pred, int max_ticks) {
    for (int i = 0; i < max_ticks && !pred(); ++i) {
      double before[6];
      std::memcpy(before, c->angle_rad(), sizeof before);
      c->step(kDt);
      ++ticks;
      for (int j = 0; j < 6; ++j) assert_near(c->angle_rad()[j], before[j], cfg.max_slew_rad_per_s * kDt + 1e-12);
      assert_true(c->state() != State::standing);
    }
    assert_true(pred());
  }
  void walk(const char* gait, double period, double to_phase) {
    assert_true(ok(CoreCommand::simple(CommandKind::stand)));
    for (int i = 0; i < 500 && c->stage() != Stage::hold; ++i) c->step(kDt);
    assert_true(ok(CoreCommand::walk(gait, period)));
    run_until([&] { return c->stage() == Stage::cycle; }, 1000);
    run_until([&] { return std::fabs(c->phase() - to_phase) < 0.003; }, 1000);
  }
};

static void a_switch_plays_the_direct_sequence_when_it_starts_the_new_gait_soonest(void**) {
  Switches s;
  s.walk("wave", 2.0, 0.05);
  // Direct at TP1: 0.2 cycle (0.4 s) + 1 s. Through the stand pose at TP2: 0.9 s + exit 0.5 s +
  // wave_slow's entry 1 s.
  assert_true(s.ok(CoreCommand::walk("wave_slow", 8.0)));
  assert_true(s.c->state() == State::walking);
  assert_string_equal(s.c->pending_gait_name(), "wave_slow");
  s.ticks = 0;
  s.run_until([&] { return s.c->stage() == Stage::transfer; }, 500);
  assert_near(s.c->phase(), 0.25, 1e-12);
  assert_string_equal(firmware::to_string(s.c->stage()), "switch");
  s.run_until([&] { return s.c->gait_index() == 1; }, 500);
  assert_true(s.c->stage() == Stage::cycle && s.c->state() == State::walking);
  assert_near(s.c->phase(), 0.75, 0.005);  // wave_slow's TP3, a tick on at 8 s
  assert_true(s.c->period_s() == 8.0);
  if (std::abs(s.ticks - 70) > 2) fail_msg("switch took %d ticks, want 70", s.ticks);
  assert_string_equal(s.c->pending_gait_name(), "");
  // And it walks on: one cycle later, back at TP3 with cycle 1.
  s.run_until([&] { return s.c->cycle() == 1; }, 500);
  assert_near(s.c->phase(), 0.75, 0.005);
}

static void a_switch_between_coinciding_stances_needs_no_move(void**) {
  Switches s;
  s.walk("wave_slow", 8.0, 0.3);
  // Direct at TP2: 0.2 cycle = 1.6 s and nothing to play; through the stand pose only from TP0.
  assert_true(s.ok(CoreCommand::walk("wave", 2.0)));
  bool transfer = false;
  s.ticks = 0;
  s.run_until(
      [&] {
        transfer = transfer || s.c->stage() == Stage::transfer;
        return s.c->gait_index() == 0;
      },
      500);
  assert_false(transfer);
  if (std::abs(s.ticks - 80) > 1) fail_msg("switch took %d ticks, want 80", s.ticks);
  assert_near(s.c->phase(), 0.5, 0.011);  // wave walks on from its TP2 at 2 s
  assert_true(s.c->stage() == Stage::cycle);
}

static void a_switch_hurries_to_the_transition_point_ahead_when_walking_on_is_slower(void**) {
  // As above, wave_slow at 8 s from 0.3 to the switch at TP2: walking on takes 0.2 cycle = 1.6 s
  // (80 ticks); hurrying plays the same stretch of the table at the rewind's pace (its peak rate
  // the gait's at a 4 s period at most: 1.5 x 0.2 x 4 s = 1.2 s at the least).
  Switches s(true, true);
  s.walk("wave_slow", 8.0, 0.3);
  double rate_before[6];
  std::memcpy(rate_before, s.c->rate_rad_s(), sizeof rate_before);
  double walk_rate = 0.0;
  for (double r : rate_before) walk_rate = std::max(walk_rate, std::fabs(r));
  assert_true(walk_rate > 0.0);
  assert_true(s.ok(CoreCommand::walk("wave", 2.0)));
  assert_true(s.c->state() == State::walking && s.c->stage() == Stage::hurry);
  assert_string_equal(firmware::to_string(s.c->stage()), "hurry");
  assert_string_equal(s.c->pending_gait_name(), "wave");
  s.ticks = 0;
  double prev = s.c->phase();
  bool first = true;
  s.run_until(
      [&] {
        if (s.c->stage() != Stage::hurry) return true;
        if (first && s.ticks == 1) {
          // Starts at the cycle's own rate: no joint's velocity steps (within a tick's acceleration).
          for (int j = 0; j < 6; ++j)
            if (std::fabs(s.c->rate_rad_s()[j] - rate_before[j]) > 0.25 * walk_rate)
              fail_msg("servo %d: rate %g after %g at the hurry's start", j + 1, s.c->rate_rad_s()[j], rate_before[j]);
          first = false;
        }
        // Forwards along the table itself, never past the transition point.
        if (!(s.c->phase() >= prev - 1e-12 && s.c->phase() <= 0.5 + 1e-12)) fail_msg("phase %g after %g", s.c->phase(), prev);
        for (int j = 0; j < 6; ++j) assert_near(s.c->angle_rad()[j], test::wave_angle_rad(j, s.c->phase()), 2e-3);
        prev = s.c->phase();
        return false;
      },
      200);
  assert_false(first);
  // At TP2 the switch needs no move: wave walks on from its TP2 at once.
  assert_true(s.c->gait_index() == 0 && s.c->stage() == Stage::cycle);
  assert_near(s.c->phase(), 0.5, 0.011);
  if (!(s.ticks >= 60 && s.ticks <= 76)) fail_msg("hurry took %d ticks, want 60..76 (walking on: 80)", s.ticks);
}

static void a_stop_hurries_to_its_exit_and_stands_sooner(void**) {
  // wave_slow at 8 s exits only at TP0: a stop at 0.6 walks 0.4 cycle = 3.2 s to it, or hurries.
  int ticks[2] = {0, 0};
  for (int hurry = 0; hurry < 2; ++hurry) {
    firmware::ControllerConfig cfg;
    cfg.hurry = hurry == 1;
    ControllerHarness b(cfg);
    b.to_cycle("wave_slow", 8.0);
    b.run_until([&] { return b.c.phase() >= 0.6 - 1e-9; }, 1000);
    assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
    assert_true(b.c.state() == State::stopping);
    assert_true(b.c.stage() == (hurry ? Stage::hurry : Stage::cycle));
    double exit_phase = -1.0;
    ticks[hurry] = b.run_until(
        [&] {
          if (b.c.stage() == Stage::exit && exit_phase < 0) exit_phase = b.c.phase();
          return b.c.state() == State::standing && b.c.stage() == Stage::hold;
        },
        2000);
    assert_true(ticks[hurry] > 0);
    assert_near(exit_phase, 0.0, 1e-12);
    assert_true(b.pose_is(b.f.set.stand, 0.0));
  }
  if (!(ticks[1] < ticks[0] - 20)) fail_msg("stop took %d ticks hurrying, %d walking on", ticks[1], ticks[0]);
}

static void a_switch_goes_through_the_stand_pose_when_that_is_sooner(void**) {
  Switches s(false);  // the transition points ahead only (rewinding to TP1 is sooner still)
  s.walk("wave", 2.0, 0.3);
  // Direct at TP1 of the next cycle: 0.95 cycle (1.9 s) + 1 s; through the stand pose at TP2:
  // 0.4 s + exit 0.5 s + entry 1 s.
  assert_true(s.ok(CoreCommand::walk("wave_slow", 8.0)));
  assert_true(s.c->state() == State::stopping);
  for (int i = 0; i < 200 && s.c->stage() != Stage::exit; ++i) s.c->step(kDt);
  assert_true(s.c->stage() == Stage::exit);
  assert_near(s.c->phase(), 0.5, 1e-12);
}

static void a_stop_during_a_switch_stops_the_new_gait(void**) {
  Switches s;
  s.walk("wave", 2.0, 0.05);
  assert_true(s.ok(CoreCommand::walk("wave_slow", 8.0)));
  s.run_until([&] { return s.c->stage() == Stage::transfer; }, 500);
  assert_true(s.ok(CoreCommand::simple(CommandKind::stop)));
  s.run_until([&] { return s.c->stage() == Stage::exit; }, 2000);
  assert_int_equal(s.c->gait_index(), 1);  // wave_slow's only exit, TP0
  assert_near(s.c->phase(), 0.0, 1e-12);
  for (int i = 0; i < 500 && s.c->state() != State::standing; ++i) s.c->step(kDt);
  assert_true(s.c->state() == State::standing);
  // Walking the same gait again instead cancels a planned switch.
  Switches t;
  t.walk("wave", 2.0, 0.05);
  assert_true(t.ok(CoreCommand::walk("wave_slow", 8.0)));
  assert_true(t.ok(CoreCommand::walk("wave", 2.0)));
  assert_string_equal(t.c->pending_gait_name(), "");
  t.run_until([&] { return t.c->phase() > 0.3; }, 500);
  assert_true(t.c->gait_index() == 0 && t.c->stage() == Stage::cycle);
}

// Ticks from a stop at `phase` of the wave (2 s) to standing still, rewinding or not; also the
// phase the exit began at and whether the stop rewound.
struct StopRun {
  int ticks = -1;
  double exit_phase = -1.0;
  bool rewound = false;
};
static StopRun stop_at(double phase, bool rewind) {
  firmware::ControllerConfig cfg;
  cfg.rewind = rewind;
  cfg.hurry = false;
  ControllerHarness b(cfg);
  b.to_cycle("wave", 2.0);
  b.run_until([&] { return b.c.phase() >= phase - 1e-9; }, 200);
  assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
  StopRun r;
  r.ticks = b.run_until(
      [&] {
        r.rewound = r.rewound || b.c.stage() == Stage::rewind;
        if (b.c.stage() == Stage::exit && r.exit_phase < 0) r.exit_phase = b.c.phase();
        return b.c.state() == State::standing && b.c.stage() == Stage::hold;
      },
      1000);
  assert_true(r.ticks > 0);
  assert_true(b.pose_is(b.f.set.stand, 0.0));
  return r;
}

static void a_stop_rewinds_only_when_the_transition_point_just_passed_stands_sooner(void**) {
  // wave at 2 s: exits at TP0 (phase 0, 1 s) and TP2 (0.5, 0.5 s). A rewind plays at most the
  // gait's pace (here its own: its sequences are slower than its cycle), smoothstep = 1.5x.
  struct Case {
    double phase;
    bool rewinds;       // back to TP2 (rewind 1.5 * (phase - 0.5) * 2 s + 0.5 s) is sooner than
    double exit_phase;  // on to TP0 ((1 - phase) * 2 s + 1 s)
  } cases[] = {
      {0.52, true, 0.5},    // 0.06 s + 0.5 s against 0.96 s + 1 s
      {0.72, true, 0.5},    // 0.66 s + 0.5 s against 0.56 s + 1 s
      {0.85, false, 0.0},   // 1.05 s + 0.5 s against 0.3 s + 1 s
      {0.3, false, 0.5},    // TP1 just passed has no exit: on to TP2
  };
  for (const Case& k : cases) {
    const StopRun on = stop_at(k.phase, true);
    const StopRun off = stop_at(k.phase, false);
    if (on.rewound != k.rewinds) fail_msg("stop at %.2f: rewound %d, want %d", k.phase, on.rewound, k.rewinds);
    assert_near(on.exit_phase, k.exit_phase, 1e-12);
    assert_false(off.rewound);
    if (k.rewinds) {
      // Sooner by what the rewind saves, to within a tick at each join.
      const double saved_s = ((1.0 - k.phase) * 2.0 + 1.0) - (1.5 * (k.phase - 0.5) * 2.0 + 0.5);
      if (!(on.ticks < off.ticks && std::fabs((off.ticks - on.ticks) * kDt - saved_s) <= 2 * kDt + 1e-9))
        fail_msg("stop at %.2f: %d ticks rewinding, %d not, want %.2f s saved", k.phase, on.ticks, off.ticks, saved_s);
    } else {
      assert_int_equal(on.ticks, off.ticks);
    }
  }
}

static void a_rewind_retraces_the_cycle_to_exactly_the_transition_points_pose(void**) {
  ControllerHarness b;
  b.to_cycle("wave", 2.0);
  b.run_until([&] { return b.c.phase() >= 0.6 - 1e-9; }, 200);
  assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
  assert_true(b.c.state() == State::stopping && b.c.stage() == Stage::rewind);
  assert_string_equal(firmware::to_string(b.c.stage()), "rewind");
  double prev = b.c.phase();
  int ticks = 0;
  b.run_until(
      [&] {
        if (b.c.stage() != Stage::rewind) return true;
        // Backwards along the table itself (the slewed command within a tick's motion of it).
        if (!(b.c.phase() <= prev + 1e-12 && b.c.phase() >= 0.5 - 1e-12)) fail_msg("phase %g after %g", b.c.phase(), prev);
        for (int j = 0; j < 6; ++j) assert_near(b.c.angle_rad()[j], test::wave_angle_rad(j, b.c.phase()), 2e-3);
        prev = b.c.phase();
        ++ticks;
        return false;
      },
      100);
  // 1.5 * 0.1 cycle * 2 s = 0.3 s; the exit starts at TP2 from rest: its first tick barely moves.
  if (std::abs(ticks - 15) > 1) fail_msg("rewind took %d ticks, want 15", ticks);
  assert_true(b.c.stage() == Stage::exit);
  assert_near(b.c.phase(), 0.5, 1e-12);
  assert_true(b.pose_is(b.f.keyframes[12], 1e-3));
  // A park during a rewind holds the transition point's keyframe itself.
  ControllerHarness p;
  p.to_cycle("wave", 2.0);
  p.run_until([&] { return p.c.phase() >= 0.6 - 1e-9; }, 200);
  assert_true(p.ok(CoreCommand::simple(CommandKind::stop)));
  p.c.step(kDt);
  assert_true(p.c.stage() == Stage::rewind);
  p.c.begin_park();
  assert_false(p.c.parked());
  p.run_until([&] { return p.c.parked(); }, 100);
  for (int i = 0; i < 5; ++i) p.c.step(kDt);
  assert_near(p.c.phase(), 0.5, 1e-12);
  assert_true(p.pose_is(p.f.keyframes[12], 0.0));
}

static void a_switch_rewinds_to_a_direct_switch_just_passed(void**) {
  // Switches: wave TP1 (0.25) -> wave_slow TP3 by a 1 s sequence. At 0.3: back 1.5 * 0.05 * 2 s
  // = 0.15 s, then 1 s, against 0.4 s + 0.5 s + 1 s through the stand pose at TP2.
  Switches s;
  s.walk("wave", 2.0, 0.3);
  assert_true(s.ok(CoreCommand::walk("wave_slow", 8.0)));
  assert_true(s.c->state() == State::walking && s.c->stage() == Stage::rewind);
  assert_string_equal(s.c->pending_gait_name(), "wave_slow");
  s.ticks = 0;
  s.run_until([&] { return s.c->stage() == Stage::transfer; }, 500);
  assert_near(s.c->phase(), 0.25, 1e-12);
  s.run_until([&] { return s.c->gait_index() == 1 && s.c->stage() == Stage::cycle; }, 500);
  assert_near(s.c->phase(), 0.75, 0.005);
  if (std::abs(s.ticks - 58) > 2) fail_msg("switch took %d ticks, want 58", s.ticks);
  // Walking the same gait again during the rewind calls the switch off: on from TP1, forward.
  Switches t;
  t.walk("wave", 2.0, 0.3);
  assert_true(t.ok(CoreCommand::walk("wave_slow", 8.0)));
  assert_true(t.ok(CoreCommand::walk("wave", 2.0)));
  assert_string_equal(t.c->pending_gait_name(), "");
  t.run_until([&] { return t.c->stage() == Stage::cycle; }, 100);
  double prev = t.c->phase();
  assert_true(prev >= 0.25 && prev < 0.27);
  for (int i = 0; i < 20; ++i) {
    t.c->step(kDt);
    assert_true(t.c->phase() > prev && t.c->gait_index() == 0 && t.c->stage() == Stage::cycle);
    prev = t.c->phase();
  }
}

static void stop_deadman_and_estop_during_a_rewind_behave(void**) {
  // A switch to wave_slow from wave at 0.6 through the stand pose rewinds to TP2 (0.3 s + exit
  // 0.5 s + entry 1 s against 0.8 s + 1 s + 1 s); a stop during the rewind drops the new gait.
  {
    ControllerHarness b;
    b.to_cycle("wave", 2.0);
    b.run_until([&] { return b.c.phase() >= 0.6 - 1e-9; }, 200);
    assert_true(b.ok(CoreCommand::walk("wave_slow", 8.0)));
    assert_true(b.c.state() == State::stopping && b.c.stage() == Stage::rewind);
    assert_string_equal(b.c.pending_gait_name(), "wave_slow");
    for (int i = 0; i < 5; ++i) b.c.step(kDt);
    assert_true(b.c.stage() == Stage::rewind);
    assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
    assert_string_equal(b.c.pending_gait_name(), "");
    b.stand_never_walking(1);
  }
  // The deadman runs out during a drive's rewind: stop there, the queued gait dropped.
  {
    firmware::ControllerConfig cfg;
    cfg.drive_deadman_s = 0.1;
    ControllerHarness b(cfg);
    b.to_standing();
    const CoreCommand drive = CoreCommand::drive("wave", 0.5, 0.0, 2.0);
    assert_true(b.ok(drive));
    b.run_until(
        [&] {
          assert_true(b.ok(drive));
          return b.c.stage() == Stage::cycle && b.c.phase() >= 0.6 - 1e-9;
        },
        500);
    assert_true(b.ok(CoreCommand::drive("wave_slow", 0.5, 0.0, 8.0)));
    assert_true(b.c.stage() == Stage::rewind);
    b.run_until([&] { return b.c.deadman_stops() == 1; }, 10);
    assert_true(b.c.stage() == Stage::rewind && b.c.state() == State::stopping);
    assert_false(b.c.drive_active());
    assert_string_equal(b.c.pending_gait_name(), "");
    b.stand_never_walking(1);
  }
  // The e-stop (fault) during a rewind: outputs off at once, latched until reset.
  {
    ControllerHarness b;
    b.to_cycle("wave", 2.0);
    b.run_until([&] { return b.c.phase() >= 0.6 - 1e-9; }, 200);
    assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
    b.c.step(kDt);
    assert_true(b.c.stage() == Stage::rewind);
    b.c.fault();
    assert_true(b.c.state() == State::fault && b.c.stage() == Stage::none);
    assert_false(b.c.outputs_enabled());
    for (int i = 0; i < 20; ++i) b.c.step(kDt);
    assert_true(b.c.state() == State::fault);
    assert_true(b.ok(CoreCommand::simple(CommandKind::reset)));
    assert_true(b.c.state() == State::off);
  }
}

static void jog_moves_one_servo_at_jog_speed_and_stand_returns(void**) {
  ControllerHarness b;
  b.to_standing();
  assert_true(b.ok(CoreCommand::jog(2, 0.3)));
  assert_true(b.c.state() == State::jog);
  const double start1 = b.c.angle_rad()[1];
  b.c.step(kDt);
  assert_near(b.c.angle_rad()[1], (start1 + 0.5 * kDt), 1e-12);  // 0.5 rad/s
  assert_true(b.c.angle_rad()[0] == b.f.set.stand.angle_rad[0]);
  b.run_until([&] { return b.c.angle_rad()[1] == 0.3; }, 200);
  assert_true(b.ok(CoreCommand::jog(5, -0.2)));
  assert_true(b.c.angle_rad()[1] == 0.3);
  assert_true(b.ok(CoreCommand::simple(CommandKind::stand)));
  b.run_until([&] { return b.c.stage() == Stage::hold; }, 200);
  assert_true(b.pose_is(b.f.set.stand, 0.0));
}

static void fault_is_latched_until_reset_or_off(void**) {
  ControllerHarness b;
  b.to_cycle();
  b.c.fault();
  assert_true(b.c.state() == State::fault);
  assert_false(b.c.outputs_enabled());
  assert_false(b.ok(CoreCommand::simple(CommandKind::stand)));
  assert_non_null(std::strstr(b.err, "stand: not allowed in state fault (send reset or off first)"));
  b.c.step(kDt);
  assert_true(b.c.state() == State::fault);
  assert_true(b.ok(CoreCommand::simple(CommandKind::reset)));
  assert_true(b.c.state() == State::off);
  b.c.fault();
  assert_true(b.ok(CoreCommand::simple(CommandKind::off)));
  assert_true(b.c.state() == State::off);
  assert_true(b.ok(CoreCommand::simple(CommandKind::stand)));
}

static void parking_runs_on_past_transition_points_without_an_exit(void**) {
  ControllerHarness b2;
  b2.to_cycle("wave", 2.0);
  for (int i = 0; i < 10; ++i) b2.c.step(kDt);  // phase 0.1: 0.25 is nearer but has no exit
  b2.c.begin_park();
  assert_false(b2.c.parked());
  b2.run_until([&] { return b2.c.parked(); }, 200);
  assert_near(b2.c.phase(), 0.5, 1e-12);
  assert_true(b2.pose_is(b2.f.keyframes[12]));
  for (int i = 0; i < 20; ++i) b2.c.step(kDt);
  assert_true(b2.pose_is(b2.f.keyframes[12]));  // holds there
  // wave_slow has an exit at transition point 0 only: from phase 0.1 it parks a cycle later.
  ControllerHarness b4;
  b4.to_cycle("wave_slow", 4.0);
  for (int i = 0; i < 20; ++i) b4.c.step(kDt);  // phase 0.1
  b4.c.begin_park();
  const int t = b4.run_until([&] { return b4.c.parked(); }, 400);
  assert_true(t >= 178 && t <= 181);  // 0.9 cycle of 4 s at 20 ms
  assert_near(b4.c.phase(), 0.0, 1e-12);
  assert_int_equal(b4.c.cycle(), 1);
  assert_true(b4.pose_is(b4.f.keyframes[0]));
  // ... unless that is beyond the park budget: then the nearest transition point (feet down,
  // no route out) rather than being powered off mid-step. 0.9 cycle of 4 s = 3.6 s > 2 s.
  ControllerHarness b5;
  b5.to_cycle("wave_slow", 4.0);
  for (int i = 0; i < 20; ++i) b5.c.step(kDt);
  b5.c.begin_park(2.0);
  b5.run_until([&] { return b5.c.parked(); }, 400);
  assert_near(b5.c.phase(), 0.25, 1e-12);
  assert_true(b5.pose_is(b5.f.keyframes[6]));
  // At 8 s (twice its shortest period) it hurries to that transition point: sooner than the
  // 0.9 cycle x 8 s = 7.2 s (360 ticks) walking on, and on the same pose.
  ControllerHarness b6;
  b6.to_cycle("wave_slow", 8.0);
  for (int i = 0; i < 40; ++i) b6.c.step(kDt);  // phase 0.1
  b6.c.begin_park();
  assert_true(b6.c.stage() == Stage::hurry);
  const int t6 = b6.run_until([&] { return b6.c.parked(); }, 400);
  if (!(t6 > 0 && t6 < 330)) fail_msg("hurried park took %d ticks, walking on 360", t6);
  assert_near(b6.c.phase(), 0.0, 1e-12);
  assert_int_equal(b6.c.cycle(), 1);
  assert_true(b6.pose_is(b6.f.keyframes[0]));
  // Standing parks at once.
  ControllerHarness b3;
  b3.to_standing();
  b3.c.begin_park();
  assert_true(b3.c.parked());
}

// The order of stages a run goes through, each listed once when it begins.
struct StageLog {
  struct Entry {
    State state;
    Stage stage;
    int gait;
    double phase;
    double angle[6];
  };
  std::vector<Entry> entries;
  void note(const Controller& c) {
    if (entries.empty() || entries.back().state != c.state() || entries.back().stage != c.stage() ||
        entries.back().gait != c.gait_index()) {
      Entry e{c.state(), c.stage(), c.gait_index(), c.phase(), {}};
      std::memcpy(e.angle, c.angle_rad(), sizeof e.angle);
      entries.push_back(e);
    }
  }
};

static void a_switch_runs_to_a_transition_point_with_an_exit_plays_it_then_the_new_entry(void**) {
  // wave_slow (gait 1) exits only from transition point 0: a switch at phase 0.1 runs on past
  // 0.25, 0.5 and 0.75 to phase 0 of the next cycle, plays exit 0, stands, then enters wave.
  // (Without rewinding: back to TP0 would be sooner, see the rewind tests.)
  firmware::ControllerConfig cfg;
  cfg.rewind = false;
  cfg.hurry = false;
  ControllerHarness b(cfg);
  b.to_cycle("wave_slow", 4.0);
  for (int i = 0; i < 20; ++i) b.c.step(kDt);
  assert_near(b.c.phase(), 0.1, 1e-9);
  assert_true(b.ok(CoreCommand::walk("wave", 2.0)));
  StageLog log;
  log.note(b.c);
  const int t = b.run_until(
      [&] {
        log.note(b.c);
        return b.c.gait_index() == 0 && b.c.stage() == Stage::cycle;
      },
      2000);
  assert_true(t > 0);
  struct Want {
    State state;
    Stage stage;
    int gait;
  };
  // The exit ends standing and the queued walk starts in that same tick (its ramp from the
  // stand pose to itself is empty), so standing never shows as a stage of its own.
  const Want want[] = {
      {State::stopping, Stage::cycle, 1}, {State::stopping, Stage::exit, 1}, {State::walking, Stage::ramp, 0},
      {State::walking, Stage::entry, 0},  {State::walking, Stage::cycle, 0},
  };
  const std::size_t n = sizeof want / sizeof want[0];
  if (log.entries.size() != n) fail_msg("%zu stages, want %zu", log.entries.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& e = log.entries[i];
    if (e.state != want[i].state || e.stage != want[i].stage || e.gait != want[i].gait) {
      fail_msg("stage %zu: %s/%s gait %d", i, firmware::to_string(e.state), firmware::to_string(e.stage), e.gait);
    }
  }
  // The exit began on transition point 0 (phase 0), the only one of wave_slow with an exit,
  // and the new gait started from exactly the stand pose.
  assert_near(log.entries[1].phase, 0.0, 1e-12);
  for (int j = 0; j < 6; ++j) assert_true(log.entries[2].angle[j] == b.f.set.stand.angle_rad[j]);
  // 0.9 cycle (3.6 s) + exit (1 s of table time, never faster than stored: the period 4 s is
  // below wave_slow's default 8 s) + entry (1 s at 2/2): 5.6 s = 280 ticks, plus a tick or two at
  // the joins.
  if (!(t >= 279 && t <= 283)) fail_msg("switch took %d ticks", t);
}

static void stop_and_the_end_of_cycles_skip_transition_points_without_an_exit(void**) {
  for (int wait = 10; wait < 200; wait += 37) {
    ControllerHarness b;
    b.to_cycle("wave_slow", 4.0);
    for (int i = 0; i < wait; ++i) b.c.step(kDt);
    assert_true(b.ok(CoreCommand::simple(CommandKind::stop)));
    StageLog log;
    b.run_until(
        [&] {
          log.note(b.c);
          return b.c.state() == State::standing;
        },
        1000);
    bool exited = false;
    for (const auto& e : log.entries) {
      if (e.stage != Stage::exit) continue;
      exited = true;
      if (std::fabs(e.phase) > 1e-12) fail_msg("wait %d: exit began at phase %g", wait, e.phase);
    }
    assert_true(exited);
    assert_true(b.pose_is(b.f.set.stand, 0.0));
  }
}

static void relax_limps_one_servo_and_hold_drives_it_again_where_it_was(void**) {
  ControllerHarness b;
  b.to_standing();
  assert_true(b.ok(CoreCommand::jog(2, 0.2)));
  b.run_until([&] { return b.c.angle_rad()[1] == 0.2; }, 200);
  assert_true(b.ok(CoreCommand::relax(2)));
  assert_true(b.c.state() == State::jog);
  assert_true(b.c.relaxed()[1]);
  for (int j = 0; j < 6; ++j) {
    if (j != 1) assert_false(b.c.relaxed()[j]);
  }
  // Refused on the relaxed servo; the others still jog.
  assert_false(b.ok(CoreCommand::jog(2, 0.1)));
  assert_string_equal(b.err, "jog: servo 2 is relaxed (send hold 2 first)");
  assert_true(b.ok(CoreCommand::jog(4, 0.1)));
  for (int i = 0; i < 50; ++i) b.c.step(kDt);
  assert_true(b.c.angle_rad()[1] == 0.2);  // its command is frozen while limp
  assert_true(b.ok(CoreCommand::hold(2)));
  assert_false(b.c.relaxed()[1]);
  assert_true(b.c.angle_rad()[1] == 0.2);
  assert_true(b.ok(CoreCommand::jog(2, 0.1)));
  // stand and off re-engage / clear every relaxed servo.
  assert_true(b.ok(CoreCommand::relax(5)));
  assert_true(b.ok(CoreCommand::simple(CommandKind::stand)));
  assert_false(b.c.relaxed()[4]);
  b.run_until([&] { return b.c.stage() == Stage::hold; }, 200);
  assert_true(b.ok(CoreCommand::relax(5)));  // from standing still: jog state, others hold the stand pose
  assert_true(b.c.state() == State::jog);
  assert_true(b.pose_is(b.f.set.stand, 0.0));
  assert_true(b.ok(CoreCommand::simple(CommandKind::off)));
  assert_false(b.c.relaxed()[4]);
  // Not during the stand ramp.
  firmware::ControllerConfig cfg;
  cfg.has_initial_pose = true;
  for (int j = 0; j < 6; ++j) cfg.initial_pose.angle_rad[j] = 0.3;
  ControllerHarness r(cfg);
  assert_true(r.ok(CoreCommand::simple(CommandKind::stand)));
  assert_false(r.ok(CoreCommand::relax(1)));
  assert_string_equal(r.err, "relax: not allowed in state standing while ramping (only standing still or jogging)");
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(starts_off_and_stand_ramps_to_the_stand_pose_within_the_slew_limit),
      cmocka_unit_test(walking_plays_entry_then_the_table_at_the_requested_period),
      cmocka_unit_test(a_walk_of_n_cycles_exits_and_ends_standing_exactly),
      cmocka_unit_test(stop_always_ends_on_a_transition_point_that_has_an_exit),
      cmocka_unit_test(walking_the_gait_that_is_stopping_walks_it_again_after_the_stop),
      cmocka_unit_test(entry_and_exit_join_the_cycle_without_a_velocity_jump),
      cmocka_unit_test(sequences_keep_their_own_pace_at_a_shorter_period_and_slow_with_a_longer_one),
      cmocka_unit_test(walking_starts_on_the_transition_point_the_entry_ends_on),
      cmocka_unit_test(a_stop_takes_the_transition_point_that_stands_soonest),
      cmocka_unit_test(stop_during_entry_finishes_it_then_exits),
      cmocka_unit_test(walking_another_gait_switches_through_the_stand_pose),
      cmocka_unit_test(rejected_commands_name_the_problem_and_change_nothing),
      cmocka_unit_test(a_period_the_slew_limit_cannot_follow_is_refused),
      cmocka_unit_test(set_period_eases_the_phase_rate_without_a_jump),
      cmocka_unit_test(a_switch_plays_the_direct_sequence_when_it_starts_the_new_gait_soonest),
      cmocka_unit_test(a_switch_between_coinciding_stances_needs_no_move),
      cmocka_unit_test(a_switch_hurries_to_the_transition_point_ahead_when_walking_on_is_slower),
      cmocka_unit_test(a_stop_hurries_to_its_exit_and_stands_sooner),
      cmocka_unit_test(a_switch_goes_through_the_stand_pose_when_that_is_sooner),
      cmocka_unit_test(a_stop_during_a_switch_stops_the_new_gait),
      cmocka_unit_test(a_stop_rewinds_only_when_the_transition_point_just_passed_stands_sooner),
      cmocka_unit_test(a_rewind_retraces_the_cycle_to_exactly_the_transition_points_pose),
      cmocka_unit_test(a_switch_rewinds_to_a_direct_switch_just_passed),
      cmocka_unit_test(stop_deadman_and_estop_during_a_rewind_behave),
      cmocka_unit_test(jog_moves_one_servo_at_jog_speed_and_stand_returns),
      cmocka_unit_test(fault_is_latched_until_reset_or_off),
      cmocka_unit_test(parking_runs_on_past_transition_points_without_an_exit),
      cmocka_unit_test(a_switch_runs_to_a_transition_point_with_an_exit_plays_it_then_the_new_entry),
      cmocka_unit_test(stop_and_the_end_of_cycles_skip_transition_points_without_an_exit),
      cmocka_unit_test(relax_limps_one_servo_and_hold_drives_it_again_where_it_was),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
