// Tests of firmware/calibration_limits: calibrations checked against the tables' joint limits
// and poses, naming servo, gait, pose and angle; the effective range is what the chip drives.
#include <cstring>
#include <string>

#include "firmware/calibration_limits.h"
#include "firmware/calibration_store.h"
#include "tables/builtin_tables.h"
#include "tests/firmware/core_fixture.h"
#include "tests/firmware/core_rig.h"
#include "tests/support/cmocka_cpp.h"  // last: its fail() macro clashes with member names

using namespace crawl6;

namespace {

constexpr double kPeriod50HzUs = 1e6 / (25e6 / (4096.0 * 122));  // prescale 121

void expect_refused(const tables::TableSet& set, const firmware::ServoCalibration* cal, const char* part) {
  std::string why;
  assert_false(firmware::check_calibration_limits(set, cal, kPeriod50HzUs, &why));
  if (std::strstr(why.c_str(), part) == nullptr) fail_msg("got '%s', want '%s'", why.c_str(), part);
}

// The rig's calibrations with servo 6's pulse window widened: its tight one cannot reach the
// wave's 0.3 rad (checked below).
void wave_calibrations(firmware::ServoCalibration* cal) {
  test::make_calibrations(cal);
  cal[5].min_pulse_us = 900;
  cal[5].max_pulse_us = 2100;
}

}  // namespace

static void the_shipped_calibration_fits_the_builtin_tables(void**) {
  const firmware::CalibrationSet c = firmware::default_calibration();
  std::string why;
  if (!firmware::check_calibration_limits(tables::builtin_table_set(), c.servos.data(), kPeriod50HzUs, &why))
    fail_msg("%s", why.c_str());
}

// Servo 5 of crawl_backward reaches 0.258133 rad, 0.0004 rad beyond the last whole count
// (0.257736 rad) but nearer to it than to the next: the chip drives that count, so it fits.
static void a_pose_within_half_a_count_of_the_range_is_driven(void**) {
  test::WaveFixture f;
  firmware::ServoCalibration cal[6];
  wave_calibrations(cal);
  const double per_count_us = kPeriod50HzUs / 4096;
  // Servo 1 (1450 us + 600 us/rad) peaks at 0.1 rad in keyframe 6: 1510 us = count 309.43.
  cal[0].max_pulse_us = 1510 + 0.3 * per_count_us;  // last count 309, nearest to 1510 us
  std::string why;
  assert_true(firmware::check_calibration_limits(f.set, cal, kPeriod50HzUs, &why));
  assert_true(firmware::effective_calibration(cal[0], kPeriod50HzUs).max_angle_rad < 0.1);
  cal[0].max_pulse_us = 309 * per_count_us - 0.1;  // last count 308: keyframe 5 (1505.9 us) rounds to 309
  expect_refused(f.set, cal, "servo 1: gait 'wave' keyframe 5 needs 0.0931852 rad");
}

static void joint_limits_beyond_the_description_are_refused(void**) {
  firmware::CalibrationSet c = firmware::default_calibration();
  c.servos[0].min_angle_rad = -1.5;
  c.servos[0].max_angle_rad = 1.5;
  expect_refused(tables::builtin_table_set(), c.servos.data(),
                 "servo 1: joint limits min_angle_rad..max_angle_rad [-1.5, 1.5] rad ([-85.94, 85.94] deg) reach beyond the robot description's "
                 "[-0.523599, 0.523599] rad ([-30.00, 30.00] deg) (robot 9b95b06188daa610)");
  c = firmware::default_calibration();
  c.servos[4].min_angle_rad = -0.8;
  expect_refused(tables::builtin_table_set(), c.servos.data(), "servo 5: joint limits min_angle_rad..max_angle_rad [-0.8, 0.261799] rad");
}

static void a_range_without_the_stand_pose_is_refused(void**) {
  firmware::CalibrationSet c = firmware::default_calibration();
  c.servos[4].max_angle_rad = -0.5;
  expect_refused(tables::builtin_table_set(), c.servos.data(),
                 "servo 5: the stand pose needs -0.261799 rad (-15.00 deg), outside what its calibration drives: "
                 "[-0.78477, -0.501147] rad ([-44.96, -28.71] deg), min_angle_rad..max_angle_rad [-0.785398, -0.5] rad "
                 "within min_pulse_us..max_pulse_us [900, 2100] us in whole counts of 4.88 us; fix the calibration "
                 "or the tables");
}

