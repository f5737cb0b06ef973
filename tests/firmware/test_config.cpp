// crawl6d.toml loader: defaults, the shipped file, and one clear error for every bad key.
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "firmware/config.h"
#include "firmware/control_socket.h"
#include "firmware/core_config.h"
#include "gait/robot_description.h"
#include "tests/firmware/io_test_support.h"

using namespace crawl6::firmware;

namespace {

const char* kFile = "/etc/crawl6/crawl6d.toml";
const std::string kRobot = "[robot]\ndescription_hash = \"0123456789abcdef\"\n";

using io_test::source_dir;

void parse(const std::string& text) { parse_daemon_config(text, kFile); }
std::string error_of(const std::string& text) { return io_test::config_error_of(parse, text); }
void expect_error(const std::string& text, const std::string& message) {
  io_test::expect_config_error(parse, text, message);
}

void only_the_robot_hash_is_required(void**) {
  const DaemonConfig c = parse_daemon_config(kRobot, kFile);
  assert_string_equal(c.i2c.device.c_str(), "/dev/i2c-2");
  assert_int_equal(c.i2c.address, 0x40);
  assert_true(c.pwm.freq_hz == 50.0);
  assert_true(c.loop.rate_hz == 50.0);
  assert_true(c.motion.deadband_deg == 0.5);
  assert_true(c.motion.deadband_steps == crawl6::firmware::DeadbandSteps::independent);
  assert_false(c.estop.enabled);
  assert_true(c.estop.active_low);          // e-stop input defaults to active-low
  assert_false(c.power_enable.active_low);  // outputs to active-high
  assert_string_equal(c.control.socket_path.c_str(), "/run/crawl6/control.sock");
  assert_string_equal(c.robot.description_hash.c_str(), "0123456789abcdef");
  expect_error("", std::string(kFile) + ": robot.description_hash: missing (required string)");
}

void reads_every_section(void**) {
  const DaemonConfig c = parse_daemon_config(
      "[i2c]\ndevice = \"/dev/i2c-1\"\naddress = 0x41\nretry_budget = 7\n"
      "[pwm]\noscillator_hz = 25.3e6\nfreq_hz = 200\n"
      "[loop]\nrate_hz = 100.0\noverrun_streak_limit = 9\n"
      "[motion]\ndeadband_deg = 0.25\ndeadband_steps = \"independent\"\nslew_limit_deg_per_tick = 1.5\nstop_timeout_s = 30\n"
      "[gpio.estop]\nenabled = true\nchip = \"gpiochip0\"\nline = \"28\"\nactive_level = \"high\"\nbias = \"pull-up\"\n"
      "[gpio.status_led]\nenabled = true\nchip = \"/dev/gpiochip2\"\nline = \"LED\"\nactive_level = \"low\"\n" +
          kRobot +
          "[control]\nsocket_path = \"/tmp/x.sock\"\nsocket_group = \"\"\nmax_line_bytes = 512\nmax_clients = 3\n",
      kFile);
  assert_string_equal(c.i2c.device.c_str(), "/dev/i2c-1");
  assert_int_equal(c.i2c.address, 0x41);
  assert_int_equal(c.i2c.retry_budget, 7);
  assert_true(c.pwm.oscillator_hz == 25.3e6);
  assert_true(c.pwm.freq_hz == 200.0);
  assert_true(c.loop.rate_hz == 100.0);
  assert_int_equal(c.loop.overrun_streak_limit, 9);
  assert_true(c.motion.slew_limit_deg_per_tick == 1.5);
  assert_true(c.motion.deadband_steps == crawl6::firmware::DeadbandSteps::independent);
  assert_true(c.motion.stop_timeout_s == 30.0);
  assert_true(c.estop.enabled);
  assert_false(c.estop.active_low);
  assert_string_equal(c.estop.line.c_str(), "28");
  assert_string_equal(c.estop.bias.c_str(), "pull-up");
  assert_true(c.status_led.active_low);
  assert_false(c.power_enable.enabled);
  assert_string_equal(c.control.socket_group.c_str(), "");
  assert_int_equal(c.control.max_line_bytes, 512);
  assert_int_equal(c.control.max_clients, 3);
  assert_true(summarize(c).find("pwm 200 Hz") != std::string::npos);
}

void out_of_range_names_file_key_and_range(void**) {
  expect_error("[loop]\nrate_hz = 500\n" + kRobot, "/etc/crawl6/crawl6d.toml: loop.rate_hz: 500 is outside [10, 200]");
  expect_error("[pwm]\nfreq_hz = 400\n" + kRobot, std::string(kFile) + ": pwm.freq_hz: 400 is outside [24, 333]");
  expect_error("[pwm]\noscillator_hz = 1e9\n" + kRobot,
               std::string(kFile) + ": pwm.oscillator_hz: 1000000000 is outside [20000000, 30000000]");
  expect_error("[i2c]\naddress = 0x80\n" + kRobot, std::string(kFile) + ": i2c.address: 128 is outside [8, 119]");
  expect_error("[i2c]\nretry_budget = -1\n" + kRobot, std::string(kFile) + ": i2c.retry_budget: -1 is outside [0, 10]");
  expect_error("[motion]\ndeadband_deg = 6\n" + kRobot, std::string(kFile) + ": motion.deadband_deg: 6 is outside [0, 5]");
  expect_error("[motion]\ndeadband_steps = \"together\"\n" + kRobot,
               std::string(kFile) + ": motion.deadband_steps: \"together\" is not one of \"synchronous\", \"independent\"");
  expect_error("[motion]\nslew_limit_deg_per_tick = 0\n" + kRobot,
               std::string(kFile) + ": motion.slew_limit_deg_per_tick: 0 is outside [0.01, 30]");
  expect_error("[loop]\nrate_hz = nan\n" + kRobot, std::string(kFile) + ": loop.rate_hz: nan is not a finite number");
  expect_error("[control]\nmax_line_bytes = 10\n" + kRobot,
               std::string(kFile) + ": control.max_line_bytes: 10 is outside [64, 4096]");
  expect_error("[loop]\noverrun_streak_limit = 0\n" + kRobot,
               std::string(kFile) + ": loop.overrun_streak_limit: 0 is outside [1, 1000]");
}

void unknown_keys_are_errors(void**) {
  expect_error("[loop]\nrate_hx = 50\n" + kRobot, std::string(kFile) + ": loop.rate_hx: unknown key (line 2)");
  expect_error(kRobot + "colour = \"red\"\n", std::string(kFile) + ": robot.colour: unknown key (line 3)");
  expect_error("[servo]\nx = 1\n" + kRobot, std::string(kFile) + ": servo: unknown key (line 1)");
  expect_error("[gpio.estop]\nenable = true\n" + kRobot, std::string(kFile) + ": gpio.estop.enable: unknown key (line 2)");
  // bias is for the input only.
  expect_error("[gpio.status_led]\nbias = \"pull-up\"\n" + kRobot,
               std::string(kFile) + ": gpio.status_led.bias: unknown key (line 2)");
  expect_error("[gpio.estop]\nbias = \"up\"\n" + kRobot,
               std::string(kFile) + ": gpio.estop.bias: \"up\" is not one of \"as-is\", \"pull-up\", \"pull-down\", \"disabled\"");
}

void wrong_types_are_errors(void**) {
  expect_error("[loop]\nrate_hz = \"fast\"\n" + kRobot,
               std::string(kFile) + ": loop.rate_hz: expected a number in [10, 200], got string");
  expect_error("[i2c]\naddress = 64.5\n" + kRobot,
               std::string(kFile) + ": i2c.address: expected an integer in [8, 119], got float");
  expect_error("loop = 5\n" + kRobot, std::string(kFile) + ": loop: expected a table, got integer");
  expect_error("[gpio.estop]\nenabled = 1\n" + kRobot,
               std::string(kFile) + ": gpio.estop.enabled: expected true or false, got integer");
  expect_error("[i2c]\ndevice = 2\n" + kRobot, std::string(kFile) + ": i2c.device: expected a string, got integer");
}

void bad_strings_are_errors(void**) {
  expect_error("[robot]\ndescription_hash = \"ABC\"\n",
               std::string(kFile) +
                   ": robot.description_hash: \"ABC\" must be 16 lower-case hex digits (content_hash of the robot description)");
  expect_error("[gpio.estop]\nactive_level = \"up\"\n" + kRobot,
               std::string(kFile) + ": gpio.estop.active_level: \"up\" is not one of \"low\", \"high\"");
  expect_error("[gpio.power_enable]\nenabled = true\nline = \"P9_15\"\n" + kRobot,
               std::string(kFile) + ": gpio.power_enable.chip: missing (required when enabled, e.g. \"gpiochip0\")");
  expect_error("[i2c]\ndevice = \"i2c-2\"\n" + kRobot, std::string(kFile) + ": i2c.device: \"i2c-2\" must be a /dev/ path");
  expect_error("[control]\nsocket_path = \"run/x.sock\"\n" + kRobot,
               std::string(kFile) + ": control.socket_path: \"run/x.sock\" must be an absolute path");
  expect_error("[control]\nsocket_path = \"/" + std::string(120, 'a') + "\"\n" + kRobot,
               std::string(kFile) + ": control.socket_path: is 121 bytes long, the limit for the control socket path is 106");
}

void syntax_errors_give_line_and_column(void**) {
  const std::string e = error_of("[loop]\nrate_hz = = 5\n");
  assert_true(e.rfind(std::string(kFile) + ":2:", 0) == 0);
}

void unreadable_file_is_named(void**) {
  try {
    load_daemon_config("/nonexistent/crawl6d.toml");
    fail();
  } catch (const ConfigError& e) {
    assert_string_equal(e.what(), "/nonexistent/crawl6d.toml: cannot open for reading: No such file or directory");
  }
}

// A FIFO would block start-up until a writer came, /dev/zero never ends: regular files only,
// at most kMaxFileBytes, and the error names the file.
void only_regular_files_of_bounded_size_are_read(void**) {
  io_test::TempDir d;
  const std::string fifo = d.path() + "/crawl6d.toml";
  assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
  const auto error_loading = [](const std::string& path) {
    try {
      load_daemon_config(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("loaded");
  };
  assert_string_equal(error_loading(fifo).c_str(), (fifo + ": is a FIFO, not a regular file").c_str());
  assert_string_equal(error_loading("/dev/zero").c_str(), "/dev/zero: is a character device, not a regular file");
  assert_string_equal(error_loading(d.path()).c_str(), (d.path() + ": is a directory, not a regular file").c_str());
  const std::string big = d.path() + "/big.toml";
  std::ofstream(big) << kRobot << std::string(1 << 20, '#');
  assert_string_equal(error_loading(big).c_str(),
                      (big + ": is larger than 1048576 bytes, the limit for a config or calibration file").c_str());
}

// "/dev/../etc/passwd" passes a prefix check; the path it leads to must stay in /dev/.
void i2c_device_must_lead_into_dev(void**) {
  expect_error("[i2c]\ndevice = \"/dev/../etc/passwd\"\n" + kRobot,
               std::string(kFile) + ": i2c.device: \"/dev/../etc/passwd\" leads to \"/etc/passwd\", outside /dev/ " +
                   "(must name an i2c-dev node, e.g. \"/dev/i2c-2\")");
  expect_error("[i2c]\ndevice = \"/dev/.\"\n" + kRobot,
               std::string(kFile) + ": i2c.device: \"/dev/.\" leads to \"/dev\", outside /dev/ " +
                   "(must name an i2c-dev node, e.g. \"/dev/i2c-2\")");
  // A node that does not exist on this host is fine (checked where it is opened).
  assert_string_equal(parse_daemon_config("[i2c]\ndevice = \"/dev/i2c-77\"\n" + kRobot, kFile).i2c.device.c_str(),
                      "/dev/i2c-77");
}

void gpio_line_offsets_are_range_checked(void**) {
  expect_error("[gpio.estop]\nenabled = true\nchip = \"gpiochip0\"\nline = \"99999999999999999999\"\n" + kRobot,
               std::string(kFile) + ": gpio.estop.line: offset 99999999999999999999 is outside [0, 65535] " +
                   "(or give the line's name, e.g. \"P9_12\")");
  const DaemonConfig c =
      parse_daemon_config("[gpio.estop]\nenabled = true\nchip = \"gpiochip0\"\nline = \"65535\"\n" + kRobot, kFile);
  assert_string_equal(c.estop.line.c_str(), "65535");
}

// The shipped file loads, spells out exactly the built-in defaults, and names the shipped robot.
void shipped_config_is_the_defaults_and_names_the_reference_robot(void**) {
  const DaemonConfig c = load_daemon_config(source_dir() + "/firmware/etc/crawl6d.toml");
  DaemonConfig d = parse_daemon_config("[robot]\ndescription_hash = \"" + c.robot.description_hash + "\"\n", "x");
  d.source = c.source;
  assert_string_equal(summarize(c).c_str(), summarize(d).c_str());
  const auto robot = crawl6::gait::load_robot_description(source_dir() + "/gait/robots/reference.json");
  assert_string_equal(c.robot.description_hash.c_str(), robot.content_hash.c_str());
}

// docs/config-keys.md is what `crawl6d --config-reference` prints: regenerate it after a
// schema change (build/host/firmware/crawl6d --config-reference > docs/config-keys.md).
void config_reference_doc_is_the_schema(void**) {
  const std::string doc = io_test::slurp(source_dir() + "/docs/config-keys.md");
  const std::string want = crawl6::firmware::config_reference_markdown();
  if (doc != want) fail_msg("docs/config-keys.md differs from crawl6d --config-reference; regenerate it");
  for (const crawl6::firmware::schema::Param* p : crawl6::firmware::schema::kAll) {
    if (want.find(std::string("`") + p->key + "`") == std::string::npos) fail_msg("%s missing from the reference", p->key);
  }
}

// The shipped file names every key of the schema in its section (it documents them all).
void shipped_config_names_every_schema_key(void**) {
  const std::string text = io_test::slurp(source_dir() + "/firmware/etc/crawl6d.toml");
  for (const crawl6::firmware::schema::Param* p : crawl6::firmware::schema::kAll) {
    const std::string key = p->key;
    const std::string section = "[" + key.substr(0, key.rfind('.')) + "]";
    const std::size_t at = text.find("\n" + section + "\n");
    if (at == std::string::npos) fail_msg("crawl6d.toml has no section %s for %s", section.c_str(), p->key);
    const std::size_t end = text.find("\n[", at + 1);
    const std::string body = text.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (body.find(std::string("\n") + crawl6::firmware::schema::leaf(*p) + " = ") == std::string::npos) {
      fail_msg("crawl6d.toml section %s does not set %s", section.c_str(), p->key);
    }
  }
}

// The core's own defaults are the daemon's: a SafetyConfig{} behaves as crawl6d.toml's defaults.
void core_defaults_are_the_config_defaults(void**) {
  const crawl6::firmware::CoreConfig core = crawl6::firmware::core_config(DaemonConfig{});
  const crawl6::firmware::SafetyConfig safety;
  assert_int_equal(core.safety.i2c_retry_budget, safety.i2c_retry_budget);
  assert_int_equal(core.safety.missed_deadline_limit, safety.missed_deadline_limit);
  assert_true(core.safety.terminate_timeout_s == safety.terminate_timeout_s);
  const crawl6::firmware::control::ControlSocketOptions so;
  const DaemonConfig d;
  assert_int_equal(so.max_clients, d.control.max_clients);
  assert_int_equal(so.max_line_bytes, d.control.max_line_bytes);
  assert_int_equal(so.reserved_clients, d.control.reserved_clients);
  assert_true(so.half_line_timeout_s == d.control.half_line_timeout_s);
  assert_true(so.idle_timeout_s == d.control.idle_timeout_s);
  assert_true(so.evict_idle_s == d.control.evict_idle_s);
}

// toml++ 3.3.0 asserts on "[#" (parse_key after a table header's '[') and reaches a
// TOML_UNREACHABLE on U+FE7F (EF B9 BF) between tokens; both found by fuzzing. The loader's
// guard turns them, and their relatives, into an error with file, line and column.
void toml_parser_faults_give_a_clean_error_with_file_and_position(void**) {
  const std::string f(kFile);
  expect_error("[#", f + ":1:2: expected a key after '[' of a table header, saw '#'");
  expect_error("\xEF\xB9\xBF", f + ":1:1: character U+FE7F outside a string or comment (TOML allows only ASCII there)");
  expect_error(kRobot + "[[\n", f + ":3:3: expected a key after '[' of a table header, saw U+000A");
  expect_error(kRobot + "[loop]\nrate_hz = 50\xC3\xA9\n",
               f + ":4:13: character U+00E9 outside a string or comment (TOML allows only ASCII there)");
  // toml++ asserts (parser.inl:2549) on an array element starting with '}'.
  expect_error("a = [1,}\n", f + ":1:8: expected a value or ']' in an array, saw '}'");
  expect_error("a = [\n# c\n }\n", f + ":3:2: expected a value or ']' in an array, saw '}'");
  // A quote inside a number, date or bad token opens no string: toml++ scans on through it.
  expect_error("a = b\"\xC3\xA9\"\n", f + ":1:7: character U+00E9 outside a string or comment (TOML allows only ASCII there)");
  expect_error("a = 1979-05-27 07:32:00\"\xC3\xA9\"\n",
               f + ":1:25: character U+00E9 outside a string or comment (TOML allows only ASCII there)");
  // Valid TOML, but toml++ classifies the character after a line-ending backslash with the
  // same faulty table: refused, with the way round it.
  expect_error(kRobot + "[control]\nsocket_group = \"\"\"a\\\n  \xC3\xA9\"\"\"\n",
               f + ":5:3: character U+00E9 after a line-ending backslash is not supported by the TOML parser "
                   "(write it as \\u00E9)");
  expect_error("a = \"\"\"\\\xEF\xB9\xBF\"\"\"\n",
               f + ":1:9: character U+FE7F after a backslash is not supported by the TOML parser (write it as "
                   "\\uFE7F)");
}

// What the guard must not refuse: non-ASCII text in comments and strings, a byte order mark,
// brackets and '#' inside strings, quotes ending a multi-line string.
void non_ascii_text_in_strings_and_comments_still_loads(void**) {
  const DaemonConfig c = parse_daemon_config(
      "\xEF\xBB\xBF# r\xC3\xA9glage \xE2\x9A\xA0\xEF\xB8\x8F \xEF\xB9\xBF \xE3\x80\x81\n" + kRobot +
          "[control]  # \xC2\xB0" "C\n"
          "socket_group = \"gr\xC3\xBCppe [# \\\" \xEF\xB9\xBF\"\n"
          "socket_path = '''/tmp/\xD0\xB6[#'''\n"
          "[gpio.estop]\nchip = \"\"\"\n\xC3\xA9\\\n   chip\"\"\"\nline = \"\"\"x\"\"\"\"\n",
      kFile);
  assert_string_equal(c.control.socket_group.c_str(), "gr\xC3\xBCppe [# \" \xEF\xB9\xBF");
  assert_string_equal(c.control.socket_path.c_str(), "/tmp/\xD0\xB6[#");
  assert_string_equal(c.estop.chip.c_str(), "\xC3\xA9" "chip");
  assert_string_equal(c.estop.line.c_str(), "x\"");
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(only_the_robot_hash_is_required),
      cmocka_unit_test(reads_every_section),
      cmocka_unit_test(out_of_range_names_file_key_and_range),
      cmocka_unit_test(unknown_keys_are_errors),
      cmocka_unit_test(wrong_types_are_errors),
      cmocka_unit_test(bad_strings_are_errors),
      cmocka_unit_test(syntax_errors_give_line_and_column),
      cmocka_unit_test(toml_parser_faults_give_a_clean_error_with_file_and_position),
      cmocka_unit_test(non_ascii_text_in_strings_and_comments_still_loads),
      cmocka_unit_test(unreadable_file_is_named),
      cmocka_unit_test(only_regular_files_of_bounded_size_are_read),
      cmocka_unit_test(i2c_device_must_lead_into_dev),
      cmocka_unit_test(gpio_line_offsets_are_range_checked),
      cmocka_unit_test(shipped_config_is_the_defaults_and_names_the_reference_robot),
      cmocka_unit_test(config_reference_doc_is_the_schema),
      cmocka_unit_test(shipped_config_names_every_schema_key),
      cmocka_unit_test(core_defaults_are_the_config_defaults),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
