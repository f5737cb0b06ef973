// crawl6ctl subcommands end to end in-process: exact request lines (checked by the daemon's own
// protocol parser), printed output, exit codes, calib check sequencing, interactive mode on a pty.
#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/calibration_store.h"
#include "firmware/control_protocol.h"
#include "tests/support/cmocka_cpp.h"
#include "tests/tools/fake_daemon.h"
#include "tests/tools/fake_robot.h"
#include "tools/ctl/ctl_app.h"
#include "tests/tools/ctl_run.h"
#include "tools/ctl/ctl_format.h"
#include "units/units.h"

using crawl6::ctl::CtlEnv;
using crawl6::ctl::run_ctl;
using crawl6::test::FakeDaemon;
using crawl6::test::FakeRobot;
namespace proto = crawl6::firmware::control;
using crawl6::test::TempDir;

using crawl6::test::assert_contains;
using Run = crawl6::test::CtlRun;

namespace {

// crawl6ctl --socket SOCKET ARGS...
Run ctl(std::vector<std::string> args, const std::string& socket, const CtlEnv& env = {}) {
  return crawl6::test::run_crawl6ctl(std::move(args), socket, env);
}

using Fixture = crawl6::test::RobotFixture;

std::vector<std::string> starting_with(const std::vector<std::string>& lines, const std::string& prefix) {
  std::vector<std::string> out;
  for (const std::string& l : lines) {
    if (l.rfind(prefix, 0) == 0) out.push_back(l);
  }
  return out;
}

}  // namespace

// Each subcommand's line must be one the daemon's parser accepts (an ERR would fail rc).
static void each_subcommand_sends_its_exact_protocol_line(void**) {
  struct Case {
    std::vector<std::string> args;
    const char* line;
  };
  const Case cases[] = {
      {{"stop"}, "stop"},
      {{"stand"}, "stand"},
      {{"off"}, "off"},
      {{"walk", "crawl_forward"}, "walk crawl_forward"},
      {{"walk", "crawl_forward", "--period", "12.5"}, "walk crawl_forward period 12.5"},
      {{"walk", "turn_left", "--cycles", "3", "--period", "30"}, "walk turn_left period 30 cycles 3"},
      {{"jog", "3", "-1.5"}, "jog 3 -1.5"},
      {{"jog", "6", "2"}, "jog 6 2"},
      {{"set", "2", "10"}, "set 2 10"},
      {{"set", "1", "-22.25"}, "set 1 -22.25"},
      {{"calib", "zero", "4"}, "calib zero 4"},
      {{"calib", "save"}, "calib save"},
      {{"calib", "load"}, "calib load"},
      {{"period", "32.5"}, "period 32.5"},
      {{"relax", "5"}, "relax 5"},
      {{"hold", "5"}, "hold 5"},
  };
  for (const Case& c : cases) {
    Fixture f;
    const Run r = ctl(c.args, f.sock());
    if (r.rc != 0) fail_msg("'%s': rc %d, err %s", c.line, r.rc, r.err.c_str());
    const auto lines = f.lines();
    assert_int_equal(lines.size(), 1);
    assert_string_equal(lines[0].c_str(), c.line);
  }
}

static void confirmation_replies_print_their_text_or_ok(void**) {
  Fixture f;
  Run r = ctl({"calib", "save"}, f.sock());
  assert_string_equal(r.out.c_str(), "saved /var/lib/crawl6/calibration.toml\n");
  r = ctl({"stand"}, f.sock());
  assert_string_equal(r.out.c_str(), "ok\n");
}

static void global_options_may_follow_the_subcommand(void**) {
  Fixture f;
  std::ostringstream out, err;
  assert_int_equal(run_ctl({"stand", "--socket", f.sock()}, out, err), 0);
  assert_int_equal(f.lines().size(), 1);
}

