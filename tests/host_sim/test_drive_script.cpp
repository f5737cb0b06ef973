// crawl6-sim --script files: the format (times, durations, repeats, comments) and one error per
// bad line naming file:line; commands are checked by the daemon's own parser.
#include <stdexcept>
#include <string>

#include "firmware/control_protocol.h"
#include "host_sim/drive_script.h"
#include "tests/support/source_tree.h"
#include "tests/support/test_helpers.h"

namespace {

using namespace crawl6;
namespace control = firmware::control;

control::ProtocolLimits limits() {
  control::ProtocolLimits l;
  l.gaits = {{"crawl_forward", "", 20, 8, 60, 0.06, 0, 0, true}, {"spin_anticlockwise", "", 20, 8, 60, 0, 0, 10, true}};
  l.drive_max_speed_m_s = 0.003;
  l.drive_max_turn_deg_s = 0.5;
  return l;
}

host_sim::DriveScript parse(const std::string& text) { return host_sim::parse_drive_script(text, "sq.txt", limits()); }

void expect_error(const std::string& text, const std::string& message) {
  try {
    parse(text);
  } catch (const std::invalid_argument& e) {
    if (message != e.what()) {
      print_error("expected \"%s\"\n     got \"%s\"\n", message.c_str(), e.what());
      fail();
    }
    return;
  }
  print_error("no error for:\n%s\n", text.c_str());
  fail();
}

void lines_times_durations_and_repeats(void**) {
  const host_sim::DriveScript d = parse(
      "# a comment\n"
      "\n"
      "at 0 drive 1 0          # start\n"
      "repeat 2\n"
      "  drive 0.5 0 for 2 cycles\n"
      "  drive 0 1 period 30 for 3 s\n"
      "end\n"
      "at 40 walk crawl_forward cycles 1\n"
      "stop\n"
      "drive 0.002m/s 0\n"
      "drive 0 0\n");
  assert_int_equal(d.steps.size(), 9);
  assert_int_equal(d.steps[0].line, 3);
  assert_near(d.steps[0].at_s, 0, 0);
  assert_string_equal(d.steps[0].command.c_str(), "drive 1 0");
  assert_int_equal(d.steps[1].line, 5);
  assert_int_equal(d.steps[1].for_cycles, 2);
  assert_near(d.steps[1].parsed.drive_v, 0.5, 0);
  assert_int_equal(d.steps[2].line, 6);
  assert_near(d.steps[2].for_s, 3, 0);
  assert_true(d.steps[2].parsed.period_s && *d.steps[2].parsed.period_s == 30);
  assert_int_equal(d.steps[3].line, 5);  // the repeat's second pass
  assert_int_equal(d.steps[5].line, 8);
  assert_near(d.steps[5].at_s, 40, 0);
  assert_true(d.steps[5].parsed.kind == control::CommandKind::walk);
  assert_true(d.steps[6].parsed.kind == control::CommandKind::stop);
  // Units go through the daemon's parser: 0.02 m/s is past this set's 0.003 m/s.
  expect_error("drive 0.02m/s 0\n",
               "sq.txt:1: drive: V 0.02m/s is outside [-0.003, 0.003] m/s (the fastest drive gait at its default period)");
  assert_int_equal(parse("repeat 2\nrepeat 3\ndrive 1 0 for 1 cycles\nend\nend\n").steps.size(), 6);
}

void bad_lines_name_file_and_line(void**) {
  expect_error("drive 1 0\ndrive 2 0\n", "sq.txt:2: drive: V 2 is outside [-1, 1] (fraction of the maximum)");
  expect_error("jog 1 5\n", "sq.txt:1: 'jog' is not a script command (drive, walk, stop, stand, period)");
  expect_error("fly\n", "sq.txt:1: unknown command 'fly' (try help)");
  expect_error("drive 1 0 for 2\n", "sq.txt:1: expected 'for N cycles' or 'for S s' at the end of the line (N, S > 0)");
  expect_error("drive 1 0 for 2 min\n", "sq.txt:1: 'for 2 min': the unit is cycles or s");
  expect_error("drive 1 0 for 1.5 cycles\n", "sq.txt:1: for N cycles: N must be a whole number in [1, 100000]");
  expect_error("drive 0 0 for 2 cycles\n", "sq.txt:1: 'for N cycles' needs a command that walks (drive V W not 0 0, or walk)");
  expect_error("stop for 2 cycles\n", "sq.txt:1: 'for N cycles' needs a command that walks (drive V W not 0 0, or walk)");
  expect_error("at 10 drive 1 0\nat 5 drive 0 0\n", "sq.txt:2: at 5 is before the previous line's time 10 s");
  expect_error("at -1 stop\n", "sq.txt:1: expected 'at T COMMAND' with T seconds >= 0 since the script's start");
  expect_error("at 3\n", "sq.txt:1: expected 'at T COMMAND' with T seconds >= 0 since the script's start");
  expect_error("repeat 0\nstop\nend\n", "sq.txt:1: expected 'repeat N' with N a whole number in [1, 1000]");
  expect_error("repeat 2\nstop\n", "sq.txt:2: 'repeat' without a matching 'end'");
  expect_error("stop\nend\n", "sq.txt:2: 'end' without 'repeat'");
  expect_error("# nothing\n\n", "sq.txt: no commands (see crawl6-sim --help for the format)");
  try {
    host_sim::load_drive_script("/nonexistent/sq.txt", limits());
    fail();
  } catch (const std::invalid_argument& e) {
    assert_string_equal(e.what(), "/nonexistent/sq.txt: cannot open the script");
  }
}

// The shipped square parses against the shipped tables' names.
void the_shipped_square_parses(void**) {
  const host_sim::DriveScript d =
      host_sim::load_drive_script(test::source_dir() + "/host_sim/scripts/square.txt", limits());
  assert_int_equal(d.steps.size(), 9);
  assert_int_equal(d.steps[0].for_cycles, 2);
  assert_int_equal(d.steps[1].for_cycles, 11);
  assert_near(d.steps[1].parsed.drive_w, 1, 0);
  assert_true(d.steps[8].parsed.drive_v == 0 && d.steps[8].parsed.drive_w == 0);
}

// Every other shipped script parses too, each with the steps its lines give.
void the_shipped_scripts_parse(void**) {
  const struct {
    const char* file;
    std::size_t steps;
  } scripts[] = {{"square_arcs.txt", 9}, {"rewind_switch.txt", 4}, {"hurry_switch.txt", 5}};
  control::ProtocolLimits all = limits();  // and the other gaits those scripts name
  all.gaits.push_back({"crawl_backward", "", 20, 8, 60, -0.06, 0, 0, true});
  all.gaits.push_back({"spin_clockwise", "", 20, 8, 60, 0, 0, -10, true});
  all.gaits.push_back({"arc_forward_left", "", 20, 8, 60, 0.06, 0, 10, true});
  for (const auto& k : scripts) {
    const host_sim::DriveScript d =
        host_sim::load_drive_script(test::source_dir() + "/host_sim/scripts/" + k.file, all);
    if (d.steps.size() != k.steps) fail_msg("%s: %zu steps, want %zu", k.file, d.steps.size(), k.steps);
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(lines_times_durations_and_repeats),
      cmocka_unit_test(bad_lines_name_file_and_line),
      cmocka_unit_test(the_shipped_square_parses),
      cmocka_unit_test(the_shipped_scripts_parse),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
