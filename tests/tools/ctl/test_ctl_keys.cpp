// tools/ctl/ctl_keys: raw-terminal key decoding and the interactive key map, as pure functions.
#include <string>
#include <vector>

#include "tests/support/cmocka_cpp.h"
#include "tools/ctl/ctl_keys.h"

using crawl6::ctl::interpret_key;
using crawl6::ctl::JogState;
using crawl6::ctl::Key;
using crawl6::ctl::KeyAction;
using crawl6::ctl::KeyKind;
using crawl6::ctl::parse_keys;

namespace {

std::vector<KeyKind> kinds(const std::vector<Key>& keys) {
  std::vector<KeyKind> k;
  for (const Key& key : keys) k.push_back(key.kind);
  return k;
}

Key ch(char c) { return {KeyKind::character, c}; }

}  // namespace

static void decodes_csi_and_ss3_arrows(void**) {
  std::string in = "\x1b[A\x1b[B\x1b[C\x1b[D\x1bOA\x1bOD";
  const auto keys = parse_keys(in, false);
  const std::vector<KeyKind> want{KeyKind::up, KeyKind::down, KeyKind::right, KeyKind::left, KeyKind::up, KeyKind::left};
  assert_true(kinds(keys) == want);
  assert_true(in.empty());
}

static void arrow_with_modifier_parameters_is_still_an_arrow(void**) {
  std::string in = "\x1b[1;5A\x1b[1;2D";
  const auto keys = parse_keys(in, false);
  assert_true(kinds(keys) == (std::vector<KeyKind>{KeyKind::up, KeyKind::left}));
}

static void sequence_cut_between_reads_waits_for_the_rest(void**) {
  std::string in = "x\x1b[";
  auto keys = parse_keys(in, false);
  assert_int_equal(keys.size(), 1);
  assert_true(keys[0] == ch('x'));
  assert_string_equal(in.c_str(), "\x1b[");  // kept for the next read
  in += "B";
  keys = parse_keys(in, false);
  assert_true(kinds(keys) == std::vector<KeyKind>{KeyKind::down});
  assert_true(in.empty());
}

static void lone_escape_waits_then_counts_as_escape_on_flush(void**) {
  std::string in = "\x1b";
  assert_true(parse_keys(in, false).empty());
  assert_int_equal(in.size(), 1);
  const auto keys = parse_keys(in, true);
  assert_true(kinds(keys) == std::vector<KeyKind>{KeyKind::escape});
  assert_true(in.empty());
}

static void partial_sequence_on_flush_is_unknown_not_a_key_press(void**) {
  std::string in = "\x1b[1;";
  const auto keys = parse_keys(in, true);
  assert_true(kinds(keys) == std::vector<KeyKind>{KeyKind::unknown});
  assert_true(in.empty());
}

static void other_csi_keys_are_consumed_as_unknown(void**) {
  std::string in = "\x1b[5~q";  // Page Up, then q
  const auto keys = parse_keys(in, false);
  assert_int_equal(keys.size(), 2);
  assert_int_equal(static_cast<int>(keys[0].kind), static_cast<int>(KeyKind::unknown));
  assert_true(keys[1] == ch('q'));
}

static void escape_then_letter_is_escape_and_the_letter(void**) {
  std::string in = "\x1bz";
  const auto keys = parse_keys(in, false);
  assert_int_equal(keys.size(), 2);
  assert_int_equal(static_cast<int>(keys[0].kind), static_cast<int>(KeyKind::escape));
  assert_true(keys[1] == ch('z'));
}

static void ctrl_c_is_interrupt(void**) {
  std::string in = "\x03";
  assert_true(kinds(parse_keys(in, false)) == std::vector<KeyKind>{KeyKind::interrupt});
}

static void up_and_down_jog_the_selected_servo_by_the_step(void**) {
  JogState st;
  st.servo = 3;
  st.step_deg = 0.5;
  KeyAction a = interpret_key({KeyKind::up, 0}, st);
  assert_int_equal(static_cast<int>(a.kind), static_cast<int>(KeyAction::Kind::request));
  assert_string_equal(a.line.c_str(), "jog 3 0.5");
  a = interpret_key({KeyKind::down, 0}, st);
  assert_string_equal(a.line.c_str(), "jog 3 -0.5");
}