static void status_human_view_shows_state_gait_angles_loop_and_faults(void**) {
  Fixture f;
  proto::StatusSnapshot& s = f.robot.status_;
  s.state = "fault";
  s.gait = "crawl_forward";
  s.period_s = 20;
  s.phase = 0.4242;
  s.cycle = 3;
  s.cycles_target = 10;
  s.commanded_deg = {1.5, -2.25, 0, 0, 0, 12};
  s.outputs_on = false;
  s.loop.rate_hz = 50;
  s.loop.period_error_p99_us = 81.4;
  s.loop.ticks = 1234;
  s.loop.overruns = 2;
  s.faults = {"PCA9685 channel burst write failed (nack)", "e-stop pressed"};
  s.shutdown_reason = "e-stop pressed";
  const Run r = ctl({"status"}, f.sock());
  assert_int_equal(r.rc, 0);
  assert_contains(r.out, "state      fault (gait crawl_forward, period 20 s, phase 0.42, cycle 3 of 10)");
  assert_contains(r.out, "outputs    off (servos limp)");
  assert_contains(r.out, "commanded  s1 +1.50 s2 -2.25 s3 +0.00 s4 +0.00 s5 +0.00 s6 +12.00 deg");
  assert_contains(r.out, "loop       50.0 Hz, period error p50 0 us, p99 81 us, max 0 us; ");
  assert_contains(r.out, "1234 ticks, 2 overruns");
  assert_contains(r.out, "faults     2 since start (oldest first)\n  - PCA9685 channel burst write failed (nack)\n  - e-stop pressed");
  assert_contains(r.out, "shutdown   e-stop pressed -- every output is off");
  assert_contains(r.out, "  then     `crawl6ctl reset` (or `off`) clears it, `crawl6ctl stand` powers the servos again");
}

// The real shutdown reasons (firmware/safety.cpp) each come with what to do about them.
static void status_human_view_says_what_to_do_about_a_shutdown(void**) {
  struct Case {
    const char* reason;
    const char* fix;
  };
  const Case cases[] = {
      {"e-stop input active", "the e-stop is pressed: release it"},
      {"PCA9685 burst failed 3 ticks in a row (nack (device did not acknowledge))",
       "I2C writes to the servo board failed: check its wiring, address and power"},
      {"PCA9685 burst failed 3 ticks in a row (i/o error); all-off write also failed (i/o error)",
       "servos may still be driven, cut servo power by hand"},
      {"missed 6 loop deadlines in a row (limit 5)", "the control loop ran late: CPU overload or no real-time priority"},
      {"e-stop input unreadable 3 times in a row (i/o error)", "check [gpio.estop] in the config"},
  };
  for (const Case& c : cases) {
    Fixture f;
    f.robot.status_.state = "fault";
    f.robot.status_.outputs_on = false;
    f.robot.status_.faults = {c.reason};
    f.robot.status_.shutdown_reason = c.reason;
    const Run r = ctl({"status"}, f.sock());
    assert_int_equal(r.rc, 0);
    assert_contains(r.out, std::string("shutdown   ") + c.reason + " -- every output is off\n  fix      ");
    assert_contains(r.out, c.fix);
  }
  assert_string_equal(crawl6::ctl::fault_hint("SIGTERM: outputs off").c_str(), "");
}

static void status_human_view_shows_relaxed_servos_and_a_period_change(void**) {
  Fixture f;
  proto::StatusSnapshot& s = f.robot.status_;
  s.state = "jog";
  s.relaxed = {false, false, true, false, false, true};
  Run r = ctl({"status"}, f.sock());
  assert_contains(r.out, "outputs    on; relaxed (limp): s3 s6\n");
  Fixture w;
  w.robot.status_.state = "walking";
  w.robot.status_.gait = "crawl_forward";
  w.robot.status_.period_s = 21.5;
  w.robot.status_.period_target_s = 30;
  r = ctl({"status"}, w.sock());
  assert_contains(r.out, "(gait crawl_forward, period 21.5 s -> 30 s, phase 0.00");
}

