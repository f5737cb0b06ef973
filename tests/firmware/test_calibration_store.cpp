// Calibration file: exact round trip, one clear error per bad key, atomic save under injected faults.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/calibration_store.h"
#include "gait/robot_description.h"
#include "tests/firmware/io_test_support.h"

using namespace crawl6::firmware;

// Fault injection through -Wl,--wrap: the store's write/fsync/rename calls land here.
extern "C" {
ssize_t __real_write(int fd, const void* buf, size_t n);
int __real_fsync(int fd);
int __real_rename(const char* from, const char* to);

static int g_fail_write_after_bytes = -1;  // >= 0: write that many bytes, then ENOSPC
static int g_fail_fsync_call = -1;         // fail the n-th fsync (0 = first) with EIO
static int g_fsync_calls = 0;
static bool g_fail_rename = false;

ssize_t __wrap_write(int fd, const void* buf, size_t n) {
  if (g_fail_write_after_bytes >= 0) {
    if (g_fail_write_after_bytes == 0) {
      errno = ENOSPC;
      return -1;
    }
    const size_t part = n < static_cast<size_t>(g_fail_write_after_bytes) ? n : g_fail_write_after_bytes;
    g_fail_write_after_bytes -= static_cast<int>(part);
    return __real_write(fd, buf, part);
  }
  return __real_write(fd, buf, n);
}
int __wrap_fsync(int fd) {
  if (g_fsync_calls++ == g_fail_fsync_call) {
    errno = EIO;
    return -1;
  }
  return __real_fsync(fd);
}
int __wrap_rename(const char* from, const char* to) {
  if (g_fail_rename) {
    errno = EXDEV;
    return -1;
  }
  return __real_rename(from, to);
}
}

