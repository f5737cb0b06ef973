// crawl6ctl --direct: subcommands on the register-level PCA9685 fake, state kept in the chip
// between invocations, calibration saved, and the refusals (daemon up, bus locked, no device).
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/calibration_store.h"
#include "firmware/servo_map.h"
#include "hal/sim/manual_clock.h"
#include "hal/sim/pca9685_fake.h"
#include "hal/sim/sim_i2c_bus.h"
#include "tests/support/cmocka_cpp.h"
#include "tests/tools/direct_harness.h"
#include "tests/tools/fake_daemon.h"
#include "tools/ctl/ctl_direct.h"
#include "units/units.h"

using crawl6::ctl::CtlEnv;
using crawl6::ctl::DirectExecutor;
using crawl6::ctl::DirectOptions;
using crawl6::ctl::run_ctl;
using crawl6::test::DirectHarness;
using crawl6::test::FakeDaemon;
using crawl6::test::TempDir;
namespace sim = crawl6::hal::sim;

using crawl6::test::assert_contains;

namespace {

using crawl6::units::kPi;

}  // namespace

static void set_outputs_the_calibrated_pulse_on_the_servos_channel(void**) {
  DirectHarness b;
  const auto r = b.ctl({"set", "3", "10"});
  if (r.rc != 0) fail_msg("rc %d: %s", r.rc, r.err.c_str());
  assert_false(b.chip.sleeping());
  assert_near(b.chip.pulse_us(2), b.expected_pulse_us(3, 10), 1e-9);
  assert_near(b.chip.pulse_us(2), 1500 + 636.62 * 10 * kPi / 180, b.chip.period_us() / 4096);
  assert_true(b.chip.full_off(0));  // servo 1 untouched: still limp
  assert_contains(r.out, "servo 3 at ");
  assert_contains(r.out, "channel 2");
}

static void a_later_invocation_keeps_the_other_servos_and_jogs_from_the_chip_state(void**) {
  DirectHarness b;
  assert_int_equal(b.ctl({"set", "1", "5"}).rc, 0);
  assert_int_equal(b.ctl({"set", "3", "10"}).rc, 0);
  const double servo1_us = b.chip.pulse_us(0);
  const auto r = b.ctl({"jog", "3", "-4"});
  if (r.rc != 0) fail_msg("rc %d: %s", r.rc, r.err.c_str());
  assert_near(b.chip.pulse_us(0), servo1_us, 1e-9);  // restored after the re-init
  // 10 deg quantised, read back, minus 4 deg, quantised again: within one count of 6 deg.
  assert_near(b.chip.pulse_us(2), b.expected_pulse_us(3, 6), b.chip.period_us() / 4096 + 1e-9);
  const auto st = b.ctl({"status"});
  assert_contains(st.out, "state      direct, limp servos: 2 4 5 6");
  assert_contains(st.out, "outputs    on");
}

static void jog_in_microseconds_moves_the_pulse_by_that_much(void**) {
  DirectHarness b;
  assert_int_equal(b.ctl({"set", "4", "0"}).rc, 0);
  const double before = b.chip.pulse_us(3);
  const auto r = b.ctl({"jog", "4", "--us", "20"});
  if (r.rc != 0) fail_msg("rc %d: %s", r.rc, r.err.c_str());
  // 20 us lands on the nearest 12-bit count (4.88 us at 50 Hz).
  assert_near(b.chip.pulse_us(3) - before, 20, b.chip.period_us() / 4096 / 2 + 1e-9);
}

static void jog_of_a_limp_servo_is_refused_with_what_to_do(void**) {
  DirectHarness b;
  const auto r = b.ctl({"jog", "1", "1"});
  assert_int_equal(r.rc, 1);
  assert_string_equal(r.err.c_str(), "crawl6ctl: jog: servo 1 is limp (full off); give it a pulse first: set 1 0\n");
}