// Keys newer daemons add (stage, next gait, e-stop, bus failures, tick body time) are shown
// when present; the lines above show a status without them still reads.
static void status_human_view_shows_the_optional_keys_when_present(void**) {
  TempDir dir;
  const std::string json =
      "{\"state\":\"walking\",\"stage\":\"cycle\",\"gait\":\"crawl_forward\",\"next_gait\":\"turn_left\","
      "\"period_s\":20.0,\"phase\":0.5,\"cycle\":1,\"cycles_target\":null,"
      "\"commanded_deg\":[0,0,0,0,-15,-15],\"outputs_on\":true,\"estop_active\":true,\"bus_failures\":7,"
      "\"loop\":{\"rate_hz\":50.0,\"period_error_p50_us\":3,\"period_error_p99_us\":20,"
      "\"period_error_max_us\":90,\"compute_p50_us\":41,\"compute_p99_us\":55,\"compute_max_us\":120,"
      "\"ticks\":100,\"overruns\":0},\"faults\":[],\"shutdown_reason\":\"\"}";
  FakeDaemon d(dir.file("s"), [&json](const std::string&) { return "OK " + json; });
  const Run r = ctl({"status"}, dir.file("s"));
  assert_int_equal(r.rc, 0);
  assert_contains(r.out, "state      walking [cycle] (gait crawl_forward, period 20 s, phase 0.50, cycle 1, until stop, then turn_left)");
  assert_contains(r.out, "outputs    on; E-STOP ACTIVE");
  assert_contains(r.out, "bus        7 failed PCA9685 bursts since start");
  assert_contains(r.out, "max 90 us; tick body p50 41 us, p99 55 us, max 120 us; 100 ticks, 0 overruns");
  assert_contains(r.out, "faults     none");
}

static void status_reply_missing_a_key_is_reported_naming_it(void**) {
  TempDir dir;
  FakeDaemon d(dir.file("s"), [](const std::string&) { return std::string("OK {\"state\":\"off\"}"); });
  const Run r = ctl({"status"}, dir.file("s"));
  assert_int_equal(r.rc, 3);
  assert_contains(r.err, "crawl6d's status reply is not as expected");
  assert_contains(r.err, "gait");
}

static void status_json_prints_the_daemons_line_unchanged(void**) {
  Fixture f;
  f.robot.status_.commanded_deg[2] = 7.5;
  const Run r = ctl({"status", "--json"}, f.sock());
  assert_int_equal(r.rc, 0);
  assert_string_equal(r.out.c_str(), (proto::format_status_json(f.robot.status_) + "\n").c_str());
}

static void gaits_and_calib_show_have_tables(void**) {
  Fixture f;
  Run r = ctl({"gaits"}, f.sock());
  assert_int_equal(r.rc, 0);
  assert_contains(r.out, "crawl_forward   20 (10..40)           forward crawl");
  assert_contains(r.out, "turn_left       24 (12..48)           turn on the spot");
  r = ctl({"calib", "show"}, f.sock());
  assert_int_equal(r.rc, 0);
  assert_contains(r.out, "SERVO CH DIR");
  assert_contains(r.out, "2     1  -1  1500.0   600.0   900..2100    -30.0..30.0");
  r = ctl({"calib", "show", "--json"}, f.sock());
  assert_string_equal(r.out.c_str(), (crawl6::firmware::calibration_json(f.robot.calibration_) + "\n").c_str());
}

