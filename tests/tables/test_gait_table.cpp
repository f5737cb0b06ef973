// Tests of tables/gait_table validation: every broken field is named, good fixtures pass.
#include <cstring>
#include <string>

#include "tables/gait_table.h"
#include "tests/firmware/core_fixture.h"
#include "tests/support/cmocka_cpp.h"  // last: its fail() macro clashes with member names

using namespace crawl6;

namespace {
void expect_refused(const tables::TableSet& set, const char* part) {
  std::string why;
  assert_false(tables::validate(set, &why));
  if (std::strstr(why.c_str(), part) == nullptr) fail_msg("got '%s', want '%s'", why.c_str(), part);
}
}  // namespace

static void the_fixture_is_valid_and_gaits_are_found_by_name(void**) {
  test::WaveFixture f;
  std::string why;
  assert_true(tables::validate(f.set, &why));
  assert_int_equal(tables::find_gait(f.set, "wave_slow"), 1);
  assert_int_equal(tables::find_gait(f.set, "wav"), -1);
  assert_int_equal(tables::find_gait(f.set, nullptr), -1);
}

static void period_ranges_must_be_ordered(void**) {
  test::WaveFixture f;
  f.wave.min_period_s = 3.0;
  expect_refused(f.set, "gait 'wave': min_period_s (3) must be <= default_period_s (2)");
  f.wave.min_period_s = 1.0;
  f.wave.max_period_s = 1.5;
  expect_refused(f.set, "gait 'wave': default_period_s (2) must be <= max_period_s (1.5)");
  f.wave.max_period_s = 20;
  f.wave.min_period_s = 0;
  expect_refused(f.set, "min_period_s (0) must be > 0");
}

static void transition_points_must_ascend_within_the_keyframes(void**) {
  test::WaveFixture f;
  f.wave.transition_keyframe[2] = 6;
  expect_refused(f.set, "gait 'wave': transition_keyframe[2] (6) must be ascending and < keyframe_count (24)");
  f.wave.transition_keyframe[2] = 12;
  f.wave.transition_keyframe[3] = 24;
  expect_refused(f.set, "transition_keyframe[3] (24)");
}

static void hashes_must_be_sixteen_hex_digits_and_agree(void**) {
  test::WaveFixture f;
  f.wave.robot_hash = "0123456789ABCDEF";
  expect_refused(f.set, "gait 'wave': robot_hash must be 16 lowercase hex digits");
  f.wave.robot_hash = "0123456789abcdee";
  expect_refused(f.set, "gait 'wave': robot_hash 0123456789abcdee differs from the table set's 0123456789abcdef");
  f.wave.robot_hash = "0123456789abcdef";
  f.wave_slow.search_hash = "123";
  expect_refused(f.set, "gait 'wave_slow': search_hash must be 16");
}

static void sequences_must_join_the_poses_they_connect(void**) {
  test::WaveFixture f;
  f.entry_poses[2].angle_rad[3] += 1e-6;
  expect_refused(f.set, "gait 'wave' entry: last pose does not match");
  f.entry_poses[2].angle_rad[3] -= 1e-6;
  f.exit2_poses[0].angle_rad[0] += 0.1;
  expect_refused(f.set, "gait 'wave' exit[2]: first pose does not match");
  f.exit2_poses[0].angle_rad[0] -= 0.1;
  f.exit0.segment_s = 0;
  expect_refused(f.set, "gait 'wave' exit[0]: segment_s (0) must be > 0");
  f.exit0.segment_s = 0.5;
  // Found by fuzzing: a finite segment_s whose duration overflows made the Controller sample
  // at inf * 0 = NaN (a NaN -> size_t conversion in sample_sequence).
  f.entry.segment_s = 1e308;
  expect_refused(f.set, "gait 'wave' entry: duration (segment_s x 2) overflows");
  f.entry.segment_s = 0.5;
  f.wave_slow.exit[0] = nullptr;
  expect_refused(f.set, "gait 'wave_slow': needs an exit sequence from at least one transition point");
}

static void the_entry_ends_on_the_transition_point_it_names(void**) {
  test::WaveFixture f;
  // exit 2 played backwards: stand -> keyframe 12 (transition point 2).
  const tables::PoseSequence to_tp2{"wave_entry2", f.exit2_poses, 2, 0.5, true};
  f.wave.entry = &to_tp2;
  expect_refused(f.set, "gait 'wave' entry: last pose (reversed: stored pose 0) does not match the pose it ends at");
  f.wave.entry_transition = 2;
  std::string why;
  if (!tables::validate(f.set, &why)) fail_msg("%s", why.c_str());
  f.wave.entry_transition = 4;
  expect_refused(f.set, "gait 'wave': entry_transition (4) must be < 4");
}