static void jog_beyond_the_joint_limit_is_refused_and_changes_nothing(void**) {
  DirectHarness b;
  assert_int_equal(b.ctl({"set", "2", "28"}).rc, 0);
  const double before = b.chip.pulse_us(1);
  const auto r = b.ctl({"jog", "2", "5"});
  assert_int_equal(r.rc, 1);
  assert_contains(r.err, "jog: servo 2 would go to 32.9");
  assert_contains(r.err, "outside [-30, 30] deg");
  assert_near(b.chip.pulse_us(1), before, 1e-9);
}

static void calib_zero_saves_the_present_pulse_to_the_file_at_once(void**) {
  DirectHarness b;
  assert_int_equal(b.ctl({"set", "2", "5"}).rc, 0);
  const double pulse = b.chip.pulse_us(1);
  const auto r = b.ctl({"calib", "zero", "2"});
  if (r.rc != 0) fail_msg("rc %d: %s", r.rc, r.err.c_str());
  assert_contains(r.out, "saved to " + b.calibration);
  const auto saved = crawl6::firmware::load_calibration(b.calibration);
  assert_near(saved.servos[1].zero_pulse_us, pulse, 1e-9);
  assert_near(saved.servos[0].zero_pulse_us, 1500, 0);  // the others keep their defaults
  // The next invocation loads the file: servo 2 now reads as 0 deg.
  const auto st = b.ctl({"status", "--json"});
  assert_contains(st.out, "\"commanded_deg\":[0.0,0.0,");
  const auto show = b.ctl({"calib", "show"});
  char zero[32];
  std::snprintf(zero, sizeof zero, "%.1f", pulse);
  assert_contains(show.out, std::string("2     1  +1  ") + zero);
}

static void off_drives_every_output_full_off(void**) {
  DirectHarness b;
  assert_int_equal(b.ctl({"set", "1", "0"}).rc, 0);
  assert_int_equal(b.ctl({"set", "6", "-10"}).rc, 0);
  const auto r = b.ctl({"off"});
  assert_int_equal(r.rc, 0);
  assert_string_equal(r.out.c_str(), "all outputs full off\n");
  for (unsigned ch = 0; ch < 16; ++ch) assert_true(b.chip.full_off(ch));
  assert_contains(b.ctl({"status"}).out, "limp servos: 1 2 3 4 5 6");
}

static void gait_commands_need_the_daemon(void**) {
  DirectHarness b;
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"walk", "crawl_forward"}, {"stop"}, {"stand"}, {"gaits"}, {"period", "20"}, {"hold", "2"}}) {
    const auto r = b.ctl(args);
    assert_int_equal(r.rc, 1);
    assert_contains(r.err, "needs crawl6d (--direct only does status, set, jog, relax, off and calib)");
  }
}

static void relax_turns_one_channel_full_off_and_leaves_the_others(void**) {
  DirectHarness b;
  assert_int_equal(b.ctl({"set", "1", "5"}).rc, 0);
  assert_int_equal(b.ctl({"set", "2", "-5"}).rc, 0);
  const std::uint16_t before1 = b.chip.off_count(0);
  const auto r = b.ctl({"relax", "2"});
  assert_int_equal(r.rc, 0);
  assert_contains(r.out, "servo 2 relaxed (channel 1 full off");
  assert_true(b.chip.full_off(1));
  assert_false(b.chip.full_off(0));
  assert_int_equal(b.chip.off_count(0), before1);
  assert_contains(b.ctl({"status"}).out, "limp servos: 2 3 4 5 6");
}

static void chip_not_left_by_us_starts_all_off_at_our_prescale(void**) {
  DirectHarness b;  // power-on state: asleep, prescale 30
  const auto r = b.ctl({"status"});
  assert_int_equal(r.rc, 0);
  assert_int_equal(b.chip.prescale(), 121);  // 25 MHz / (4096 * 50 Hz) - 1
  for (unsigned ch = 0; ch < 16; ++ch) assert_true(b.chip.full_off(ch));
  assert_int_equal(b.chip.early_restarts(), 0);
}

