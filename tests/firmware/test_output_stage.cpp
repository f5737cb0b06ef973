// Tests of firmware/output_stage on the PCA9685 register fake: one burst, limits under fuzzing.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "firmware/output_stage.h"
#include "tests/firmware/core_rig.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;

namespace {
const double kZeroRates[6] = {0, 0, 0, 0, 0, 0};
}

static void each_write_is_one_burst_over_the_channel_span(void**) {
  test::CoreRig r;
  firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
  r.bus.set_logging(true);
  r.bus.clear_log();
  const double angles[6] = {0.1, -0.1, 0.05, 0.2, -0.3, 0.0};
  assert_true(out.write(angles, kZeroRates, 0.02) == hal::Status::ok);
  assert_int_equal(r.bus.log().size(), 1);
  assert_int_equal(r.bus.log()[0].reg, hal::pca9685::led_on_l(2));
  assert_int_equal(r.bus.log()[0].data.size(), 4 * 8);  // channels 2..9
  assert_true(r.chip.full_off(4) && r.chip.full_off(6));
  for (int i = 0; i < 6; ++i) {
    assert_false(r.chip.full_off(r.cal[i].channel));
    // Rest, first command: nearest count, so within half a count of the calibration line.
    const double want_us = firmware::angle_to_pulse_us(r.cal[i], angles[i]);
    assert_near(r.chip.pulse_us(r.cal[i].channel), want_us, 0.5 * out.period_us() / 4096 + 1e-9);
  }
}

static void no_emitted_pulse_ever_leaves_calibration_or_joint_limits_under_fuzzing(void**) {
  for (double freq : {50.0, 300.0}) {
    test::CoreRig r(freq);
    firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> wide(-4.0, 4.0);
    std::uniform_int_distribution<int> pick(0, 9);
    const double specials[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(), 1e300, -1e300, 0.5236, -0.5236};
    bool ever_finite[6] = {};
    for (int tick = 0; tick < 3000; ++tick) {
      double a[6], v[6];
      for (int i = 0; i < 6; ++i) {
        const int p = pick(rng);
        a[i] = p < 7 && tick % 3 == 0 ? specials[p] : wide(rng) * (p < 5 ? 0.15 : 1.0);
        v[i] = wide(rng) * 100;
      }
      if (tick % 97 == 0) v[0] = std::numeric_limits<double>::quiet_NaN();
      assert_true(out.write(a, v, 0.02) == hal::Status::ok);
      for (int i = 0; i < 6; ++i) {
        const auto& c = r.cal[i];
        const double us = r.chip.pulse_us(c.channel);
        ever_finite[i] = ever_finite[i] || std::isfinite(a[i]);
        // Off only while the servo never had a usable angle; never a pulse outside limits.
        assert_true(r.chip.full_off(c.channel) == !ever_finite[i]);
        if (!ever_finite[i]) continue;
        assert_true(us >= c.min_pulse_us - 1e-9 && us <= c.max_pulse_us + 1e-9);
        const double ang = r.angle_on_chip(i);
        assert_true(ang >= c.min_angle_rad - 1e-9 && ang <= c.max_angle_rad + 1e-9);
        assert_true(r.chip.off_count(c.channel) >= out.min_counts(i) && r.chip.off_count(c.channel) <= out.max_counts(i));
      }
    }
  }
}

static void a_nan_before_any_command_keeps_the_channel_off(void**) {
  test::CoreRig r;
  firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
  double a[6] = {NAN, 0.1, 0.1, 0.1, 0.1, 0.1};
  assert_true(out.write(a, kZeroRates, 0.02) == hal::Status::ok);
  assert_true(r.chip.full_off(r.cal[0].channel));
  assert_false(r.chip.full_off(r.cal[1].channel));
  a[0] = 0.2;
  out.write(a, kZeroRates, 0.02);
  const std::uint16_t held = r.chip.off_count(r.cal[0].channel);
  a[0] = NAN;
  out.write(a, kZeroRates, 0.02);
  assert_int_equal(r.chip.off_count(r.cal[0].channel), held);  // holds, does not jump to a limit
}

