// Tests of firmware/deadband: no hunting at rest, centred staircase in motion, reversals,
// synchronous steps of several servos.
#include <cmath>
#include <cstring>
#include <functional>

#include "firmware/deadband.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using firmware::DeadbandServoModel;
using firmware::DeadbandShaper;

namespace {

constexpr double kDb50Hz = 1.138;  // 0.5 deg at 636.62 us/rad, 4.88 us/count
constexpr double kMargin50Hz = 0.114;

struct Run {
  double mean = 0, max_abs = 0;
  unsigned sent_changes = 0, ignored = 0;
};

// Drives a shaper + servo model along target(t) (counts) at 50 Hz, error sampled 10x per tick
// at sub-interval midpoints.
Run drive(DeadbandShaper& sh, double db, const std::function<double(double)>& target, int ticks) {
  DeadbandServoModel servo(db);
  Run r;
  double sum = 0;
  int n = 0;
  const double dt = 0.02;
  std::uint16_t prev = 0;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    const double motion = std::fabs(target(t + dt) - target(t));
    const std::uint16_t c = sh.shape(target(t), motion);
    sh.commit(c);
    const double before = servo.setpoint_counts();
    const bool accepted = servo.command(c);
    if (k > 0 && c != prev) ++r.sent_changes;
    if (!accepted && c != before) ++r.ignored;  // a command the servo silently dropped
    prev = c;
    assert_true(sh.setpoint_counts() == servo.setpoint_counts());  // model in step with servo
    if (k < 5) continue;  // settle
    for (int s = 0; s < 10; ++s) {
      const double e = servo.setpoint_counts() - target(t + dt * (s + 0.5) / 10.0);
      sum += e;
      ++n;
      r.max_abs = std::fmax(r.max_abs, std::fabs(e));
    }
  }
  r.mean = sum / n;
  return r;
}

constexpr int kGroup = 3;

struct GroupRun {
  Run servo[kGroup];
  unsigned steps = 0;           // setpoint changes the servo models took, all servos
  unsigned step_ticks = 0;      // ticks with at least one of them
  unsigned shared_steps = 0;    // steps taken in a tick where another servo stepped too
  unsigned rest_changes = 0;    // command changes sent to a servo whose target rests
  unsigned without_servo0 = 0;  // steps of servos 1.. in ticks where servo 0 did not step
};

// Drives kGroup shapers + servo models at 50 Hz, together (shape_group) or each on its own;
// error sampled as in drive().
GroupRun drive_group(bool together, const std::function<double(int, double)>& target, int ticks) {
  DeadbandShaper sh[kGroup];
  DeadbandServoModel servo[kGroup] = {DeadbandServoModel(kDb50Hz), DeadbandServoModel(kDb50Hz),
                                      DeadbandServoModel(kDb50Hz)};
  for (auto& s : sh) s.configure(kDb50Hz, kMargin50Hz, true);
  GroupRun g;
  double sum[kGroup] = {};
  int n = 0;
  const double dt = 0.02;
  std::uint16_t prev[kGroup] = {};
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    double q[kGroup], v[kGroup];
    std::uint16_t c[kGroup];
    for (int i = 0; i < kGroup; ++i) {
      q[i] = target(i, t);
      v[i] = q[i] - target(i, t - dt);  // backward difference, as the controller's rates
    }
    if (together) {
      firmware::shape_group(sh, q, v, nullptr, kGroup, c);
    } else {
      for (int i = 0; i < kGroup; ++i) c[i] = sh[i].shape(q[i], std::fabs(v[i]));
    }
    int stepped = 0;
    bool took[kGroup] = {};
    for (int i = 0; i < kGroup; ++i) {
      sh[i].commit(c[i]);
      const double before = servo[i].setpoint_counts();
      const bool accepted = servo[i].command(c[i]);
      if (!accepted && c[i] != before) ++g.servo[i].ignored;
      took[i] = accepted && k > 0;
      if (k > 0 && c[i] != prev[i]) ++g.servo[i].sent_changes;
      if (k > 0 && c[i] != prev[i] && target(i, t + dt) == q[i] && v[i] == 0) ++g.rest_changes;
      prev[i] = c[i];
      assert_true(sh[i].setpoint_counts() == servo[i].setpoint_counts());
      stepped += took[i];
    }
    g.steps += stepped;
    if (!took[0]) g.without_servo0 += stepped;
    g.step_ticks += stepped > 0;
    if (stepped > 1) g.shared_steps += stepped;
    if (k < 5) continue;
    for (int i = 0; i < kGroup; ++i) {
      for (int s = 0; s < 10; ++s) {
        const double e = servo[i].setpoint_counts() - target(i, t + dt * (s + 0.5) / 10.0);
        sum[i] += e;
        g.servo[i].max_abs = std::fmax(g.servo[i].max_abs, std::fabs(e));
      }
    }
    n += 10;
  }
  for (int i = 0; i < kGroup; ++i) g.servo[i].mean = sum[i] / n;
  return g;
}