static void switches_join_two_different_gaits_transition_poses(void**) {
  test::WaveFixture f;  // wave and wave_slow share their keyframes
  tables::Pose poses[3] = {f.keyframes[0], f.keyframes[6], f.keyframes[12]};
  const tables::PoseSequence seq{"wave_tp0_to_wave_slow_tp2", poses, 3, 0.5};
  tables::GaitSwitch sw[2] = {{0, 1, 1, 1, nullptr}, {0, 0, 1, 2, &seq}};
  f.set.switches = sw;
  f.set.switch_count = 2;
  std::string why;
  if (!tables::validate(f.set, &why)) fail_msg("%s", why.c_str());
  assert_ptr_equal(tables::find_switch(f.set, 0, 0, 1), &sw[1]);
  assert_null(tables::find_switch(f.set, 1, 0, 0));
  sw[1].from_tp = 1;
  expect_refused(f.set, "switch 1 (wave TP1 -> wave_slow TP2): duplicates switch 0");
  sw[1].from_gait = 1;
  expect_refused(f.set, "switch 1: gaits 1 -> 1 must be two different gaits of the 2");
  sw[1].from_gait = 0;
  sw[1].from_tp = 2;
  expect_refused(f.set, "switch 1 (wave TP2 -> wave_slow TP2): first pose does not match the pose it starts from");
  sw[1].from_tp = 0;
  poses[2].angle_rad[1] += 1e-8;
  expect_refused(f.set, "switch 1 (wave TP0 -> wave_slow TP2): last pose does not match the pose it ends at");
  poses[2].angle_rad[1] -= 1e-8;
  sw[1].to_tp = 4;
  expect_refused(f.set, "switch 1 (wave TP0 -> wave_slow TP4): transition points must be < 4");
  sw[1].to_tp = 2;
  sw[0].to_tp = 2;
  expect_refused(f.set, "switch 0 (wave TP1 -> wave_slow TP2): has no sequence but the two transition poses differ");
  sw[0].to_tp = 1;
  f.set.switches = nullptr;
  expect_refused(f.set, "table set: switches is null");
}

static void non_finite_angles_and_duplicate_names_are_refused(void**) {
  test::WaveFixture f;
  f.keyframes[5].angle_rad[2] = NAN;
  expect_refused(f.set, "gait 'wave': keyframe 5 has a non-finite angle");
  // Found by fuzzing: finite but huge keyframes interpolated to inf.
  f.keyframes[5].angle_rad[2] = 1e308;
  expect_refused(f.set, "gait 'wave': keyframe 5 has a non-finite angle or one beyond +-2 pi rad");
  f.keyframes[5].angle_rad[2] = test::wave_angle_rad(2, 5.0 / 24);
  f.wave_slow.name = "wave";
  expect_refused(f.set, "table set: gait name 'wave' appears twice");
}

static void every_pose_must_lie_inside_the_robot_joint_limits(void**) {
  test::WaveFixture f;
  f.set.limits.max_angle_rad[2] = -0.6;
  expect_refused(f.set, "table set: servo 3 joint limits [-0.5236, -0.6] rad must be finite and ordered");
  f.set.limits.max_angle_rad[2] = 0.5236;
  f.set.limits.min_angle_rad[4] = 0.1;  // the stand pose of servo 5 is 0.06
  expect_refused(f.set, "table set: stand pose: servo 5 angle 0.06 rad is outside the robot's joint limits [0.1, 0.5236]");
  f.set.limits.min_angle_rad[4] = -0.5236;
  f.keyframes[7].angle_rad[0] = 0.6;
  expect_refused(f.set, "gait 'wave': keyframe 7: servo 1 angle 0.6 rad is outside the robot's joint limits");
  f.keyframes[7].angle_rad[0] = 0.0;
  f.exit0_poses[1].angle_rad[5] = -0.7;
  expect_refused(f.set, "gait 'wave' exit[0]: pose 1: servo 6 angle -0.7 rad is outside");
}

// An exit may be the entry's poses played backwards (reversed): it must then start where the entry
// ends and end where it starts; the same poses played forward do not join.
static void a_reversed_sequence_must_join_in_playing_order(void**) {
  test::WaveFixture f;
  const tables::PoseSequence exit0{"wave_exit0", f.entry_poses, 3, 0.5, true};
  f.wave.exit[0] = &exit0;
  std::string why;
  if (!tables::validate(f.set, &why)) fail_msg("refused: %s", why.c_str());
  tables::PoseSequence forward = exit0;
  forward.reversed = false;
  f.wave.exit[0] = &forward;
  expect_refused(f.set, "gait 'wave' exit[0]: first pose does not match the pose it starts from");
  // A reversed exit from transition point 2 would start on the entry's last pose, keyframe 0.
  const tables::PoseSequence exit2{"wave_exit2", f.entry_poses, 3, 0.5, true};
  f.wave.exit[0] = &exit0;
  f.wave.exit[2] = &exit2;
  expect_refused(f.set, "gait 'wave' exit[2]: first pose (reversed: stored pose 2) does not match the pose it starts from");
  f.wave.exit[2] = nullptr;
  tables::Pose poses[3] = {f.entry_poses[0], f.entry_poses[1], f.entry_poses[2]};
  poses[0].angle_rad[1] += 1e-6;  // played last: must be the stand pose
  const tables::PoseSequence off{"wave_exit0", poses, 3, 0.5, true};
  f.wave.exit[0] = &off;
  expect_refused(f.set, "gait 'wave' exit[0]: last pose (reversed: stored pose 0) does not match the pose it ends at");
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_fixture_is_valid_and_gaits_are_found_by_name),
      cmocka_unit_test(a_reversed_sequence_must_join_in_playing_order),
      cmocka_unit_test(period_ranges_must_be_ordered),
      cmocka_unit_test(transition_points_must_ascend_within_the_keyframes),
      cmocka_unit_test(hashes_must_be_sixteen_hex_digits_and_agree),
      cmocka_unit_test(sequences_must_join_the_poses_they_connect),
      cmocka_unit_test(the_entry_ends_on_the_transition_point_it_names),
      cmocka_unit_test(switches_join_two_different_gaits_transition_poses),
      cmocka_unit_test(non_finite_angles_and_duplicate_names_are_refused),
      cmocka_unit_test(every_pose_must_lie_inside_the_robot_joint_limits),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
