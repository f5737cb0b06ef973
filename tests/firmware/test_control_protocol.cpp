// Control protocol: every command parses, every malformed or out-of-range line gets one ERR line.
#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/control_protocol.h"
#include "tests/support/cmocka_cpp.h"

using namespace crawl6::firmware::control;

namespace {

ProtocolLimits limits() {
  ProtocolLimits l;
  l.gaits = {{"crawl_fwd", "crawl forward", 20, 10, 40}, {"spin_ccw", "spin anticlockwise", 15, 8, 30}};
  for (int i = 0; i < kProtocolServos; ++i) {
    l.min_angle_deg[i] = -30;
    l.max_angle_deg[i] = 30;
  }
  l.min_angle_deg[4] = -45;
  l.max_angle_deg[4] = 15;
  l.max_jog_deg = 10;
  l.max_cycles = 1000;
  l.drive_max_speed_m_s = 0.003;
  l.drive_max_turn_deg_s = 0.5;
  return l;
}

Command ok(const std::string& line) {
  const ParseResult r = parse_command(line, limits());
  if (!r.ok) {
    print_error("\"%s\" rejected: %s\n", line.c_str(), r.error.c_str());
    fail();
  }
  return r.command;
}

void err(const std::string& line, const std::string& message) {
  const ParseResult r = parse_command(line, limits());
  if (r.ok || r.error != message) {
    print_error("\"%s\": expected \"%s\"\n     got %s \"%s\"\n", line.c_str(), message.c_str(),
                r.ok ? "ok" : "error", r.error.c_str());
    fail();
  }
}

void simple_commands_parse(void**) {
  const std::pair<const char*, CommandKind> cases[] = {
      {"status", CommandKind::status},     {"gaits", CommandKind::gaits},
      {"stop", CommandKind::stop},         {"stand", CommandKind::stand},
      {"off", CommandKind::off},           {"help", CommandKind::help},
      {"reset", CommandKind::reset},
      {"calib show", CommandKind::calib_show}, {"calib save", CommandKind::calib_save},
      {"calib load", CommandKind::calib_load}, {"  status\t\r", CommandKind::status},
  };
  for (const auto& [line, kind] : cases) assert_true(ok(line).kind == kind);
  assert_string_equal(command_name(CommandKind::calib_zero), "calib zero");
}

// drive V W: fractions as given, units converted to fractions of the limits' maxima.
void drive_takes_fractions_or_units(void**) {
  Command c = ok("drive 0.5 -1");
  assert_true(c.kind == CommandKind::drive);
  assert_true(c.drive_v == 0.5 && c.drive_w == -1.0);
  assert_false(c.period_s.has_value());
  assert_string_equal(c.drive_text.c_str(), "0.5 -1");
  c = ok("drive 0.0015m/s 0.25deg/s");
  assert_true(std::fabs(c.drive_v - 0.5) < 1e-12 && std::fabs(c.drive_w - 0.5) < 1e-12);
  c = ok("drive -3mm/s 0");
  assert_true(std::fabs(c.drive_v + 1.0) < 1e-12 && c.drive_w == 0.0);
  c = ok("drive 0.15cm/s -0.00436332313rad/s period 30");
  assert_true(std::fabs(c.drive_v - 0.5) < 1e-12 && std::fabs(c.drive_w + 0.5) < 1e-6);
  assert_true(c.period_s && *c.period_s == 30);
  c = ok("drive 0 0");
  assert_true(c.drive_v == 0 && c.drive_w == 0);
  assert_true(is_urgent_request("drive 0 0"));
}

void drive_errors_name_the_argument_and_range(void**) {
  err("drive", "drive: missing V (usage: drive V W [period S])");
  err("drive 0.5", "drive: missing W (usage: drive V W [period S])");
  err("drive 1.5 0", "drive: V 1.5 is outside [-1, 1] (fraction of the maximum)");
  err("drive 0 -2", "drive: W -2 is outside [-1, 1] (fraction of the maximum)");
  err("drive fast 0",
      "drive: V 'fast' is not a fraction of the maximum in [-1, 1] or a speed in mm/s, cm/s, m/s");
  err("drive 0 5km/h",
      "drive: W '5km/h' is not a fraction of the maximum in [-1, 1] or a turn rate in deg/s, rad/s");
  err("drive 0.01m/s 0", "drive: V 0.01m/s is outside [-0.003, 0.003] m/s (the fastest drive gait at its default period)");
  err("drive 0 1deg/s", "drive: W 1deg/s is outside [-0.5, 0.5] deg/s (the fastest drive gait at its default period)");
  err("drive 0 0 speed 3", "drive: unknown option 'speed' (usage: drive V W [period S])");
  err("drive 0 0 period -1", "drive: period -1 must be > 0 s");
  err("drive 0 0 period 20 period 30", "drive: period given twice");
  ProtocolLimits none = limits();
  none.drive_max_turn_deg_s = 0;
  const ParseResult r = parse_command("drive 0 0.1deg/s", none);
  assert_false(r.ok);
  assert_string_equal(r.error.c_str(), "drive: W 0.1deg/s: no drive gait of this build moves on that axis (only 0)");
}

void calib_trim_takes_a_bounded_angle(void**) {
  Command c = ok("calib trim -2.5");
  assert_true(c.kind == CommandKind::calib_trim && c.angle_deg == -2.5);
  err("calib trim 31", "calib trim: heading_trim_deg_per_cycle 31 is outside [-30, 30] deg per cycle");
  err("calib trim", "calib trim: missing DEG (usage: calib trim DEG)");
  err("calib trim 1 2", "calib trim: unexpected argument '2' (usage: calib trim DEG)");
}

void walk_takes_gait_period_and_cycles_in_any_order(void**) {
  Command c = ok("walk crawl_fwd");
  assert_true(c.kind == CommandKind::walk);
  assert_string_equal(c.gait.c_str(), "crawl_fwd");
  assert_false(c.period_s.has_value());
  assert_false(c.cycles.has_value());
  c = ok("walk spin_ccw cycles 3 period 12.5");
  assert_true(*c.period_s == 12.5);
  assert_int_equal(*c.cycles, 3);
  c = ok("walk crawl_fwd period 10");  // range ends are inclusive
  assert_true(*c.period_s == 10.0);
  ok("walk crawl_fwd period 40 cycles 1000");
}

void walk_errors_are_one_clear_line(void**) {
  err("walk crawl_fwd period 50", "walk: period 50 is outside [10, 40] s for gait crawl_fwd");
  err("walk spin_ccw period 7.5", "walk: period 7.5 is outside [8, 30] s for gait spin_ccw");
  err("walk", "walk: missing GAIT (usage: walk GAIT [period S] [cycles N])");
  err("walk fly", "walk: unknown gait 'fly' (known: crawl_fwd, spin_ccw)");
  err("walk crawl_fwd period", "walk: missing period (usage: walk GAIT [period S] [cycles N])");
  err("walk crawl_fwd period fast", "walk: period 'fast' is not a number");
  err("walk crawl_fwd period nan", "walk: period 'nan' is not a number");
  err("walk crawl_fwd period inf", "walk: period 'inf' is not a number");
  err("walk crawl_fwd period 0x14", "walk: period '0x14' is not a number");
  err("walk crawl_fwd period 1e999", "walk: period 1e999 is out of range (too large for a number)");
  err("walk crawl_fwd period 20 period 30", "walk: period given twice");
  err("walk crawl_fwd cycles 0", "walk: cycles 0 is outside [1, 1000]");
  err("walk crawl_fwd cycles 1001", "walk: cycles 1001 is outside [1, 1000]");
  err("walk crawl_fwd cycles -1", "walk: cycles '-1' is not a positive integer");
  err("walk crawl_fwd cycles 2.5", "walk: cycles '2.5' is not a positive integer");
  err("walk crawl_fwd cycles 99999999999999999999", "walk: cycles 99999999999999999999 is outside [1, 1000]");
  err("walk crawl_fwd cycles 2 cycles 3", "walk: cycles given twice");
  err("walk crawl_fwd speed 3", "walk: unknown option 'speed' (usage: walk GAIT [period S] [cycles N])");
}

void jog_and_set_check_servo_and_angle(void**) {
  Command c = ok("jog 3 -2.5");
  assert_true(c.kind == CommandKind::jog);
  assert_int_equal(c.servo, 3);
  assert_true(c.angle_deg == -2.5);
  c = ok("set 5 -45");
  assert_true(c.kind == CommandKind::set);
  assert_true(c.angle_deg == -45.0);
  c = ok("calib zero 6");
  assert_true(c.kind == CommandKind::calib_zero);
  assert_int_equal(c.servo, 6);

  err("jog 7 1", "jog: servo 7 is outside [1, 6]");
  err("jog 0 1", "jog: servo 0 is outside [1, 6]");
  err("jog x 1", "jog: servo 'x' is not an integer in [1, 6]");
  err("jog 1", "jog: missing DELTA_DEG (usage: jog SERVO DELTA_DEG)");
  err("jog 1 10.5", "jog: delta 10.5 is outside [-10, 10] deg");
  err("jog 1 2 3", "jog: unexpected argument '3' (usage: jog SERVO DELTA_DEG)");
  err("set 5 20", "set: angle 20 is outside [-45, 15] deg for servo 5");
  err("set 1 -30.01", "set: angle -30.01 is outside [-30, 30] deg for servo 1");
  err("set 2", "set: missing DEG (usage: set SERVO DEG)");
  err("calib zero", "calib zero: missing SERVO (usage: calib zero SERVO)");
  err("calib zero 9", "calib zero: servo 9 is outside [1, 6]");
  err("calib save now", "calib save: unexpected argument 'now' (usage: calib save)");
  err("calib", "calib: missing subcommand (usage: calib zero SERVO | calib trim DEG | calib show | calib save | calib load)");
  err("calib wipe", "calib: unknown subcommand 'wipe' (zero, trim, show, save, load)");
}

// The range of period depends on the gait being walked: the daemon checks it (test_daemon).
void period_relax_and_hold_parse_and_reject_one_line_each(void**) {
  Command c = ok("period 25.5");
  assert_true(c.kind == CommandKind::period);
  assert_true(*c.period_s == 25.5);
  c = ok("relax 4");
  assert_true(c.kind == CommandKind::relax);
  assert_int_equal(c.servo, 4);
  c = ok("hold 6");
  assert_true(c.kind == CommandKind::hold);
  assert_int_equal(c.servo, 6);

  err("period", "period: missing period (usage: period S)");
  err("period fast", "period: period 'fast' is not a number");
  err("period nan", "period: period 'nan' is not a number");
  err("period 0", "period: period 0 must be > 0 s");
  err("period -20", "period: period -20 must be > 0 s");
  err("period 20 30", "period: unexpected argument '30' (usage: period S)");
  err("relax", "relax: missing SERVO (usage: relax SERVO)");
  err("relax 7", "relax: servo 7 is outside [1, 6]");
  err("relax all", "relax: servo 'all' is not an integer in [1, 6]");
  err("relax 1 2", "relax: unexpected argument '2' (usage: relax SERVO)");
  err("hold 0", "hold: servo 0 is outside [1, 6]");
  err("hold", "hold: missing SERVO (usage: hold SERVO)");
}

// A value just past a bound, or with more digits than a double shows, is reported as typed:
// "period 40.0000001 is outside [10, 40]", never "period 40 is outside [10, 40]" or "not a number".
void long_and_near_bound_numbers_are_reported_as_typed(void**) {
  err("walk crawl_fwd period 40.0000001", "walk: period 40.0000001 is outside [10, 40] s for gait crawl_fwd");
  err("walk crawl_fwd period 9.99999999999", "walk: period 9.99999999999 is outside [10, 40] s for gait crawl_fwd");
  err("walk crawl_fwd period 123456789012345678901234567890123",
      "walk: period 123456789012345678901234567890123 is outside [10, 40] s for gait crawl_fwd");
  err("jog 1 10.0000000001", "jog: delta 10.0000000001 is outside [-10, 10] deg");
  err("set 1 30.00000001", "set: angle 30.00000001 is outside [-30, 30] deg for servo 1");
  err("period -0.0000000000000000000000000000001",
      "period: period -0.0000000000000000000000000000001 must be > 0 s");
  err("set 1 -1e400", "set: DEG -1e400 is out of range (too large for a number)");
  err("jog 99999999999999999999 1", "jog: servo 99999999999999999999 is outside [1, 6]");
  // Long spellings of valid values are values.
  assert_true(ok("jog 1 0.0000000000000000000000000000000001").angle_deg > 0);
  assert_int_equal(ok("jog 00000000000000000001 1").servo, 1);
  // A token past the 40 characters a message shows is cut, not mistaken for junk.
  err("walk crawl_fwd period 1" + std::string(60, '0'),
      "walk: period 1" + std::string(39, '0') + "... is outside [10, 40] s for gait crawl_fwd");
}

void junk_lines_are_rejected(void**) {
  err("", "empty request (try help)");
  err("   \t ", "empty request (try help)");
  err("fly", "unknown command 'fly' (try help)");
  err("STATUS", "unknown command 'STATUS' (try help)");
  err("stop now", "stop: unexpected argument 'now' (usage: stop)");
  err("status\x01", "request contains byte 0x01 at column 7 (printable ASCII only)");
  err("st\xc3\xa4tus", "request contains byte 0xc3 at column 3 (printable ASCII only)");
  err(std::string("sta\0tus", 7), "request contains byte 0x00 at column 4 (printable ASCII only)");
  err("status\r\r", "request contains byte 0x0d at column 7 (printable ASCII only)");
  err(std::string(60, 'x'), "unknown command '" + std::string(40, 'x') + "...' (try help)");
}

// Records what reached the handler, so tests can prove a rejected line executes nothing.
struct RecordingHandler : CommandHandler {
  std::vector<Command> executed;
  Reply next{true, ""};
  ProtocolLimits limits() override { return ::limits(); }
  Reply execute(const Command& c) override {
    executed.push_back(c);
    return next;
  }
};

void handle_request_formats_ok_and_err(void**) {
  RecordingHandler h;
  assert_string_equal(handle_request("walk crawl_fwd period 50", h).c_str(),
                      "ERR walk: period 50 is outside [10, 40] s for gait crawl_fwd");
  assert_true(h.executed.empty());
  assert_string_equal(handle_request("stop", h).c_str(), "OK");
  h.next = {true, "walking crawl_fwd"};
  assert_string_equal(handle_request("walk crawl_fwd", h).c_str(), "OK walking crawl_fwd");
  h.next = {false, "robot is off; send stand first\nsecond line"};
  assert_string_equal(handle_request("walk crawl_fwd", h).c_str(), "ERR walk: robot is off; send stand first second line");
  assert_int_equal(h.executed.size(), 3);
  // help and gaits never reach the handler.
  const std::string help = handle_request("help", h);
  assert_true(help.rfind("OK commands: status | gaits | walk GAIT [period S] [cycles N]", 0) == 0);
  assert_true(help.find(" | period S | relax SERVO | hold SERVO | ") != std::string::npos);
  const std::string gaits = handle_request("gaits", h);
  assert_true(gaits.rfind("OK ", 0) == 0);
  const auto j = nlohmann::json::parse(gaits.substr(3));
  assert_string_equal(j["gaits"][1]["name"].get<std::string>().c_str(), "spin_ccw");
  assert_true(j["gaits"][0]["max_period_s"].get<double>() == 40.0);
  assert_int_equal(h.executed.size(), 3);
  assert_string_equal(line_too_long_reply(256).c_str(), "ERR request longer than 256 bytes (discarded)");
}

void status_is_one_json_line_with_every_field(void**) {
  StatusSnapshot s;
  s.state = "walking";
  s.gait = "crawl_fwd";
  s.period_s = 20;
  s.phase = 0.25;
  s.cycle = 3;
  s.cycles_target = 5;
  s.commanded_deg = {1, 2, 3, 4, 5, 6};
  s.relaxed = {false, false, true, false, false, false};
  s.period_target_s = 30;
  s.outputs_on = true;
  s.stage = "cycle";
  s.next_gait = "spin_ccw";
  s.bus_failures = 4;
  s.loop = {50, 12.5, 80, 400, true, 30, 60, 90, 1000, 2};
  s.faults = {"i2c: nack \"x\"\n", "bad \xff utf8"};
  const std::string text = format_status_json(s);
  assert_true(text.find('\n') == std::string::npos);
  const auto j = nlohmann::json::parse(text);
  assert_string_equal(j["state"].get<std::string>().c_str(), "walking");
  assert_true(j["phase"].get<double>() == 0.25);
  assert_int_equal(j["cycle"].get<int>(), 3);
  assert_int_equal(j["cycles_target"].get<int>(), 5);
  assert_true(j["commanded_deg"][5].get<double>() == 6.0);
  assert_true(j["relaxed"][2].get<bool>() && !j["relaxed"][1].get<bool>());
  assert_true(j["period_s"].get<double>() == 20.0 && j["period_target_s"].get<double>() == 30.0);
  assert_true(j["loop"]["period_error_p99_us"].get<double>() == 80.0);
  assert_int_equal(j["loop"]["overruns"].get<int>(), 2);
  assert_true(j["loop"]["compute_p99_us"].get<double>() == 60.0);
  assert_string_equal(j["stage"].get<std::string>().c_str(), "cycle");
  assert_string_equal(j["next_gait"].get<std::string>().c_str(), "spin_ccw");
  assert_int_equal(j["bus_failures"].get<int>(), 4);
  assert_false(j["estop_active"].get<bool>());
  assert_int_equal(j["faults"].size(), 2);
  assert_true(j["outputs_on"].get<bool>());
  s.cycles_target.reset();
  s.loop.compute_measured = false;
  const auto k = nlohmann::json::parse(format_status_json(s));
  assert_true(k["cycles_target"].is_null());
  assert_false(k["loop"].contains("compute_p50_us"));
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(simple_commands_parse),
      cmocka_unit_test(walk_takes_gait_period_and_cycles_in_any_order),
      cmocka_unit_test(walk_errors_are_one_clear_line),
      cmocka_unit_test(jog_and_set_check_servo_and_angle),
      cmocka_unit_test(period_relax_and_hold_parse_and_reject_one_line_each),
      cmocka_unit_test(long_and_near_bound_numbers_are_reported_as_typed),
      cmocka_unit_test(junk_lines_are_rejected),
      cmocka_unit_test(drive_takes_fractions_or_units),
      cmocka_unit_test(drive_errors_name_the_argument_and_range),
      cmocka_unit_test(calib_trim_takes_a_bounded_angle),
      cmocka_unit_test(handle_request_formats_ok_and_err),
      cmocka_unit_test(status_is_one_json_line_with_every_field),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