// Three servos at 0.23, 0.11 and 0.07 counts per tick: slow enough that every one steps by
// the minimum step, at unrelated rates, so on their own they almost never step together.
double three_ramps(int i, double t) {
  static const double speed[kGroup] = {0.23, -0.11, 0.07};
  return 500.0 + 17.3 * i + speed[i] * t / 0.02;  // within 0..4095 for 3000 ticks
}

}  // namespace

static void min_step_is_the_least_count_step_beyond_the_deadband(void**) {
  DeadbandShaper sh;
  sh.configure(kDb50Hz, kMargin50Hz, true);
  assert_int_equal(sh.min_step_counts(), 2);
  sh.configure(6.83, 0.68, true);  // 300 Hz PWM
  assert_int_equal(sh.min_step_counts(), 8);
  sh.configure(0.0, 0.0, true);
  assert_int_equal(sh.min_step_counts(), 1);
}

static void first_command_after_power_up_is_sent_unshaped(void**) {
  DeadbandShaper sh;
  sh.configure(kDb50Hz, kMargin50Hz, true);
  assert_false(sh.known());
  assert_int_equal(sh.shape(307.6, 0.5), 308);
  sh.commit(308);
  assert_true(sh.known());
  sh.reset();
  assert_int_equal(sh.shape(300.2, 0.5), 300);
}

static void a_resting_servo_never_hunts(void**) {
  for (double frac = 0.0; frac < 1.0; frac += 0.05) {
    DeadbandShaper sh;
    sh.configure(kDb50Hz, kMargin50Hz, true);
    const Run r = drive(sh, kDb50Hz, [&](double) { return 300.0 + frac; }, 300);
    assert_int_equal(r.sent_changes, 0);
    assert_true(r.max_abs <= 0.5 + 1e-9);
  }
  // Coming to rest after motion: at most the motion's own steps, then silence.
  DeadbandShaper sh;
  sh.configure(kDb50Hz, kMargin50Hz, true);
  DeadbandServoModel servo(kDb50Hz);
  std::uint16_t last = 0;
  int changes_after_stop = 0;
  for (int k = 0; k < 400; ++k) {
    const double q = k < 100 ? 300 + 0.05 * k : 305.0 + 0.37;
    const double motion = k < 100 ? 0.05 : 0.0;
    const std::uint16_t c = sh.shape(q, motion);
    sh.commit(c);
    servo.command(c);
    if (k > 101 && c != last) ++changes_after_stop;
    last = c;
  }
  // The target stepped 0.42 counts at the stop: one move to the closer reachable count
  // (306, error 0.63 < 1.37), then silence.
  assert_true(changes_after_stop <= 1);
  assert_near(servo.setpoint_counts(), 305.37, 1.0 + 1e-9);
}

