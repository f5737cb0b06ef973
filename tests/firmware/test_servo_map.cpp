// Servo output mapping: round trips, clamping order, count limits under fuzzing, bad calibration.
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "firmware/servo_map.h"
#include "tests/support/test_helpers.h"

using namespace crawl6::firmware;

namespace {

constexpr double kPeriod50HzUs = 1e6 / (25e6 / (4096.0 * 122));  // prescale 121

ServoCalibration cal(int servo = 2) {
  ServoCalibration c;
  c.servo = servo;
  c.channel = static_cast<unsigned>(servo - 1);
  c.direction = -1;
  c.zero_pulse_us = 1480;
  c.us_per_rad = 600;
  c.min_pulse_us = 900;
  c.max_pulse_us = 2100;
  c.min_angle_rad = -0.5236;
  c.max_angle_rad = 0.5236;
  return c;
}

void angle_pulse_round_trip_is_exact_inside_limits(void**) {
  for (int dir : {1, -1}) {
    ServoCalibration c = cal();
    c.direction = dir;
    for (double a = -0.5; a <= 0.5; a += 0.01) {
      const double p = angle_to_pulse_us(c, a);
      assert_near(pulse_us_to_angle_rad(c, p), a, 1e-12);
    }
  }
  assert_true(angle_to_pulse_us(cal(), 0.1) < 1480);  // direction -1: pulse falls
}

void joint_limits_apply_before_pulse_limits(void**) {
  ServoCalibration c = cal();
  assert_near(angle_to_pulse_us(c, 2.0), (1480 - 600 * 0.5236), 1e-9);
  c.us_per_rad = 1500;  // now the pulse limit is tighter than the joint limit
  assert_true(angle_to_pulse_us(c, 0.5) == 900);
  assert_true(angle_to_pulse_us(c, -0.5) == 2100);
  assert_true(angle_to_pulse_us(c, std::numeric_limits<double>::quiet_NaN()) == 1480);
}

void counts_round_to_nearest_within_half_a_count(void**) {
  const ServoCalibration c = cal();
  const double per_count = kPeriod50HzUs / 4096;
  for (double p = 950; p < 2050; p += 0.37) {
    const std::uint16_t n = pulse_us_to_counts(c, p, kPeriod50HzUs);
    assert_near(counts_to_pulse_us(n, kPeriod50HzUs), p, per_count / 2 + 1e-9);
  }
}

void fuzzed_inputs_never_emit_a_pulse_outside_calibration(void**) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> wide(-1e4, 1e4);
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(), INFINITY, -INFINITY, 0.0, -0.0};
  for (int i = 0; i < 20000; ++i) {
    ServoCalibration c = cal(1 + i % 6);
    c.min_pulse_us = 500 + (i % 7) * 50.3;
    c.max_pulse_us = 2500 - (i % 5) * 61.7;
    c.zero_pulse_us = 0.5 * (c.min_pulse_us + c.max_pulse_us);
    const double period_us = (i % 3 == 0) ? kPeriod50HzUs : (i % 3 == 1 ? 1e6 / 200.0 : 1e6 / 333.0);
    const double angle = (i % 50 == 0) ? specials[(i / 50) % 5] : wide(rng) * 1e-3;
    const double pulse = (i % 40 == 0) ? specials[(i / 40) % 5] : angle_to_pulse_us(c, angle);
    const std::uint16_t n = pulse_us_to_counts(c, pulse, period_us);
    const double out = counts_to_pulse_us(n, period_us);
    assert_true(out >= c.min_pulse_us - 1e-6);
    assert_true(out <= c.max_pulse_us + 1e-6);
    assert_true(n >= 1 && n <= 4095);
  }
}