static void the_count_window_is_the_intersection_rounded_inward(void**) {
  test::CoreRig r;
  firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
  const double upc = out.period_us() / 4096;
  // Servo 3: pulse limits zero-200 .. zero+150 are inside its joint-limit pulses.
  const auto& c = r.cal[2];
  assert_int_equal(out.min_counts(2), static_cast<int>(std::ceil(c.min_pulse_us / upc)));
  assert_int_equal(out.max_counts(2), static_cast<int>(std::floor(c.max_pulse_us / upc)));
  // Servo 2 (direction -1): joint limits give zero -+ 0.5236 * us_per_rad, inside 900..2100.
  const auto& d = r.cal[1];
  const double lo_us = d.zero_pulse_us - 0.5236 * d.us_per_rad;
  assert_int_equal(out.min_counts(1), static_cast<int>(std::ceil(lo_us / upc)));
}

static void all_off_forgets_setpoints_and_the_chip_goes_dark(void**) {
  test::CoreRig r;
  firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
  const double a[6] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  out.write(a, kZeroRates, 0.02);
  assert_true(out.shaper(0).known());
  assert_true(out.all_off() == hal::Status::ok);
  for (unsigned ch = 0; ch < 16; ++ch) assert_true(r.chip.full_off(ch));
  assert_false(out.shaper(0).known());
}

static void a_failed_burst_is_reported_and_the_next_one_is_unshaped(void**) {
  test::CoreRig r;
  firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
  const double a[6] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  out.write(a, kZeroRates, 0.02);
  r.bus.fail_next(1, hal::Status::nack);
  assert_true(out.write(a, kZeroRates, 0.02) == hal::Status::nack);
  assert_false(out.shaper(3).known());  // half-applied burst: setpoints unknown
  // A small move that shaping would hold back is sent as is after the failure.
  const double b[6] = {0.101, 0.101, 0.101, 0.101, 0.101, 0.101};
  assert_true(out.write(b, kZeroRates, 0.02) == hal::Status::ok);
  const double want_us = firmware::angle_to_pulse_us(r.cal[0], 0.101);
  assert_near(r.chip.pulse_us(r.cal[0].channel), want_us, 0.5 * out.period_us() / 4096 + 1e-9);
}

// A window narrower than one count is refused whether the outputs are on or off, saying why
// (not with the reversed "[1503.9, 1499.0] us" of the empty window it would otherwise report).
static void a_calibration_without_a_whole_count_is_not_accepted(void**) {
  test::CoreRig r;
  firmware::OutputStage out(r.driver, r.cal, firmware::DeadbandConfig{});
  firmware::ServoCalibration next[6];
  std::copy(r.cal, r.cal + 6, next);
  next[0].zero_pulse_us = 1500;
  next[0].min_pulse_us = 1500;
  next[0].max_pulse_us = 1501;
  std::string why;
  assert_true(firmware::validate_calibrations(next, &why));  // no period: cannot tell
  char err[400] = {};
  assert_false(out.accepts(next, false, nullptr, err, sizeof err));
  assert_true(std::strstr(err, "servo 1: no whole PCA9685 count lies in its pulse window [1500.00, 1501.00] us"));
  const double a[6] = {0, 0, 0, 0, 0, 0};
  out.write(a, kZeroRates, 0.02);
  err[0] = '\0';
  assert_false(out.accepts(next, true, nullptr, err, sizeof err));
  assert_true(std::strstr(err, "no whole PCA9685 count"));
}

static void bad_calibration_sets_are_refused_with_the_servo_named(void**) {
  firmware::ServoCalibration cal[6];
  test::make_calibrations(cal);
  std::string why;
  assert_true(firmware::validate_calibrations(cal, &why));
  cal[4].channel = 3;
  assert_false(firmware::validate_calibrations(cal, &why));
  assert_string_equal(why.c_str(), "servo 5: channel 3 is already used by servo 2");
  test::make_calibrations(cal);
  cal[1].servo = 4;
  assert_false(firmware::validate_calibrations(cal, &why));
  assert_string_equal(why.c_str(), "calibration slot 2 holds servo 4");
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(each_write_is_one_burst_over_the_channel_span),
      cmocka_unit_test(no_emitted_pulse_ever_leaves_calibration_or_joint_limits_under_fuzzing),
      cmocka_unit_test(a_nan_before_any_command_keeps_the_channel_off),
      cmocka_unit_test(the_count_window_is_the_intersection_rounded_inward),
      cmocka_unit_test(all_off_forgets_setpoints_and_the_chip_goes_dark),
      cmocka_unit_test(a_failed_burst_is_reported_and_the_next_one_is_unshaped),
      cmocka_unit_test(bad_calibration_sets_are_refused_with_the_servo_named),
      cmocka_unit_test(a_calibration_without_a_whole_count_is_not_accepted),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