static void err_reply_exits_1_with_the_daemons_reason(void**) {
  Fixture f;
  f.robot.reject = [](const proto::Command& c) -> std::optional<std::string> {
    if (c.kind == proto::CommandKind::walk) return std::string("robot is off; send stand first");
    return std::nullopt;
  };
  Run r = ctl({"walk", "crawl_forward"}, f.sock());
  assert_int_equal(r.rc, 1);
  assert_string_equal(r.err.c_str(), "crawl6ctl: walk: robot is off; send stand first\n");
  // Range errors come from the daemon's parser and keep its wording.
  r = ctl({"walk", "crawl_forward", "--period", "50"}, f.sock());
  assert_int_equal(r.rc, 1);
  assert_string_equal(r.err.c_str(), "crawl6ctl: walk: period 50 is outside [10, 40] s for gait crawl_forward\n");
  r = ctl({"set", "3", "45"}, f.sock());
  assert_int_equal(r.rc, 1);
  assert_contains(r.err, "angle 45 is outside [-30, 30] deg for servo 3");
}

static void silent_daemon_exits_3_after_the_timeout(void**) {
  TempDir dir;
  FakeDaemon d(dir.file("s"), [](const std::string&) { return crawl6::test::kSilent; });
  const Run r = ctl({"--timeout", "0.1", "stand"}, dir.file("s"));
  assert_int_equal(r.rc, 3);
  assert_contains(r.err, "no reply from crawl6d");
  assert_contains(r.err, "within 100 ms");
}

static void socket_path_comes_from_the_environment_when_not_given(void**) {
  Fixture f;
  ::setenv("CRAWL6_SOCKET", f.sock().c_str(), 1);
  std::ostringstream out, err;
  const int rc = run_ctl({"off"}, out, err);
  ::unsetenv("CRAWL6_SOCKET");
  assert_int_equal(rc, 0);
  assert_int_equal(f.lines().size(), 1);
}

static void jog_in_microseconds_converts_with_the_servos_calibration(void**) {
  Fixture f;  // servo 2: direction -1, 600 us/rad
  const Run r = ctl({"jog", "2", "--us", "20"}, f.sock());
  assert_int_equal(r.rc, 0);
  const auto lines = f.lines();
  assert_int_equal(lines.size(), 2);
  assert_string_equal(lines[0].c_str(), "calib show");
  const double deg = crawl6::units::deg_from_rad(20.0 / (-1 * 600.0));  // -1.9099 deg
  assert_string_equal(lines[1].c_str(), ("jog 2 " + crawl6::ctl::format_number(deg)).c_str());
  assert_contains(r.out, "servo 2: 20 us = -1.91 deg");
}

static void calib_check_swings_each_servo_about_its_start_one_at_a_time(void**) {
  Fixture f;
  f.robot.status_.commanded_deg = {0, 2.5, 0, 0, -5, 0};
  const Run r = ctl({"calib", "check", "--dwell", "0"}, f.sock());
  if (r.rc != 0) fail_msg("rc %d: %s", r.rc, r.err.c_str());
  const std::vector<std::string> sets = starting_with(f.lines(), "set ");
  const std::vector<std::string> want = {
      "set 1 10", "set 1 -10", "set 1 0", "set 2 12.5", "set 2 -7.5", "set 2 2.5",
      "set 3 10", "set 3 -10", "set 3 0", "set 4 10",   "set 4 -10",  "set 4 0",
      "set 5 5",  "set 5 -15", "set 5 -5", "set 6 10",  "set 6 -10",  "set 6 0"};
  assert_true(sets == want);
  // Every move is confirmed by a status poll before the next one starts.
  const auto lines = f.lines();
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    if (lines[i].rfind("set ", 0) == 0) assert_string_equal(lines[i + 1].c_str(), "status");
  }
  assert_contains(r.out, "servo 2: at 12.5 deg (+10)");
  assert_contains(r.out, "servo 2: at 2.5 deg (back)");
}

static void calib_check_of_one_servo_with_a_smaller_swing(void**) {
  Fixture f;
  const Run r = ctl({"calib", "check", "--servo", "4", "--deg", "3", "--dwell", "0"}, f.sock());
  assert_int_equal(r.rc, 0);
  assert_true(starting_with(f.lines(), "set ") == (std::vector<std::string>{"set 4 3", "set 4 -3", "set 4 0"}));
}