static void silent_bus_is_a_hardware_error_exit_4(void**) {
  DirectHarness b;
  b.bus.fail_always();
  const auto r = b.ctl({"status"});
  assert_int_equal(r.rc, 4);
  assert_string_equal(r.err.c_str(),
                      "crawl6ctl --direct: no PCA9685 answers at address 0x40 (is the Servo pHAT seated and powered?)\n");
}

static void invalid_calibration_file_is_refused_naming_it(void**) {
  DirectHarness b;
  std::ofstream(b.calibration) << "[[servo]]\nservo = 1\n";
  const auto r = b.ctl({"status"});
  assert_int_equal(r.rc, 4);
  assert_contains(r.err, b.calibration);
}

static void refuses_while_another_process_holds_the_bus_lock(void**) {
  TempDir dir;
  const std::string dev = dir.file("i2c-2");
  std::ofstream(dev) << "";
  const int holder = ::open(dev.c_str(), O_RDONLY);
  assert_int_equal(::flock(holder, LOCK_EX), 0);
  std::ostringstream out, err;
  const int rc = run_ctl({"--direct", "--socket", dir.file("none.sock"), "--i2c", dev, "off"}, out, err);
  ::close(holder);
  assert_int_equal(rc, 4);
  assert_contains(err.str(), dev + " is locked by another process (crawl6d or another crawl6ctl --direct)");
}

static void missing_or_wrong_i2c_device_is_named(void**) {
  TempDir dir;
  std::ostringstream out, err;
  int rc = run_ctl({"--direct", "--socket", dir.file("none.sock"), "--i2c", dir.file("i2c-9"), "off"}, out, err);
  assert_int_equal(rc, 4);
  assert_contains(err.str(), "no I2C device " + dir.file("i2c-9"));
  // A file that is not an I2C adapter gets through the lock and fails in LinuxI2cBus::open.
  const std::string not_adapter = dir.file("plain");
  std::ofstream(not_adapter) << "";
  std::ostringstream out2, err2;
  rc = run_ctl({"--direct", "--socket", dir.file("none.sock"), "--i2c", not_adapter, "--calibration",
                dir.file("cal.toml"), "--config", dir.file("none.toml"), "off"},
               out2, err2);
  assert_int_equal(rc, 4);
  assert_contains(err2.str(), dir.file("none.toml"));  // --config given but missing: named
  std::ostringstream out3, err3;
  rc = run_ctl({"--direct", "--socket", dir.file("none.sock"), "--i2c", not_adapter, "--calibration",
                dir.file("cal.toml"), "off"},
               out3, err3);
  assert_int_equal(rc, 4);
  assert_contains(err3.str(), not_adapter);
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(set_outputs_the_calibrated_pulse_on_the_servos_channel),
      cmocka_unit_test(a_later_invocation_keeps_the_other_servos_and_jogs_from_the_chip_state),
      cmocka_unit_test(jog_in_microseconds_moves_the_pulse_by_that_much),
      cmocka_unit_test(jog_of_a_limp_servo_is_refused_with_what_to_do),
      cmocka_unit_test(jog_beyond_the_joint_limit_is_refused_and_changes_nothing),
      cmocka_unit_test(calib_zero_saves_the_present_pulse_to_the_file_at_once),
      cmocka_unit_test(off_drives_every_output_full_off),
      cmocka_unit_test(gait_commands_need_the_daemon),
      cmocka_unit_test(relax_turns_one_channel_full_off_and_leaves_the_others),
      cmocka_unit_test(chip_not_left_by_us_starts_all_off_at_our_prescale),
      cmocka_unit_test(silent_bus_is_a_hardware_error_exit_4),
      cmocka_unit_test(invalid_calibration_file_is_refused_naming_it),
      cmocka_unit_test(refuses_while_another_process_holds_the_bus_lock),
      cmocka_unit_test(missing_or_wrong_i2c_device_is_named),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