static void left_and_right_select_servos_wrapping_at_both_ends(void**) {
  JogState st;
  KeyAction a = interpret_key({KeyKind::left, 0}, st);
  assert_int_equal(st.servo, 6);
  assert_string_equal(a.note.c_str(), "servo 6");
  assert_int_equal(static_cast<int>(a.kind), static_cast<int>(KeyAction::Kind::none));
  interpret_key({KeyKind::right, 0}, st);
  assert_int_equal(st.servo, 1);
  interpret_key({KeyKind::right, 0}, st);
  assert_int_equal(st.servo, 2);
  interpret_key(ch('5'), st);
  assert_int_equal(st.servo, 5);
  interpret_key(ch('7'), st);  // no servo 7: unchanged
  assert_int_equal(st.servo, 5);
  interpret_key(ch('0'), st);
  assert_int_equal(st.servo, 5);
}

static void plus_and_minus_walk_the_step_list_and_stop_at_its_ends(void**) {
  JogState st;  // 1 deg
  interpret_key(ch('+'), st);
  assert_true(st.step_deg == 2.0);
  interpret_key(ch('+'), st);
  interpret_key(ch('+'), st);
  assert_true(st.step_deg == 5.0);
  for (int i = 0; i < 6; ++i) interpret_key(ch('-'), st);
  assert_true(st.step_deg == 0.1);
  const KeyAction a = interpret_key(ch('='), st);
  assert_true(st.step_deg == 0.5);
  assert_string_equal(a.note.c_str(), "step 0.5 deg");
}

static void letter_keys_map_to_calibration_and_pose_requests(void**) {
  JogState st;
  st.servo = 4;
  assert_string_equal(interpret_key(ch('z'), st).line.c_str(), "calib zero 4");
  assert_string_equal(interpret_key(ch('w'), st).line.c_str(), "calib save");
  assert_string_equal(interpret_key(ch('s'), st).line.c_str(), "stand");
  assert_string_equal(interpret_key(ch('o'), st).line.c_str(), "off");
  // r toggles the selected servo between relaxed and held, as the daemon last reported it.
  assert_string_equal(interpret_key(ch('r'), st).line.c_str(), "relax 4");
  st.relaxed[3] = true;
  assert_string_equal(interpret_key(ch('r'), st).line.c_str(), "hold 4");
  st.servo = 2;
  assert_string_equal(interpret_key(ch('r'), st).line.c_str(), "relax 2");
  assert_int_equal(static_cast<int>(interpret_key(ch('h'), st).kind), static_cast<int>(KeyAction::Kind::help));
  const KeyAction none = interpret_key(ch('x'), st);
  assert_int_equal(static_cast<int>(none.kind), static_cast<int>(KeyAction::Kind::none));
  assert_true(none.note.empty());
}

static void q_escape_and_ctrl_c_quit(void**) {
  JogState st;
  for (const Key& k : {ch('q'), Key{KeyKind::escape, 0}, Key{KeyKind::interrupt, 0}}) {
    assert_int_equal(static_cast<int>(interpret_key(k, st).kind), static_cast<int>(KeyAction::Kind::quit));
  }
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(decodes_csi_and_ss3_arrows),
      cmocka_unit_test(arrow_with_modifier_parameters_is_still_an_arrow),
      cmocka_unit_test(sequence_cut_between_reads_waits_for_the_rest),
      cmocka_unit_test(lone_escape_waits_then_counts_as_escape_on_flush),
      cmocka_unit_test(partial_sequence_on_flush_is_unknown_not_a_key_press),
      cmocka_unit_test(other_csi_keys_are_consumed_as_unknown),
      cmocka_unit_test(escape_then_letter_is_escape_and_the_letter),
      cmocka_unit_test(ctrl_c_is_interrupt),
      cmocka_unit_test(up_and_down_jog_the_selected_servo_by_the_step),
      cmocka_unit_test(left_and_right_select_servos_wrapping_at_both_ends),
      cmocka_unit_test(plus_and_minus_walk_the_step_list_and_stop_at_its_ends),
      cmocka_unit_test(letter_keys_map_to_calibration_and_pose_requests),
      cmocka_unit_test(q_escape_and_ctrl_c_quit),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