namespace {

const char* kFile = "/var/lib/crawl6/calibration.toml";

using io_test::slurp;
using io_test::source_dir;
using io_test::TempDir;

void spit(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// No temp file of this process left beside `path` (named as calibration_store.h documents).
// Checked by name, not readdir: 32-bit readdir under qemu-arm fails on ext4's 64-bit offsets.
bool no_temp_left(const std::string& dir, const std::string& name) {
  return access((dir + "/." + name + ".tmp-" + std::to_string(getpid())).c_str(), F_OK) != 0 && errno == ENOENT;
}

CalibrationSet awkward_set() {
  CalibrationSet s = default_calibration();
  s.servos[2].zero_pulse_us = 1480.1234567890123;
  s.servos[2].us_per_rad = 0.1 + 0.2 + 600;  // not exactly representable in short decimal
  s.servos[4].direction = -1;
  s.servos[4].channel = 12;
  s.servos[5].min_angle_rad = -0.785398163397448;
  s.heading_trim_deg_per_cycle = 0.1 + 0.2 + 2;
  return s;
}

bool same(const CalibrationSet& a, const CalibrationSet& b) {
  for (int i = 0; i < kCalibratedServos; ++i) {
    const ServoCalibration &x = a.servos[i], &y = b.servos[i];
    if (x.servo != y.servo || x.channel != y.channel || x.direction != y.direction ||
        x.zero_pulse_us != y.zero_pulse_us || x.us_per_rad != y.us_per_rad || x.min_pulse_us != y.min_pulse_us ||
        x.max_pulse_us != y.max_pulse_us || x.min_angle_rad != y.min_angle_rad || x.max_angle_rad != y.max_angle_rad) {
      return false;
    }
  }
  return a.heading_trim_deg_per_cycle == b.heading_trim_deg_per_cycle;
}

void parse(const std::string& text) { parse_calibration(text, kFile); }
void expect_error(const std::string& text, const std::string& message) {
  io_test::expect_config_error(parse, text, message);
}

// Replaces `key = ...` of the n-th [[servo]] table in the formatted default set.
std::string with_line(int servo_table, const std::string& key, const std::string& replacement) {
  std::string t = format_calibration(default_calibration());
  std::size_t pos = 0;
  for (int i = 0; i <= servo_table; ++i) pos = t.find("[[servo]]", pos) + 1;
  const std::size_t k = t.find("\n" + key + " = ", pos) + 1;
  const std::size_t e = t.find('\n', k);
  return t.replace(k, e - k, replacement);
}

void format_then_parse_is_bit_exact(void**) {
  const CalibrationSet s = awkward_set();
  assert_true(same(parse_calibration(format_calibration(s), "x"), s));
  const std::string json = calibration_json(s);
  assert_true(json.find("\"channel\":12") != std::string::npos);
}

// The heading trim: optional (older files have none: 0), bounded, one named error.
void heading_trim_is_optional_bounded_and_named(void**) {
  std::string t = format_calibration(default_calibration());
  const std::size_t k = t.find("heading_trim_deg_per_cycle = ");
  assert_true(k != std::string::npos);
  const std::size_t e = t.find('\n', k);
  const std::string without = std::string(t).erase(k, e - k + 1);
  assert_true(parse_calibration(without, "x").heading_trim_deg_per_cycle == 0.0);
  const std::string with = std::string(without).insert(k, "heading_trim_deg_per_cycle = -2.5\n");
  assert_true(parse_calibration(with, "x").heading_trim_deg_per_cycle == -2.5);
  expect_error(std::string(without).insert(k, "heading_trim_deg_per_cycle = 31\n"),
               std::string(kFile) + ": heading_trim_deg_per_cycle: 31 is outside [-30, 30]");
  expect_error(std::string(without).insert(k, "heading_trim_deg_per_cycle = \"left\"\n"),
               std::string(kFile) + ": heading_trim_deg_per_cycle: expected a number in [-30, 30], got string");
  std::string why;
  assert_true(validate_heading_trim(-30, &why));
  assert_false(validate_heading_trim(30.5, &why));
  assert_string_equal(why.c_str(), "heading_trim_deg_per_cycle: 30.5 is outside [-30, 30] deg per cycle");
  assert_false(validate_heading_trim(NAN, &why));
  CalibrationSet bad = default_calibration();
  bad.heading_trim_deg_per_cycle = 45;
  TempDir d;
  assert_false(save_calibration(d.path() + "/c.toml", bad, &why));
  assert_true(why.find("heading_trim_deg_per_cycle") != std::string::npos);
  assert_true(calibration_json(awkward_set()).find("\"heading_trim_deg_per_cycle\":2.3") != std::string::npos);
}

void servos_may_come_in_any_order(void**) {
  std::string t = format_calibration(default_calibration());
  // Move the first table to the end.
  const std::size_t a = t.find("[[servo]]"), b = t.find("[[servo]]", a + 1);
  t = t.substr(0, a) + t.substr(b) + "\n" + t.substr(a, b - a);
  const CalibrationSet s = parse_calibration(t, "x");
  assert_int_equal(s.servos[0].servo, 1);
  assert_int_equal(s.servos[0].channel, 0);
}

void bad_files_name_file_table_and_key(void**) {
  const std::string f = kFile;
  expect_error("", f + ": servo: missing: need one [[servo]] table for each servo 1..6");
  expect_error("servo = 3\n", f + ": servo: must be an array of tables ([[servo]])");
  std::string five = format_calibration(default_calibration());
  five = five.substr(0, five.rfind("[[servo]]"));
  expect_error(five, f + ": servo: has 5 tables, need exactly 6 (servos 1..6)");
  expect_error(with_line(1, "servo", "servo = 1"), f + ": servo[1].servo: 1 appears twice");
  expect_error(with_line(1, "servo", "servo = 7"), f + ": servo[1].servo: 7 is outside [1, 6]");
  expect_error(with_line(3, "channel", "channel = 0"), f + ": servo[3].channel: 0 is already used by servo 1");
  expect_error(with_line(3, "channel", "channel = 16"), f + ": servo[3].channel: 16 is outside [0, 15]");
  expect_error(with_line(2, "direction", "direction = 0"), f + ": servo[2].direction: 0 is not allowed (must be +1 or -1)");
  expect_error(with_line(2, "zero_pulse_us", "zero_pulse_us = \"1500\""),
               f + ": servo[2].zero_pulse_us: expected a number in [-1.79769313486e+308, 1.79769313486e+308], got string");
  expect_error(with_line(2, "zero_pulse_us", "zero_pulse = 1500"), f + ": servo[2].zero_pulse_us: missing (required number)");
  expect_error(with_line(2, "zero_pulse_us", "zero_pulse_us = inf"), f + ": servo[2].zero_pulse_us: inf is not a finite number");
  expect_error(with_line(0, "servo", "servo = 1\ntrim = 3"), f + ": servo[0].trim: unknown key (line 8)");
  expect_error("version = 2\n" + format_calibration(default_calibration()), f + ": version: unknown key (line 1)");
  // Cross-field consistency comes from servo_map's validate(), prefixed with the file.
  expect_error(with_line(2, "min_pulse_us", "min_pulse_us = 2600"),
               f + ": servo 3: min_pulse_us (2600) must be < max_pulse_us (2100)");
}

// The shipped file loads, equals the built-in default, and never allows more travel than the
// robot description.
void shipped_calibration_is_the_default_and_inside_the_robot_joint_limits(void**) {
  const CalibrationSet s = load_calibration(source_dir() + "/firmware/etc/calibration.toml");
  assert_true(same(s, default_calibration()));
  const auto robot = crawl6::gait::load_robot_description(source_dir() + "/gait/robots/reference.json");
  for (int i = 0; i < kCalibratedServos; ++i) {
    assert_true(s.servos[i].min_angle_rad >= robot.servos[i].min_angle_rad - 1e-9);
    assert_true(s.servos[i].max_angle_rad <= robot.servos[i].max_angle_rad + 1e-9);
  }
}

void save_replaces_the_file_and_leaves_no_temp(void**) {
  TempDir d;
  const std::string path = d.path() + "/calibration.toml";
  spit(path, "old");
  std::string why;
  assert_true(save_calibration(path, awkward_set(), &why));
  assert_true(same(load_calibration(path), awkward_set()));
  assert_true(no_temp_left(d.path(), "calibration.toml"));
}

// A pid that no process has now: a child that exited and was reaped.
long dead_pid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  waitpid(pid, nullptr, 0);
  return pid;
}

bool exists(const std::string& path) { return access(path.c_str(), F_OK) == 0; }

// A save killed by kill -9 leaves its temp file; the next save (and crawl6d's start) removes
// it, but not the temp file of a process that is still running (its save may be under way).
void temp_files_of_dead_savers_are_removed(void**) {
  TempDir d;
  const std::string path = d.path() + "/calibration.toml";
  const std::string dead = d.path() + "/.calibration.toml.tmp-" + std::to_string(dead_pid());
  const std::string live = d.path() + "/.calibration.toml.tmp-" + std::to_string(getppid());
  const std::string other = d.path() + "/.calibration.toml.tmp-x1";
  for (const std::string& f : {dead, live, other}) spit(f, "partial");
  std::string why;
  assert_true(save_calibration(path, awkward_set(), &why));
  assert_false(exists(dead));
  assert_true(exists(live) && exists(other));
  assert_true(no_temp_left(d.path(), "calibration.toml"));

  spit(dead, "partial");
  const std::vector<std::string> removed = remove_stale_temp_files(path, &why);
  assert_int_equal(removed.size(), 1);
  assert_string_equal(removed[0].c_str(), dead.c_str());
  assert_true(exists(path) && exists(live));
}

// A FIFO as the calibration file would block crawl6d's start-up, /dev/zero would never end.
void the_calibration_file_must_be_a_regular_file(void**) {
  TempDir d;
  const std::string fifo = d.path() + "/calibration.toml";
  assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& f : {fifo, std::string("/dev/zero")}) {
    try {
      load_calibration(f);
      fail();
    } catch (const ConfigError& e) {
      assert_true(std::string(e.what()).rfind(f + ": is a ", 0) == 0);
      assert_true(std::strstr(e.what(), ", not a regular file") != nullptr);
    }
  }
}