static void calib_check_stops_at_a_refused_move_and_sends_the_servo_back(void**) {
  Fixture f;
  f.robot.reject = [](const proto::Command& c) -> std::optional<std::string> {
    if (c.kind == proto::CommandKind::set && c.servo == 2 && c.angle_deg < 0) return std::string("servo 2 would hit its stop");
    return std::nullopt;
  };
  const Run r = ctl({"calib", "check", "--dwell", "0"}, f.sock());
  assert_int_equal(r.rc, 1);
  assert_string_equal(r.err.c_str(), "crawl6ctl: set: servo 2 would hit its stop\n");
  const auto sets = starting_with(f.lines(), "set ");
  assert_string_equal(sets.back().c_str(), "set 2 0");
  assert_int_equal(sets.size(), 6);  // servo 1 done, servo 2: +10, refused -10, back
}

static void calib_check_reports_a_servo_that_never_arrives(void**) {
  Fixture f;
  f.robot.moves = false;
  const Run r = ctl({"calib", "check", "--dwell", "0", "--move-timeout", "0.2"}, f.sock());
  assert_int_equal(r.rc, 1);
  assert_contains(r.err, "calib check: servo 1 did not reach 10 deg within 0.2 s (commanded 0 deg)");
}

// A pseudo-terminal pair, or -1 and the reason (a container without /dev/pts, say).
static int open_pty(int* slave, std::string* why) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) {
    *why = std::string("posix_openpt: ") + std::strerror(errno);
    return -1;
  }
  const char* name = nullptr;
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0 || !(name = ::ptsname(master))) {
    *why = std::string("grantpt/unlockpt/ptsname: ") + std::strerror(errno);
  } else if ((*slave = ::open(name, O_RDWR | O_NOCTTY)) < 0) {
    *why = std::string("open ") + name + ": " + std::strerror(errno);
  } else {
    return master;
  }
  ::close(master);
  return -1;
}

