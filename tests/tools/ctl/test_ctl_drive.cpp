// crawl6ctl drive, pure parts: key -> drive line, re-send timing, status line; every line the
// keys produce is one the daemon's own parser takes.
#include <string>
#include <vector>

#include "firmware/control_protocol.h"
#include "tools/ctl/ctl_drive.h"
#include "tests/support/test_helpers.h"  // last: CMocka

using namespace crawl6::ctl;
namespace proto = crawl6::firmware::control;

namespace {

Key arrow(KeyKind k) { return {k, 0}; }
Key ch(char c) { return {KeyKind::character, c}; }

// The daemon parses what the keys send.
void parses(const std::string& line) {
  proto::ProtocolLimits l;
  l.drive_max_speed_m_s = 0.003;
  l.drive_max_turn_deg_s = 0.5;
  const proto::ParseResult r = proto::parse_command(line, l);
  if (!r.ok) {
    print_error("\"%s\" rejected: %s\n", line.c_str(), r.error.c_str());
    fail();
  }
}

void arrows_step_the_request_and_space_stops(void**) {
  DriveState st;
  DriveAction a = interpret_drive_key(arrow(KeyKind::up), st, 20);
  assert_true(a.kind == DriveAction::Kind::send);
  assert_string_equal(a.line.c_str(), "drive 0.5 0");
  a = interpret_drive_key(arrow(KeyKind::up), st, 20);
  assert_string_equal(a.line.c_str(), "drive 1 0");
  a = interpret_drive_key(arrow(KeyKind::up), st, 20);  // saturates
  assert_string_equal(a.line.c_str(), "drive 1 0");
  a = interpret_drive_key(arrow(KeyKind::left), st, 20);  // left = anticlockwise = +W
  assert_string_equal(a.line.c_str(), "drive 1 0.5");
  assert_string_equal(a.note.c_str(), "V 1 W 0.5");
  for (int i = 0; i < 4; ++i) a = interpret_drive_key(arrow(KeyKind::right), st, 20);
  assert_string_equal(a.line.c_str(), "drive 1 -1");
  for (int i = 0; i < 3; ++i) a = interpret_drive_key(arrow(KeyKind::down), st, 20);
  assert_string_equal(a.line.c_str(), "drive -0.5 -1");
  parses(a.line);
  a = interpret_drive_key(ch(' '), st, 20);
  assert_true(a.kind == DriveAction::Kind::send);
  assert_string_equal(a.line.c_str(), "drive 0 0");
  assert_true(st.v == 0 && st.w == 0);
  parses(a.line);
}

void plus_minus_change_the_period_and_zero_returns_to_paced(void**) {
  DriveState st;
  // Standing: noted for the next drive, nothing sent.
  DriveAction a = interpret_drive_key(ch('+'), st, 0);
  assert_true(a.kind == DriveAction::Kind::none);
  assert_string_equal(a.note.c_str(), "period 22 s (for the next drive)");
  a = interpret_drive_key(arrow(KeyKind::up), st, 22);
  assert_string_equal(a.line.c_str(), "drive 0.5 0 period 22");
  parses(a.line);
  a = interpret_drive_key(ch('-'), st, 22);
  assert_string_equal(a.line.c_str(), "drive 0.5 0 period 20");
  // Starts from the period walking now when none was set.
  DriveState fresh;
  fresh.v = 1;
  a = interpret_drive_key(ch('-'), fresh, 30);
  assert_string_equal(a.line.c_str(), "drive 1 0 period 28");
  // Never below the floor.
  for (int i = 0; i < 30; ++i) a = interpret_drive_key(ch('-'), fresh, 30);
  assert_string_equal(a.line.c_str(), "drive 1 0 period 2");
  a = interpret_drive_key(ch(' '), fresh, 30);  // a stop carries no period
  assert_string_equal(a.line.c_str(), "drive 0 0");
  fresh.v = 1;
  a = interpret_drive_key(ch('0'), fresh, 30);
  assert_string_equal(a.line.c_str(), "drive 1 0");
}

void other_keys_quit_help_and_stand(void**) {
  DriveState st;
  assert_true(interpret_drive_key(ch('q'), st, 20).kind == DriveAction::Kind::quit);
  assert_true(interpret_drive_key(arrow(KeyKind::escape), st, 20).kind == DriveAction::Kind::quit);
  assert_true(interpret_drive_key(arrow(KeyKind::interrupt), st, 20).kind == DriveAction::Kind::quit);
  assert_true(interpret_drive_key(ch('h'), st, 20).kind == DriveAction::Kind::help);
  const DriveAction s = interpret_drive_key(ch('s'), st, 20);
  assert_true(s.kind == DriveAction::Kind::send);
  assert_string_equal(s.line.c_str(), "stand");
  assert_true(interpret_drive_key(ch('x'), st, 20).kind == DriveAction::Kind::none);
  assert_true(interpret_drive_key(arrow(KeyKind::unknown), st, 20).kind == DriveAction::Kind::none);
}

void the_drive_is_resent_well_before_the_deadman(void**) {
  DriveState st;
  assert_false(resend_due(st, 100, 0, 1.0));  // nothing to keep alive at 0 0
  st.v = 0.5;
  assert_near(next_resend_s(10, 1.0), 10.4, 1e-12);
  assert_false(resend_due(st, 10.39, 10, 1.0));
  assert_true(resend_due(st, 10.4, 10, 1.0));
  assert_near(next_resend_s(0, 0.1), 0.05, 1e-12);  // 40 % of 0.1 s is under the 50 ms floor
}

void status_line_shows_gait_phase_step_turn_and_deadman(void**) {
  DriveState st;
  st.v = 1;
  const std::string status =
      R"({"state":"walking","gait":"spin_clockwise","phase":0.4321,"period_target_s":20,)"
      R"("drive":{"active":true,"gait":"spin_clockwise","v":0,"w":-1,"deadman_s":1,"deadman_remaining_s":0.73,"deadman_stops":2}})";
  const std::string gaits =
      R"({"gaits":[{"name":"spin_clockwise","step_m":[0.00123,0.0],"rotation_deg":-10,"drive":true}]})";
  assert_string_equal(drive_status_line(st, status, gaits).c_str(),
                      "V 1 W 0 period paced | walking spin_clockwise phase 0.43 | drive spin_clockwise step 0.0012 m "
                      "turn -10 deg per cycle | deadman 0.7 s | deadman stops 2");
  assert_string_equal(drive_status_line(st, R"({"state":"standing","gait":""})", gaits).c_str(),
                      "V 1 W 0 period paced | standing");
  assert_string_equal(drive_status_line(st, "not json", gaits).c_str(), "V 1 W 0 period paced | status unreadable");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(arrows_step_the_request_and_space_stops),
      cmocka_unit_test(plus_minus_change_the_period_and_zero_returns_to_paced),
      cmocka_unit_test(other_keys_quit_help_and_stand),
      cmocka_unit_test(the_drive_is_resent_well_before_the_deadman),
      cmocka_unit_test(status_line_shows_gait_phase_step_turn_and_deadman),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