static void shaped_staircase_is_centred_where_naive_lags(void**) {
  const double v = 0.1;  // counts per tick: slow, 20 ticks per 2-count step
  DeadbandShaper naive, shaped;
  naive.configure(kDb50Hz, kMargin50Hz, false);
  shaped.configure(kDb50Hz, kMargin50Hz, true);
  auto ramp = [&](double t) { return 200.0 + v * t / 0.02; };
  const Run rn = drive(naive, kDb50Hz, ramp, 1000);
  const Run rs = drive(shaped, kDb50Hz, ramp, 1000);
  // Naive: the servo moves only when round(q) is 2 counts away (q = s + 1.5), so its error
  // runs from +0.5 down to -1.5: it trails by half a count on average.
  assert_true(rn.mean < -0.4 && rn.mean > -0.6);
  assert_true(rn.max_abs > 1.4);
  assert_near(rs.mean, 0.0, 0.15);
  assert_true(rs.max_abs <= 1.0 + v + 1e-9);  // S/2 plus one tick of motion
  assert_true(rs.max_abs < rn.max_abs);
  assert_int_equal(rs.ignored, 0);  // every changed command was a real step
}

static void reversals_keep_the_error_within_half_a_step(void**) {
  DeadbandShaper shaped, naive;
  shaped.configure(kDb50Hz, kMargin50Hz, true);
  naive.configure(kDb50Hz, kMargin50Hz, false);
  // 6 counts amplitude, 4 s period: slow enough for the deadband to matter, many reversals.
  auto wave = [](double t) { return 400.0 + 6.0 * std::sin(2 * 3.14159265358979 * t / 4.0); };
  const Run rs = drive(shaped, kDb50Hz, wave, 2000);
  const Run rn = drive(naive, kDb50Hz, wave, 2000);
  assert_true(rs.max_abs <= 1.0 + 0.2 + 1e-9);
  assert_near(rs.mean, 0.0, 0.1);
  assert_true(rs.max_abs < rn.max_abs);
  assert_int_equal(rs.ignored, 0);
}

static void fast_motion_leads_by_half_a_tick(void**) {
  DeadbandShaper shaped;
  shaped.configure(kDb50Hz, kMargin50Hz, true);
  const Run rs = drive(shaped, kDb50Hz, [](double t) { return 100.0 + 5.3 * t / 0.02; }, 200);
  // 5.3 counts per tick: centred over each tick the error stays within +-2.65 (+0.5 rounding).
  assert_true(rs.max_abs <= 3.15 + 1e-9);
  assert_near(rs.mean, 0.0, 0.3);
}

static void synchronous_steps_are_taken_in_the_same_ticks(void**) {
  const GroupRun alone = drive_group(false, three_ramps, 3000);
  const GroupRun together = drive_group(true, three_ramps, 3000);
  // Alone: the three staircases share a tick only by coincidence.
  assert_true(alone.shared_steps * 5 < alone.steps);
  // Together: the slower servos step only in ticks where the fastest (the pacer) steps, so
  // there are no more step ticks than the pacer's own steps (measured 345 vs 585 alone) and
  // most steps share their tick (495 of 615; not all: a servo that has just stepped holds).
  assert_int_equal(together.without_servo0, 0);
  assert_true(alone.without_servo0 > 200);
  assert_true(together.shared_steps * 4 >= together.steps * 3);
  assert_true(together.step_ticks * 3 < alone.step_ticks * 2);
  // The same number of stairs (within a few): the servos do not step more often.
  assert_true(together.steps <= alone.steps + 6);
  for (int i = 0; i < kGroup; ++i) {
    assert_int_equal(together.servo[i].ignored, 0);  // every changed command was a real step
    // Centred, no bias: the common lead keeps each staircase on its own trajectory.
    assert_near(together.servo[i].mean, 0.0, 0.15);
    // A step tick's step leaves at most 3/4 S; a servo's own step waits at most S/2 + S/4.
    assert_true(together.servo[i].max_abs <= 1.5 + 0.23 + 1e-9);
  }
}