static void a_range_without_a_keyframe_or_sequence_pose_names_the_gait(void**) {
  test::WaveFixture f;
  firmware::ServoCalibration cal[6];
  wave_calibrations(cal);
  std::string why;
  assert_true(firmware::check_calibration_limits(f.set, cal, kPeriod50HzUs, &why));
  // Servo 1 follows -0.1 + 0.2 sin(2 pi k / 24): keyframe 16 is the first below -0.25.
  cal[0].min_angle_rad = -0.25;
  expect_refused(f.set, cal, "servo 1: gait 'wave' keyframe 16 needs -0.273205 rad (-15.65 deg), outside what its calibration drives: [-0.245067, ");
  wave_calibrations(cal);
  f.entry_poses[1].angle_rad[1] = 0.45;
  cal[1].max_angle_rad = 0.4;
  expect_refused(f.set, cal, "servo 2: gait 'wave' entry pose 1 needs 0.45 rad");
  wave_calibrations(cal);
  f.exit0_poses[1].angle_rad[3] = -0.45;
  cal[3].min_angle_rad = -0.4;
  expect_refused(f.set, cal, "servo 4: gait 'wave' exit[0] pose 1 needs -0.45 rad");
}

// The joint limits allow 0.5236 rad, but the pulse window ends at 1480 us = 0.05 rad (whole
// counts: 0.0477 rad): keyframe 4 at 0.0732 rad would run pinned there.
static void the_pulse_window_narrows_the_calibrated_range(void**) {
  test::WaveFixture f;
  firmware::ServoCalibration cal[6];
  wave_calibrations(cal);
  cal[0].max_pulse_us = 1480;
  expect_refused(f.set, cal, "servo 1: gait 'wave' keyframe 4 needs 0.0732051 rad (4.19 deg), outside what its calibration drives: [-0.5216, 0.0477333] rad");
  // The rig's own tight window on servo 6 (direction -1) ends at 0.296 rad; the wave needs 0.3.
  test::make_calibrations(cal);
  expect_refused(f.set, cal, "servo 6: gait 'wave' keyframe");
}

static void a_window_without_two_counts_is_refused_first(void**) {
  firmware::CalibrationSet c = firmware::default_calibration();
  c.servos[2].min_pulse_us = 1500;
  c.servos[2].max_pulse_us = 1501;
  expect_refused(tables::builtin_table_set(), c.servos.data(),
                 "servo 3: no whole PCA9685 count lies in its pulse window [1500.00, 1501.00] us");
}

static void effective_calibrations_narrow_only_the_joint_limits(void**) {
  firmware::ServoCalibration cal[6], eff[6];
  test::make_calibrations(cal);
  firmware::effective_calibrations(cal, kPeriod50HzUs, eff);
  for (int i = 0; i < 6; ++i) {
    const firmware::ServoCalibration e = firmware::effective_calibration(cal[i], kPeriod50HzUs);
    assert_true(eff[i].min_angle_rad == e.min_angle_rad && eff[i].max_angle_rad == e.max_angle_rad);
    assert_true(eff[i].zero_pulse_us == cal[i].zero_pulse_us && eff[i].channel == cal[i].channel);
    assert_true(eff[i].min_pulse_us == cal[i].min_pulse_us && eff[i].max_pulse_us == cal[i].max_pulse_us);
  }
  // Servo 3's pulse window (1290..1640 us at 630 us/rad) is tighter than its joint limits.
  assert_true(eff[2].min_angle_rad > -0.3175 && eff[2].min_angle_rad < -0.31);
  assert_true(eff[2].max_angle_rad < 0.2381 && eff[2].max_angle_rad > 0.23);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_shipped_calibration_fits_the_builtin_tables),
      cmocka_unit_test(a_pose_within_half_a_count_of_the_range_is_driven),
      cmocka_unit_test(joint_limits_beyond_the_description_are_refused),
      cmocka_unit_test(a_range_without_the_stand_pose_is_refused),
      cmocka_unit_test(a_range_without_a_keyframe_or_sequence_pose_names_the_gait),
      cmocka_unit_test(the_pulse_window_narrows_the_calibrated_range),
      cmocka_unit_test(a_window_without_two_counts_is_refused_first),
      cmocka_unit_test(effective_calibrations_narrow_only_the_joint_limits),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