// Every failure: false, a reason naming the step, the old file byte for byte, no temp file.
void check_failed_save(const char* expect_in_why, const CalibrationSet& set = awkward_set()) {
  TempDir d;
  const std::string path = d.path() + "/calibration.toml";
  const std::string old = format_calibration(default_calibration());
  spit(path, old);
  std::string why;
  g_fsync_calls = 0;
  const bool ok = save_calibration(path, set, &why);
  g_fail_write_after_bytes = -1;
  g_fail_fsync_call = -1;
  g_fail_rename = false;
  assert_false(ok);
  if (why.find(expect_in_why) == std::string::npos) {
    print_error("why = \"%s\", expected to contain \"%s\"\n", why.c_str(), expect_in_why);
    fail();
  }
  assert_string_equal(slurp(path).c_str(), old.c_str());
  assert_true(no_temp_left(d.path(), "calibration.toml"));
}

void failed_write_keeps_the_old_file(void**) {
  g_fail_write_after_bytes = 100;  // short write first, then ENOSPC
  check_failed_save("cannot write");
  g_fail_write_after_bytes = 0;
  check_failed_save("No space left on device");
}

void failed_fsync_keeps_the_old_file(void**) {
  g_fail_fsync_call = 0;
  check_failed_save("cannot fsync");
}

