// Tests of firmware/rt_core + safety: mailbox and replies, status, the one shutdown path on
// injected NACK / e-stop / overrun streak / SIGTERM, GPIO power and LED.
#include <signal.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tests/firmware/core_harness.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using firmware::CoreCommand;
using firmware::CommandKind;
using firmware::State;
using test::CoreHarness;



static void commands_go_through_the_mailbox_and_get_one_reply_each(void**) {
  CoreHarness b;
  std::uint32_t seq = 0;
  char err[firmware::kErrorChars] = "";
  // Static errors come back at once and queue nothing.
  assert_false(b.core.post(CoreCommand::walk("nope"), &seq, err, sizeof err));
  assert_non_null(std::strstr(err, "unknown gait 'nope'"));
  // State errors come back in the reply.
  firmware::CoreReply r = b.call(CoreCommand::walk("wave"));
  assert_false(r.ok);
  assert_string_equal(r.message, "walk: not allowed in state off (send stand first)");
  r = b.call(CoreCommand::simple(CommandKind::stand));
  assert_true(r.ok);
  assert_string_equal(r.message, "");
  assert_true(b.core.controller().state() == State::standing);
  // More than the queue holds is refused with a clear message, nothing lost silently.
  int accepted = 0;
  for (int i = 0; i < 12; ++i) {
    if (b.core.post(CoreCommand::simple(CommandKind::stand), &seq, err, sizeof err)) ++accepted;
  }
  assert_int_equal(accepted, 8);
  assert_non_null(std::strstr(err, "command queue full"));
  b.run(2);  // 4 commands a tick
  int replies = 0;
  while (b.core.take_reply(&r)) ++replies;
  assert_int_equal(replies, 8);
}

static void status_snapshot_reports_state_gait_phase_and_counts(void**) {
  CoreHarness b;
  b.walk_a_while(80);
  const firmware::CoreStatus s = b.status();
  assert_true(s.state == State::walking);
  assert_string_equal(s.gait, "wave");
  assert_string_equal(s.next_gait, "");
  assert_true(s.outputs_live);
  assert_true(s.period_s == 2.0);
  for (int i = 0; i < 6; ++i) {
    assert_int_equal(s.counts[i], b.rig.chip.off_count(b.rig.cal[i].channel));
    assert_near(s.commanded_angle_rad[i], b.core.controller().angle_rad()[i], 1e-15);
  }
  assert_true(s.period_error.samples > 0);
  assert_string_equal(s.fault_reason, "");
  // Nothing new: read says so.
  firmware::CoreStatus again;
  assert_false(b.core.read_status(&again));
  assert_int_equal(again.tick, s.tick);
}

static void transient_nacks_within_the_budget_do_not_shut_down(void**) {
  CoreHarness b;
  b.walk_a_while(20);
  const int budget = firmware::SafetyConfig{}.i2c_retry_budget;  // crawl6d.toml's default
  b.rig.bus.fail_next(budget, hal::Status::nack);
  b.run(5);
  assert_true(b.core.controller().state() == State::walking);
  assert_int_equal(b.status().bus_failures, budget);
}