void bad_calibration_is_rejected_naming_servo_and_field(void**) {
  struct Case {
    void (*mutate)(ServoCalibration&);
    const char* field;
  } cases[] = {
      {[](ServoCalibration& c) { c.channel = 16; }, "channel"},
      {[](ServoCalibration& c) { c.direction = 0; }, "direction"},
      {[](ServoCalibration& c) { c.min_pulse_us = 100; }, "min_pulse_us"},
      {[](ServoCalibration& c) { c.max_pulse_us = 3000; }, "max_pulse_us"},
      {[](ServoCalibration& c) { c.min_pulse_us = 2200; }, "min_pulse_us"},
      {[](ServoCalibration& c) { c.zero_pulse_us = 2200; }, "zero_pulse_us"},
      {[](ServoCalibration& c) { c.us_per_rad = std::numeric_limits<double>::quiet_NaN(); }, "us_per_rad"},
      {[](ServoCalibration& c) { c.min_angle_rad = 1.0; }, "joint limits"},
  };
  std::string why;
  assert_true(validate(cal(4), &why));
  for (const auto& k : cases) {
    ServoCalibration c = cal(4);
    k.mutate(c);
    why.clear();
    assert_false(validate(c, &why));
    assert_true(why.rfind("servo 4: ", 0) == 0);
    assert_true(why.find(k.field) != std::string::npos);
  }
  ServoCalibration c = cal(4);
  c.servo = 9;
  assert_false(validate(c, &why));
  assert_true(why.find("servo index") != std::string::npos);
}

// At 50 Hz one count is 4.88 us: 1500..1501 us (or +-0.0005 rad = +-0.32 us) holds none, and
// the output clamp would then emit a count outside the window (1498.16 us).
void a_window_narrower_than_one_count_is_refused_saying_why(void**) {
  char err[400] = {};
  ServoCalibration c = cal(1);
  assert_true(check_count_window(c, kPeriod50HzUs, err, sizeof err));
  c.min_pulse_us = 1480;
  c.max_pulse_us = 1481;
  assert_false(check_count_window(c, kPeriod50HzUs, err, sizeof err));
  assert_true(std::string(err).rfind("servo 1: no whole PCA9685 count lies in its pulse window [1480.00, 1481.00] us", 0) == 0);
  assert_true(std::string(err).find("one count is 4.88 us at 50.03 Hz") != std::string::npos);
  c = cal(1);
  c.min_angle_rad = -0.0005;
  c.max_angle_rad = 0.0005;
  assert_false(check_count_window(c, kPeriod50HzUs, err, sizeof err));
  assert_true(std::string(err).find("[1479.70, 1480.30] us") != std::string::npos);
  // One count (1498.16 us) fits in 1497..1499 us: still refused, the servo could not move.
  c = cal(1);
  c.min_pulse_us = 1497;
  c.max_pulse_us = 1499;
  c.zero_pulse_us = 1498;
  assert_false(check_count_window(c, kPeriod50HzUs, err, sizeof err));
  assert_true(std::string(err).find("only one whole PCA9685 count") != std::string::npos);
}

// The effective joint limits are the angles of the count window's ends: a pulse window
// tighter than the joint limits narrows them, and the count window they give is the same.
void effective_limits_are_the_angles_of_the_count_window(void**) {
  for (int dir : {1, -1}) {
    ServoCalibration c = cal(3);
    c.direction = dir;
    c.min_pulse_us = 1300;  // 1480 -180 .. +120 us: tighter than +-0.5236 rad * 600 us/rad
    c.max_pulse_us = 1600;
    const ServoCalibration e = effective_calibration(c, kPeriod50HzUs);
    long lo = 0, hi = 0, elo = 0, ehi = 0;
    count_window(c, kPeriod50HzUs, &lo, &hi);
    count_window(e, kPeriod50HzUs, &elo, &ehi);
    assert_int_equal(lo, elo);
    assert_int_equal(hi, ehi);
    assert_true(e.min_angle_rad >= c.min_angle_rad && e.max_angle_rad <= c.max_angle_rad);
    const double per_count = kPeriod50HzUs / 4096;
    const double ends[2] = {angle_to_pulse_us(c, e.min_angle_rad), angle_to_pulse_us(c, e.max_angle_rad)};
    for (double p : ends) {
      assert_true(p >= 1300 && p <= 1600);
      assert_near(p / per_count, std::round(p / per_count), 1e-9);  // whole counts
    }
    assert_near(std::fabs(e.max_angle_rad - e.min_angle_rad) * 600, (hi - lo) * per_count, 1e-9);
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(angle_pulse_round_trip_is_exact_inside_limits),
      cmocka_unit_test(joint_limits_apply_before_pulse_limits),
      cmocka_unit_test(counts_round_to_nearest_within_half_a_count),
      cmocka_unit_test(fuzzed_inputs_never_emit_a_pulse_outside_calibration),
      cmocka_unit_test(bad_calibration_is_rejected_naming_servo_and_field),
      cmocka_unit_test(a_window_narrower_than_one_count_is_refused_saying_why),
      cmocka_unit_test(effective_limits_are_the_angles_of_the_count_window),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