// The real raw-terminal loop on a pseudo-terminal: keys typed ahead are read, decoded and sent.
// Without a pty there is no terminal to test: the case says so and is skipped, not failed.
static void interactive_mode_jogs_with_arrow_keys_on_a_pty(void**) {
  int slave = -1;
  std::string why;
  const int master = open_pty(&slave, &why);
  if (master < 0) {
    print_message("no pseudo-terminal can be opened here (%s): skipped\n", why.c_str());
    skip();
  }
  Fixture f;  // after the skip: CMocka leaves a case by longjmp, past destructors
  // Up, Right, '+', Down, 'z', 'r' twice (relax, then hold: the toggle follows status), quit.
  const std::string keys = "\x1b[A\x1b[C+\x1b[Bzrrq";
  assert_int_equal(::write(master, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  CtlEnv env;
  env.terminal_fd = slave;
  const Run r = ctl({"interactive"}, f.sock(), env);
  ::close(slave);
  ::close(master);
  assert_int_equal(r.rc, 0);
  const std::vector<std::string> sent = f.lines();
  std::vector<std::string> requests;
  for (const std::string& l : sent) {
    if (l != "status") requests.push_back(l);
  }
  assert_true(requests == (std::vector<std::string>{"jog 1 1", "jog 2 -2", "calib zero 2", "relax 2", "hold 2"}));
  assert_contains(r.out, "servo 2  step 2 deg  relaxed  relax 2: ok");
  assert_contains(r.out, "servo 1  step 1 deg  commanded 1 deg  jog 1 1: ok");
  assert_contains(r.out, "servo 2  step 2 deg  commanded -2 deg  jog 2 -2: ok");
  assert_contains(r.out, "bye");
}

// crawl6ctl drive on a pty: keys typed ahead become drive lines the daemon's parser takes, and
// leaving sends drive 0 0 whatever was driven; without a terminal it refuses (exit 2).
static void drive_mode_sends_drive_lines_from_arrow_keys_on_a_pty(void**) {
  int slave = -1;
  std::string why;
  const int master = open_pty(&slave, &why);
  if (master < 0) {
    print_message("no pseudo-terminal can be opened here (%s): skipped\n", why.c_str());
    skip();
  }
  Fixture f;
  // Up, Left, '+', space, Down, quit.
  const std::string keys = "\x1b[A\x1b[D+ \x1b[Bq";
  assert_int_equal(::write(master, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  CtlEnv env;
  env.terminal_fd = slave;
  const Run r = ctl({"drive"}, f.sock(), env);
  ::close(slave);
  ::close(master);
  assert_int_equal(r.rc, 0);
  std::vector<std::string> requests;
  for (const std::string& l : f.lines()) {
    if (l != "status" && l != "gaits") requests.push_back(l);
  }
  assert_true(requests == (std::vector<std::string>{"drive 0.5 0", "drive 0.5 0.5", "drive 0.5 0.5 period 22",
                                                    "drive 0 0", "drive -0.5 0 period 22", "drive 0 0"}));
  assert_contains(r.out, "drive 0.5 0.5 period 22: ok");
  assert_contains(r.out, "bye");
  const Run no_tty = ctl({"drive"}, f.sock());
  assert_int_equal(no_tty.rc, 2);
  assert_contains(no_tty.err, "drive needs a terminal on stdin");
}

// --direct refuses while a daemon answers (the Linux opening path, no hardware needed).
static void refuses_while_the_daemon_answers_on_its_socket(void**) {
  TempDir dir;
  FakeDaemon daemon(dir.file("control.sock"), [](const std::string&) { return std::string("OK"); });
  std::ostringstream out, err;
  const int rc = run_ctl({"--direct", "--socket", dir.file("control.sock"), "--i2c", dir.file("i2c"), "status"}, out, err);
  assert_int_equal(rc, 4);
  assert_string_equal(err.str().c_str(), ("crawl6ctl --direct: crawl6d is running (" + dir.file("control.sock") +
                                          " answers); stop it first (systemctl stop crawl6) or use crawl6ctl "
                                          "without --direct\n")
                                             .c_str());
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(each_subcommand_sends_its_exact_protocol_line),
      cmocka_unit_test(confirmation_replies_print_their_text_or_ok),
      cmocka_unit_test(global_options_may_follow_the_subcommand),
      cmocka_unit_test(status_human_view_shows_state_gait_angles_loop_and_faults),
      cmocka_unit_test(status_human_view_shows_the_optional_keys_when_present),
      cmocka_unit_test(status_human_view_says_what_to_do_about_a_shutdown),
      cmocka_unit_test(status_human_view_shows_relaxed_servos_and_a_period_change),
      cmocka_unit_test(status_reply_missing_a_key_is_reported_naming_it),
      cmocka_unit_test(status_json_prints_the_daemons_line_unchanged),
      cmocka_unit_test(gaits_and_calib_show_have_tables),
      cmocka_unit_test(err_reply_exits_1_with_the_daemons_reason),
      cmocka_unit_test(silent_daemon_exits_3_after_the_timeout),
      cmocka_unit_test(socket_path_comes_from_the_environment_when_not_given),
      cmocka_unit_test(jog_in_microseconds_converts_with_the_servos_calibration),
      cmocka_unit_test(calib_check_swings_each_servo_about_its_start_one_at_a_time),
      cmocka_unit_test(calib_check_of_one_servo_with_a_smaller_swing),
      cmocka_unit_test(calib_check_stops_at_a_refused_move_and_sends_the_servo_back),
      cmocka_unit_test(calib_check_reports_a_servo_that_never_arrives),
      cmocka_unit_test(interactive_mode_jogs_with_arrow_keys_on_a_pty),
      cmocka_unit_test(drive_mode_sends_drive_lines_from_arrow_keys_on_a_pty),
      cmocka_unit_test(refuses_while_the_daemon_answers_on_its_socket),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