void failed_rename_keeps_the_old_file(void**) {
  g_fail_rename = true;
  check_failed_save("cannot rename");
}

void invalid_set_is_never_written(void**) {
  CalibrationSet bad = default_calibration();
  bad.servos[1].max_pulse_us = 3000;
  check_failed_save("refusing to save invalid calibration", bad);
  TempDir d;
  std::string why;
  assert_false(save_calibration(d.path() + "/c.toml", bad, &why));
  assert_int_equal(access((d.path() + "/c.toml").c_str(), F_OK), -1);
  assert_true(no_temp_left(d.path(), "c.toml"));
}

void save_into_a_missing_directory_says_which(void**) {
  std::string why;
  assert_false(save_calibration("/nonexistent-dir/calibration.toml", default_calibration(), &why));
  assert_true(why.rfind("cannot create /nonexistent-dir/.calibration.toml.tmp-", 0) == 0);
}

void directory_fsync_failure_is_reported_after_the_rename(void**) {
  TempDir d;
  const std::string path = d.path() + "/calibration.toml";
  std::string why;
  g_fsync_calls = 0;
  g_fail_fsync_call = 1;  // the file fsync passes, the directory fsync fails
  const bool ok = save_calibration(path, awkward_set(), &why);
  g_fail_fsync_call = -1;
  assert_false(ok);
  assert_true(why.find("saved, but cannot fsync directory") != std::string::npos);
  assert_true(same(load_calibration(path), awkward_set()));
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(format_then_parse_is_bit_exact),
      cmocka_unit_test(servos_may_come_in_any_order),
      cmocka_unit_test(heading_trim_is_optional_bounded_and_named),
      cmocka_unit_test(bad_files_name_file_table_and_key),
      cmocka_unit_test(shipped_calibration_is_the_default_and_inside_the_robot_joint_limits),
      cmocka_unit_test(save_replaces_the_file_and_leaves_no_temp),
      cmocka_unit_test(failed_write_keeps_the_old_file),
      cmocka_unit_test(failed_fsync_keeps_the_old_file),
      cmocka_unit_test(failed_rename_keeps_the_old_file),
      cmocka_unit_test(invalid_set_is_never_written),
      cmocka_unit_test(save_into_a_missing_directory_says_which),
      cmocka_unit_test(directory_fsync_failure_is_reported_after_the_rename),
      cmocka_unit_test(temp_files_of_dead_savers_are_removed),
      cmocka_unit_test(the_calibration_file_must_be_a_regular_file),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