static void nacks_past_the_retry_budget_take_the_shutdown_path(void**) {
  CoreHarness b;
  b.walk_a_while(20);
  assert_true(b.power.active());
  const int budget = firmware::SafetyConfig{}.i2c_retry_budget;
  b.rig.bus.fail_next(budget + 1, hal::Status::nack);
  b.run(budget + 1);
  assert_true(b.core.controller().state() == State::fault);
  assert_true(b.core.safety().tripped());
  char want[128];
  std::snprintf(want, sizeof want, "PCA9685 burst failed %d ticks in a row (nack (device did not acknowledge))", budget + 1);
  assert_string_equal(b.core.safety().reason(), want);
  assert_true(b.all_dark());  // the all-off write went through once the bus recovered
  assert_false(b.power.active());
  b.run(30);
  assert_true(b.all_dark());  // latched: nothing is written any more
  const firmware::CoreStatus s = b.status();
  assert_true(s.state == State::fault);
  assert_false(s.outputs_live);
  assert_non_null(std::strstr(s.fault_reason, "burst failed"));
  // Latched until reset; then off, then it can stand again.
  assert_false(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  assert_true(b.call(CoreCommand::simple(CommandKind::reset)).ok);
  assert_true(b.core.controller().state() == State::off);
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(2);
  assert_false(b.all_dark());
}

static void a_dead_bus_is_recorded_in_the_reason(void**) {
  CoreHarness b;
  b.walk_a_while(20);
  b.rig.bus.fail_always(hal::Status::io_error);
  b.run(4);
  assert_non_null(std::strstr(b.core.safety().reason(), "all-off write also failed (i/o error)"));
  assert_false(b.power.active());  // the power line is the backup path
}

static void estop_shuts_down_and_blocks_reset_while_held(void**) {
  CoreHarness b;
  b.walk_a_while(30);
  b.estop.set(true);
  b.run(1);
  assert_true(b.core.controller().state() == State::fault);
  assert_string_equal(b.core.safety().reason(), "e-stop input active");
  assert_true(b.all_dark());
  firmware::CoreReply r = b.call(CoreCommand::simple(CommandKind::reset));
  assert_false(r.ok);
  assert_string_equal(r.message, "reset: fault cannot be cleared: e-stop is still active");
  b.estop.set(false);
  b.run(1);
  assert_true(b.call(CoreCommand::simple(CommandKind::reset)).ok);
  assert_true(b.core.controller().state() == State::off);
}

static void an_unreadable_estop_counts_as_pressed_past_its_budget(void**) {
  CoreHarness b;
  b.walk_a_while(10);
  b.estop.fail_next(2);
  b.run(3);
  assert_true(b.core.controller().state() == State::walking);
  b.estop.fail_next(3);
  b.run(3);
  assert_true(b.core.controller().state() == State::fault);
  assert_string_equal(b.core.safety().reason(), "e-stop input unreadable 3 times in a row (i/o error)");
}

static void a_streak_of_missed_deadlines_takes_the_shutdown_path(void**) {
  CoreHarness b;
  b.walk_a_while(10);
  const int limit = firmware::SafetyConfig{}.missed_deadline_limit;  // crawl6d.toml's default
  b.extra_compute_ns = 25'000'000;  // every tick longer than the 20 ms period
  b.run(limit + 3);
  assert_true(b.core.controller().state() == State::fault);
  char want[128];
  std::snprintf(want, sizeof want, "missed %d loop deadlines in a row (limit %d)", limit + 1, limit);
  assert_string_equal(b.core.safety().reason(), want);
  assert_true(b.all_dark());
  assert_true(b.status().overruns >= limit + 1);
}

static void sigterm_parks_at_a_transition_point_then_shuts_down(void**) {
  CoreHarness b;
  b.walk_a_while(60);  // entry (50 ticks) then 10 ticks into the cycle: phase 0.1
  b.core.request_terminate();
  const std::int64_t ran = b.run(500);
  assert_true(b.core.finished());
  assert_true(ran < 500);
  assert_string_equal(b.core.safety().reason(), "SIGTERM: stopped at a transition point");
  assert_true(b.all_dark());
  // The last commanded pose is transition point 2 (phase 0.5, keyframe 12) exactly: point 1
  // (0.25) is nearer but the wave has no exit there.
  for (int j = 0; j < 6; ++j) {
    assert_near(b.core.controller().angle_rad()[j], b.f.keyframes[12].angle_rad[j], 1e-12);
  }
  // Done: any further tick ends the loop at once and writes nothing.
  b.rig.bus.set_logging(true);
  assert_int_equal(b.run(10), 1);
  assert_int_equal(b.rig.bus.log().size(), 0);
}

static void sigterm_gives_up_after_its_timeout(void**) {
  firmware::CoreConfig c;
  c.safety.terminate_timeout_s = 0.1;
  CoreHarness b(c);
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(3);
  assert_true(b.call(CoreCommand::walk("wave_slow", 40.0)).ok);
  b.run(300);  // into the cycle; next transition point is seconds away at 40 s per cycle
  b.core.request_terminate();
  const std::int64_t ran = b.run(100);
  assert_true(ran <= 7);
  assert_string_equal(b.core.safety().reason(), "SIGTERM: no transition point reached within 0.1 s");
  assert_true(b.all_dark());
}

static void sigterm_while_standing_turns_the_outputs_off_at_once(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(5);
  b.core.request_terminate();
  assert_int_equal(b.run(10), 1);
  assert_true(b.core.finished());
  assert_string_equal(b.core.safety().reason(), "SIGTERM: outputs off");
  assert_true(b.all_dark());
  assert_false(b.power.active());
}

// The reason names the signal that asked for the stop, not always SIGTERM.
static void the_shutdown_reason_names_the_signal(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(5);
  b.core.request_terminate(SIGINT);
  assert_int_equal(b.run(10), 1);
  assert_string_equal(b.core.safety().reason(), "SIGINT: outputs off");
}

// Lockstep determinism: the same commands on the manual clock give the same register
// history, bit for bit (style guide: simulation must be deterministic).
static std::uint64_t run_scenario_hash() {
  CoreHarness b;
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over every tick's channel counts
  auto mix = [&] {
    for (unsigned ch = 0; ch < 16; ++ch) {
      h = (h ^ b.rig.chip.off_count(ch) ^ (b.rig.chip.full_off(ch) ? 0x10000u : 0u)) * 1099511628211ull;
    }
  };
  b.call(CoreCommand::simple(CommandKind::stand));
  for (int i = 0; i < 10; ++i, b.run(1)) mix();
  b.call(CoreCommand::walk("wave", 3.0, 2));
  for (int i = 0; i < 200; ++i, b.run(1)) mix();
  b.call(CoreCommand::set_period(5.0));
  for (int i = 0; i < 600; ++i, b.run(1)) mix();
  return h;
}

static void the_same_inputs_give_the_same_outputs_bit_for_bit(void**) {
  const std::uint64_t a = run_scenario_hash();
  assert_true(a == run_scenario_hash());
}

static void power_and_led_follow_the_outputs(void**) {
  CoreHarness b;
  b.run(2);
  assert_false(b.power.active());
  assert_false(b.led.active());
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  assert_true(b.power.active());
  assert_true(b.led.active());
  assert_true(b.call(CoreCommand::simple(CommandKind::off)).ok);
  assert_false(b.power.active());
  assert_true(b.all_dark());
  // Fault: LED blinks at 1 Hz (25 ticks on, 25 off), power stays off.
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.estop.set(true);
  unsigned toggles = 0;
  bool last = b.led.active();
  for (int i = 0; i < 100; ++i) {
    b.run(1);
    if (b.led.active() != last) ++toggles;
    last = b.led.active();
    assert_false(b.power.active());
  }
  assert_true(toggles >= 3 && toggles <= 5);
}

// Pulse (counts) of every servo channel on the chip, -1 when full off.
static std::array<int, 6> chip_counts(const CoreHarness& b) {
  std::array<int, 6> c{};
  for (int i = 0; i < 6; ++i) {
    const unsigned ch = b.rig.cal[i].channel;
    c[i] = b.rig.chip.full_off(ch) ? -1 : b.rig.chip.off_count(ch);
  }
  return c;
}

static void relax_turns_exactly_that_channel_full_off_and_hold_drives_it_again(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(5);
  const std::array<int, 6> standing = chip_counts(b);
  for (int c : standing) assert_true(c > 0);
  assert_true(b.call(CoreCommand::relax(4)).ok);
  for (int t = 0; t < 25; ++t) {
    b.run(1);
    const std::array<int, 6> now = chip_counts(b);
    for (int i = 0; i < 6; ++i) {
      if (i == 3) assert_int_equal(now[i], -1);  // servo 4 limp
      else assert_int_equal(now[i], standing[i]);  // the others hold their pulses
    }
  }
  const firmware::CoreStatus s = b.status();
  assert_true(s.relaxed[3] && !s.relaxed[2]);
  assert_int_equal(s.counts[3], 0);
  assert_true(s.outputs_live);
  // Unused channels of the burst span (4 and 6) stay off too.
  assert_true(b.rig.chip.full_off(4) && b.rig.chip.full_off(6));
  // hold: driven again at its last commanded angle, i.e. the pulse it had.
  assert_true(b.call(CoreCommand::hold(4)).ok);
  b.run(1);
  assert_true(chip_counts(b) == standing);
}

// CalibrationSet-like copy of the rig's calibrations, for editing.
struct Cal {
  firmware::ServoCalibration s[6];
  explicit Cal(const CoreHarness& b) { std::copy(b.rig.cal, b.rig.cal + 6, s); }
};

static firmware::CoreReply post_cal(CoreHarness& b, const Cal& c) {
  std::uint32_t seq = 0;
  firmware::CoreReply r;
  if (!b.core.post_calibration(c.s, &seq, r.message, sizeof r.message)) return r;
  b.run(1);
  assert_true(b.core.take_reply(&r));
  assert_int_equal(r.seq, seq);
  return r;
}

static void a_new_zero_while_jogging_keeps_every_pulse(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  assert_true(b.call(CoreCommand::jog(3, 0.1)).ok);
  b.run(30);
  const std::array<int, 6> before = chip_counts(b);
  // calib zero 3: the present pulse of servo 3 becomes its zero.
  Cal c(b);
  c.s[2].zero_pulse_us = firmware::angle_to_pulse_us(b.rig.cal[2], b.core.controller().angle_rad()[2]);
  assert_true(post_cal(b, c).ok);
  assert_near(b.core.controller().angle_rad()[2], 0.0, 1e-9);  // same pulse, now called 0
  for (int t = 0; t < 50; ++t) {
    b.run(1);
    if (chip_counts(b) != before) fail_msg("tick %d: a pulse changed after the new zero", t);
  }
  assert_true(b.core.controller().state() == State::jog);
}

static void a_new_calibration_while_standing_ramps_within_the_new_limits(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(20);
  const std::array<int, 6> before = chip_counts(b);
  Cal c(b);
  c.s[0].zero_pulse_us += 120;  // the stand pose of servo 1 is 120 us (~24 counts) away now
  c.s[0].max_pulse_us = c.s[0].zero_pulse_us + 140;
  c.s[4].us_per_rad *= 1.1;
  assert_true(post_cal(b, c).ok);
  std::uint16_t lo[6], hi[6];
  for (int i = 0; i < 6; ++i) {
    lo[i] = b.core.output().min_counts(i);
    hi[i] = b.core.output().max_counts(i);
  }
  // 2 rad/s * 20 ms * 600 us/rad = 24 us = 4.9 counts a tick; the deadband shaper may lead by
  // its step (2 counts) more. A jump would be the whole 24 counts at once. t = 0 is the tick
  // that applied the calibration.
  std::array<int, 6> prev = before;
  int biggest = 0;
  for (int t = 0; t < 60; ++t) {
    if (t > 0) b.run(1);
    const std::array<int, 6> now = chip_counts(b);
    for (int i = 0; i < 6; ++i) {
      assert_true(now[i] >= lo[i] && now[i] <= hi[i]);
      biggest = std::max(biggest, std::abs(now[i] - prev[i]));
    }
    prev = now;
  }
  if (biggest > 8) fail_msg("a pulse moved %d counts in one tick", biggest);
  print_message("new calibration while standing: largest one-tick change %d counts (a jump: %d)\n", biggest,
                prev[0] - before[0]);
  // Arrived at the stand pose as the new calibration puts it.
  const double want_us = firmware::angle_to_pulse_us(c.s[0], b.f.set.stand.angle_rad[0]);
  assert_near(b.rig.chip.pulse_us(c.s[0].channel), want_us, 1.5 * b.core.output().period_us() / 4096);
  assert_true(prev[0] - before[0] >= 20);
  assert_true(b.core.controller().stage() == firmware::Stage::hold);
}

static void calibrations_that_would_move_a_servo_at_once_are_refused_and_change_nothing(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(20);
  const std::array<int, 6> before = chip_counts(b);
  auto expect_refused = [&](const Cal& c, const char* part) {
    const firmware::CoreReply r = post_cal(b, c);
    assert_false(r.ok);
    if (!std::strstr(r.message, part)) fail_msg("got '%s', want '%s'", r.message, part);
    b.run(3);
    assert_true(chip_counts(b) == before);
    for (int i = 0; i < 6; ++i) {
      assert_true(b.core.output().calibration(i).zero_pulse_us == b.rig.cal[i].zero_pulse_us);
      assert_true(b.core.output().calibration(i).channel == b.rig.cal[i].channel);
    }
  };
  Cal channel(b);
  channel.s[1].channel = 12;
  expect_refused(channel, "servo 2: channel 3 -> 12 cannot change while the outputs are on (send off first)");
  Cal narrow(b);
  narrow.s[2].min_pulse_us = b.rig.chip.pulse_us(b.rig.cal[2].channel) + 5;  // zero (1490 us) stays inside
  expect_refused(narrow, "servo 3: its present pulse");
  // Invalid content is refused by post_calibration itself, naming servo and field.
  Cal bad(b);
  bad.s[4].min_pulse_us = 2200;
  char err[firmware::kErrorChars];
  std::uint32_t seq = 0;
  assert_false(b.core.post_calibration(bad.s, &seq, err, sizeof err));
  if (!std::strstr(err, "calibration: servo 5: min_pulse_us")) fail_msg("got '%s'", err);
  // Not while walking.
  assert_true(b.call(CoreCommand::walk("wave", 2.0)).ok);
  b.run(60);
  Cal zero(b);
  zero.s[0].zero_pulse_us += 10;
  const firmware::CoreReply r = post_cal(b, zero);
  assert_false(r.ok);
  assert_string_equal(r.message, "calibration: not allowed in state walking (stop and wait for standing)");
  assert_true(b.core.output().calibration(0).zero_pulse_us == b.rig.cal[0].zero_pulse_us);
}

static void with_the_outputs_off_a_channel_change_applies_and_stand_uses_it(void**) {
  CoreHarness b;
  Cal c(b);
  c.s[1].channel = 12;
  assert_true(post_cal(b, c).ok);
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(5);
  assert_false(b.rig.chip.full_off(12));
  assert_true(b.rig.chip.full_off(3));  // the old channel is not driven
  // The burst now spans 2..12; every channel no servo uses is off.
  for (unsigned ch : {4u, 6u, 10u, 11u}) assert_true(b.rig.chip.full_off(ch));
}


// A bus outage long enough to fault also eats the shutdown's all-off writes: the chip keeps its
// last pulses. Status must say so (outputs_live) until an all-off is read back, and the core
// must keep retrying it every tick once the bus is back.
static void an_all_off_lost_in_a_bus_outage_is_retried_until_the_chip_reads_back_dark(void**) {
  CoreHarness b;
  b.walk_a_while(20);
  b.rig.bus.fail_next(40, hal::Status::nack);  // budget + 1 bursts, the all-offs, then more
  b.run(1);
  int ticks = 1;
  while (b.core.controller().state() != State::fault && ticks < 20) ticks += static_cast<int>(b.run(1));
  assert_true(b.core.controller().state() == State::fault);
  expect_contains(b.core.safety().reason(), "all-off write also failed");
  // The whole reason survives (it used to be cut at 127 characters, mid-word).
  const std::string reason = b.core.safety().reason();
  print_message("reason (%zu chars): %s\n", reason.size(), reason.c_str());
  assert_true(reason.size() > 127);
  assert_true(reason.back() == ')');
  assert_false(b.all_dark());           // the chip drives the last pulses...
  assert_true(b.status().outputs_live);  // ...and status says so
  // reset/off while the bus is still dead change the state, not the chip: still reported live.
  b.call(CoreCommand::simple(CommandKind::off));
  assert_false(b.all_dark());
  assert_true(b.status().outputs_live);
  // The bus comes back (the 40 failures are used up): the next ticks darken and confirm.
  for (int i = 0; i < 60 && b.status().outputs_live; ++i) b.run(1);
  assert_true(b.all_dark());
  assert_false(b.status().outputs_live);
  // Confirmed: nothing more is written.
  b.rig.bus.set_logging(true);
  b.run(10);
  assert_int_equal(b.rig.bus.log().size(), 0);
}

// A failed burst leaves the chip on the previous counts: status reports those, not the counts
// the lost burst carried, within the budget and after a fault whose all-off was lost too.
static void status_counts_are_what_the_chip_last_acknowledged(void**) {
  CoreHarness b;
  b.walk_a_while(20);
  const auto expect_chip_counts = [&b](const char* when) {
    const firmware::CoreStatus s = b.status();
    assert_true(s.outputs_live);
    for (int i = 0; i < 6; ++i) {
      const unsigned ch = b.rig.cal[i].channel;
      if (s.counts[i] != b.rig.chip.off_count(ch)) {
        fail_msg("%s: status counts[%d] = %u, the chip drives %u", when, i, s.counts[i], b.rig.chip.off_count(ch));
      }
    }
  };
  const int budget = firmware::SafetyConfig{}.i2c_retry_budget;
  b.rig.bus.fail_next(budget, hal::Status::nack);
  for (int k = 0; k < budget; ++k) {
    b.run(1);
    expect_chip_counts("within the retry budget");
  }
  b.rig.bus.fail_always(hal::Status::io_error);
  b.run(budget + 2);
  assert_true(b.core.controller().state() == State::fault);
  expect_chip_counts("fault with the bus gone");
}

// Every tick's step of each servo, in counts, while the loop is stalled once for `stall_ns`.
static int largest_step_counts_across_a_stall(std::int64_t stall_ns) {
  CoreHarness b;
  b.walk_a_while(80);
  std::uint16_t before[6];
  for (int i = 0; i < 6; ++i) before[i] = b.rig.chip.off_count(b.rig.cal[i].channel);
  b.extra_compute_ns = stall_ns;  // this tick takes that long (SIGSTOP, a slow transfer)
  b.run(1);
  b.extra_compute_ns = 0;
  int worst = 0;
  for (int k = 0; k < 5; ++k) {
    b.run(1);
    for (int i = 0; i < 6; ++i) {
      const std::uint16_t now = b.rig.chip.off_count(b.rig.cal[i].channel);
      worst = std::max(worst, std::abs(static_cast<int>(now) - static_cast<int>(before[i])));
      before[i] = now;
    }
  }
  return worst;
}

// The slew limit is per nominal tick: a 1 s or 2 s stall must not let the next tick jump.
static void a_loop_stall_moves_no_servo_further_than_one_tick_allows(void**) {
  const int normal = largest_step_counts_across_a_stall(0);
  for (std::int64_t stall_ns : {1'000'000'000LL, 2'000'000'000LL}) {
    const int after = largest_step_counts_across_a_stall(stall_ns);
    if (after > normal + 1) fail_msg("after a %lld ms stall a tick stepped %d counts (normal %d)",
                                     static_cast<long long>(stall_ns / 1'000'000), after, normal);
  }
}

// Stalls with good ticks between them reset the streak; the window still counts them.
static void repeated_stalls_trip_the_overrun_window(void**) {
  CoreHarness b;
  b.walk_a_while(20);
  const firmware::SafetyConfig defaults;
  for (int k = 0; k <= defaults.overrun_window_limit && b.core.controller().state() != State::fault; ++k) {
    b.extra_compute_ns = 150'000'000;
    b.run(1);
    b.extra_compute_ns = 0;
    b.run(10);
  }
  assert_true(b.core.controller().state() == State::fault);
  char want[128];
  std::snprintf(want, sizeof want, "missed %d loop deadlines within %g s (limit %d)", defaults.overrun_window_limit + 1,
                defaults.overrun_window_s, defaults.overrun_window_limit);
  assert_string_equal(b.core.safety().reason(), want);
  assert_true(b.all_dark());
}

// A person must be able to switch the outputs off at any moment: also while SIGTERM parks.
static void off_is_taken_while_parking_after_sigterm(void**) {
  CoreHarness b;
  b.walk_a_while(60);
  b.core.request_terminate();
  b.run(2);
  assert_false(b.core.finished());
  const firmware::CoreReply stand = b.call(CoreCommand::simple(CommandKind::stand));
  assert_false(stand.ok);
  assert_true(b.call(CoreCommand::simple(CommandKind::stop)).ok);  // the park is a stop already
  assert_true(b.call(CoreCommand::simple(CommandKind::off)).ok);
  b.run(3);
  assert_true(b.core.finished());
  assert_true(b.all_dark());
  assert_string_equal(b.core.safety().reason(), "SIGTERM: outputs off by an off command while parking");
}

// Relative jogs resolve against the jog target, not the slewing command: quick repeats add up.
static void quick_relative_jogs_add_up_against_the_target(void**) {
  CoreHarness b;
  assert_true(b.call(CoreCommand::simple(CommandKind::stand)).ok);
  b.run(100);
  const double start = b.core.controller().angle_rad()[2];
  const double step = 0.02;
  for (int k = 0; k < 8; ++k) assert_true(b.call(CoreCommand::jog_by(3, step)).ok);  // one tick apart
  b.run(200);
  assert_near(b.core.controller().angle_rad()[2], start + 8 * step, 1e-9);
  const firmware::CoreReply over = b.call(CoreCommand::jog_by(3, 1.0));
  assert_false(over.ok);
  expect_contains(over.message, "would reach");
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(commands_go_through_the_mailbox_and_get_one_reply_each),
      cmocka_unit_test(status_snapshot_reports_state_gait_phase_and_counts),
      cmocka_unit_test(transient_nacks_within_the_budget_do_not_shut_down),
      cmocka_unit_test(nacks_past_the_retry_budget_take_the_shutdown_path),
      cmocka_unit_test(a_dead_bus_is_recorded_in_the_reason),
      cmocka_unit_test(estop_shuts_down_and_blocks_reset_while_held),
      cmocka_unit_test(an_unreadable_estop_counts_as_pressed_past_its_budget),
      cmocka_unit_test(a_streak_of_missed_deadlines_takes_the_shutdown_path),
      cmocka_unit_test(sigterm_parks_at_a_transition_point_then_shuts_down),
      cmocka_unit_test(sigterm_gives_up_after_its_timeout),
      cmocka_unit_test(sigterm_while_standing_turns_the_outputs_off_at_once),
      cmocka_unit_test(the_shutdown_reason_names_the_signal),
      cmocka_unit_test(the_same_inputs_give_the_same_outputs_bit_for_bit),
      cmocka_unit_test(power_and_led_follow_the_outputs),
      cmocka_unit_test(relax_turns_exactly_that_channel_full_off_and_hold_drives_it_again),
      cmocka_unit_test(a_new_zero_while_jogging_keeps_every_pulse),
      cmocka_unit_test(a_new_calibration_while_standing_ramps_within_the_new_limits),
      cmocka_unit_test(calibrations_that_would_move_a_servo_at_once_are_refused_and_change_nothing),
      cmocka_unit_test(with_the_outputs_off_a_channel_change_applies_and_stand_uses_it),
      cmocka_unit_test(an_all_off_lost_in_a_bus_outage_is_retried_until_the_chip_reads_back_dark),
      cmocka_unit_test(status_counts_are_what_the_chip_last_acknowledged),
      cmocka_unit_test(a_loop_stall_moves_no_servo_further_than_one_tick_allows),
      cmocka_unit_test(repeated_stalls_trip_the_overrun_window),
      cmocka_unit_test(off_is_taken_while_parking_after_sigterm),
      cmocka_unit_test(quick_relative_jogs_add_up_against_the_target),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
