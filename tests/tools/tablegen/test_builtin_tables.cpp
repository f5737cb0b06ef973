// The compiled-in gait tables pass the daemon's start-up validation and every gait can start from
// and return to the stand pose. Runs on armhf too, against the tables crawl6d links. (That they
// belong to the reference description is test_daemon's builtin_tables_are_for_the_reference_robot.)
#include <cstring>
#include <string>

#include "tables/builtin_tables.h"
#include "tests/support/cmocka_cpp.h"

namespace {

void builtin_tables_pass_the_daemon_validation(void**) {
  const crawl6::tables::TableSet& set = crawl6::tables::builtin_table_set();
  std::string why;
  const bool ok = crawl6::tables::validate(set, &why);
  if (!ok) print_error("%s\n", why.c_str());
  assert_true(ok);
  assert_true(set.gait_count >= 4);
  assert_true(crawl6::tables::find_gait(set, "crawl_forward") >= 0);
}

void every_gait_starts_from_the_stand_pose_and_can_stop(void**) {
  const crawl6::tables::TableSet& set = crawl6::tables::builtin_table_set();
  for (std::size_t g = 0; g < set.gait_count; ++g) {
    const crawl6::tables::GaitTable& t = *set.gaits[g];
    assert_non_null(t.entry);
    for (int j = 0; j < 6; ++j) assert_true(sequence_pose(*t.entry, 0).angle_rad[j] == set.stand.angle_rad[j]);
    assert_non_null(t.exit[t.entry_transition]);  // the exit from the entry's transition point always exists
    const crawl6::tables::PoseSequence& ex = *t.exit[t.entry_transition];
    for (int j = 0; j < 6; ++j) assert_true(sequence_pose(ex, ex.pose_count - 1).angle_rad[j] == set.stand.angle_rad[j]);
  }
}

// Direct switches were planned between the gaits; each starts and ends exactly (bit for bit) on
// the two transition keyframes it joins, or has no sequence where those are the same pose.
void every_switch_joins_its_two_transition_keyframes_exactly(void**) {
  const crawl6::tables::TableSet& set = crawl6::tables::builtin_table_set();
  assert_true(set.switch_count > 0);
  for (std::size_t i = 0; i < set.switch_count; ++i) {
    const crawl6::tables::GaitSwitch& w = set.switches[i];
    const crawl6::tables::GaitTable& a = *set.gaits[w.from_gait];
    const crawl6::tables::GaitTable& b = *set.gaits[w.to_gait];
    const crawl6::tables::Pose& from = a.keyframes[a.transition_keyframe[w.from_tp]];
    const crawl6::tables::Pose& to = b.keyframes[b.transition_keyframe[w.to_tp]];
    for (int j = 0; j < 6; ++j) {
      if (w.sequence == nullptr) {
        assert_true(from.angle_rad[j] == to.angle_rad[j]);
        continue;
      }
      assert_true(sequence_pose(*w.sequence, 0).angle_rad[j] == from.angle_rad[j]);
      assert_true(sequence_pose(*w.sequence, w.sequence->pose_count - 1).angle_rad[j] == to.angle_rad[j]);
    }
  }
  print_message("%zu direct switches between %zu gaits\n", set.switch_count, set.gait_count);
}

// Exit routes were planned to every transition point (on the grid or off it) of the straight
// gaits and the spins, so a stop there never walks on to a later one; an arc may lack some (its
// best layouts are partly out of the routes' reach) at most two, never the one its entry ends on,
// so a stop walks on by at most two steps; both spin directions are compiled in.
void every_gait_has_an_exit_at_every_transition_point_and_both_spins_exist(void**) {
  const crawl6::tables::TableSet& set = crawl6::tables::builtin_table_set();
  for (std::size_t g = 0; g < set.gait_count; ++g) {
    const crawl6::tables::GaitTable& t = *set.gaits[g];
    const bool arc = std::strncmp(t.name, "arc_", 4) == 0;
    int missing = 0;
    for (int k = 0; k < 4; ++k) {
      if (t.exit[k] != nullptr) continue;
      ++missing;
      print_message("%s: no exit from transition point %d\n", t.name, k);
      if (!arc || k == static_cast<int>(t.entry_transition)) fail_msg("%s: no exit from transition point %d", t.name, k);
    }
    if (missing > 2) fail_msg("%s: %d transition points without an exit", t.name, missing);
  }
  const int ccw = crawl6::tables::find_gait(set, "spin_anticlockwise");
  const int cw = crawl6::tables::find_gait(set, "spin_clockwise");
  assert_true(ccw >= 0 && cw >= 0);
  assert_true(set.gaits[ccw]->rotation_rad > 0);  // anticlockwise seen from above is positive
  assert_true(set.gaits[cw]->rotation_rad < 0);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(builtin_tables_pass_the_daemon_validation),
      cmocka_unit_test(every_gait_starts_from_the_stand_pose_and_can_stop),
      cmocka_unit_test(every_switch_joins_its_two_transition_keyframes_exactly),
      cmocka_unit_test(every_gait_has_an_exit_at_every_transition_point_and_both_spins_exist),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