static void a_resting_servo_never_moves_while_the_others_step(void**) {
  for (double frac = 0.0; frac < 1.0; frac += 0.1) {
    // Servo 1 rests at a fractional count; 0 and 2 ramp at different speeds and reverse.
    auto target = [&](int i, double t) {
      if (i == 1) return 250.0 + frac;
      return 400.0 + (i == 0 ? 8.0 : -5.0) * std::sin(2 * 3.14159265358979 * t / (i == 0 ? 6.0 : 9.0));
    };
    const GroupRun g = drive_group(true, target, 1500);
    assert_int_equal(g.rest_changes, 0);
    assert_int_equal(g.servo[1].sent_changes, 0);
    assert_true(g.servo[1].max_abs <= 0.5 + 1e-9);  // the first command's nearest count
    assert_true(g.servo[0].sent_changes > 20 && g.servo[2].sent_changes > 10);
    // Through the reversals the moving ones stay within the bounds of the steady ramps.
    for (int i : {0, 2}) {
      assert_true(g.servo[i].max_abs <= 1.5 + 0.17 + 1e-9);
      assert_int_equal(g.servo[i].ignored, 0);
    }
  }
}

static void synchronous_quantisation_adds_no_bias(void**) {
  // Offsets of the ramps' starting fraction of a count: the mean error over a long run stays
  // near zero for every offset (a one-sided rounding would show as a constant mean).
  double worst = 0, sum = 0;
  int runs = 0;
  for (double frac = 0.0; frac < 1.0; frac += 0.125) {
    auto target = [&](int i, double t) { return three_ramps(i, t) + frac; };
    const GroupRun g = drive_group(true, target, 2000);
    for (const Run& r : g.servo) {
      worst = std::fmax(worst, std::fabs(r.mean));
      sum += r.mean;
      ++runs;
    }
  }
  assert_true(worst < 0.2);
  assert_near(sum / runs, 0.0, 0.05);
}

static void group_leaves_unused_servos_untouched(void**) {
  DeadbandShaper sh[2];
  for (auto& s : sh) s.configure(kDb50Hz, kMargin50Hz, true);
  const double q[2] = {300.4, 200.0}, v[2] = {0.5, 0.5};
  const bool use[2] = {true, false};
  std::uint16_t out[2] = {7, 7};
  firmware::shape_group(sh, q, v, use, 2, out);
  assert_int_equal(out[0], 300);  // unknown setpoint: sent unshaped
  assert_int_equal(out[1], 7);
}

static void config_out_of_range_names_the_field(void**) {
  std::string why;
  firmware::DeadbandConfig c;
  assert_true(firmware::validate(c, &why));
  c.deadband_rad = 0.2;
  assert_false(firmware::validate(c, &why));
  assert_non_null(std::strstr(why.c_str(), "deadband_rad (0.2)"));
  c.deadband_rad = 0.01;
  c.margin_rad = -1;
  assert_false(firmware::validate(c, &why));
  assert_non_null(std::strstr(why.c_str(), "margin_rad (-1)"));
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(min_step_is_the_least_count_step_beyond_the_deadband),
      cmocka_unit_test(first_command_after_power_up_is_sent_unshaped),
      cmocka_unit_test(a_resting_servo_never_hunts),
      cmocka_unit_test(shaped_staircase_is_centred_where_naive_lags),
      cmocka_unit_test(reversals_keep_the_error_within_half_a_step),
      cmocka_unit_test(fast_motion_leads_by_half_a_tick),
      cmocka_unit_test(synchronous_steps_are_taken_in_the_same_ticks),
      cmocka_unit_test(a_resting_servo_never_moves_while_the_others_step),
      cmocka_unit_test(synchronous_quantisation_adds_no_bias),
      cmocka_unit_test(group_leaves_unused_servos_untouched),
      cmocka_unit_test(config_out_of_range_names_the_field),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
