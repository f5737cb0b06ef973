// firmware/crawl6.service: the directives the issue asks for, and `systemd-analyze verify` clean.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "firmware/config.h"
#include "tests/firmware/io_test_support.h"

using io_test::TempDir;

namespace {

std::string unit_text() { return io_test::slurp(io_test::source_dir() + "/firmware/crawl6.service"); }

// Lines "Key=value" (comments and sections dropped).
std::vector<std::string> directives(const std::string& text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(pos, nl - pos);
    if (!line.empty() && line[0] != '#' && line[0] != '[') out.push_back(line);
    pos = nl + 1;
  }
  return out;
}

bool has(const std::string& directive) {
  for (const std::string& d : directives(unit_text())) {
    if (d == directive) return true;
  }
  return false;
}

std::string value_of(const std::string& key) {
  for (const std::string& d : directives(unit_text())) {
    if (d.rfind(key + "=", 0) == 0) return d.substr(key.size() + 1);
  }
  return "";
}

// Runs a shell command, returns its combined output; *rc gets the exit status.
std::string run(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) fail_msg("popen failed");
  std::array<char, 512> buf;
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = pclose(p);
  *rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// The unit with ExecStart pointing at the freshly built crawl6d (verify needs an executable).
std::string write_unit(const TempDir& d, const std::string& text, const std::string& name = "crawl6.service") {
  std::string t = text;
  const std::string installed = "/usr/sbin/crawl6d";
  const std::size_t at = t.find("ExecStart=" + installed);
  if (at == std::string::npos) fail_msg("ExecStart=%s not found", installed.c_str());
  t.replace(at + 10, installed.size(), CRAWL6D_PATH);
  const std::string ctl = "/usr/bin/crawl6ctl";
  const std::size_t post = t.find("ExecStopPost=" + ctl);
  if (post != std::string::npos) t.replace(post + 13, ctl.size(), CRAWL6CTL_PATH);
  const std::string path = d.path() + "/" + name;
  std::ofstream(path) << t;
  return path;
}

void has_every_required_directive(void**) {
  const char* required[] = {
      "Type=notify",           "User=crawl6",
      "Group=crawl6",          "SupplementaryGroups=i2c gpio",
      "Restart=on-failure",    "RestartPreventExitStatus=78",
      "CPUSchedulingPolicy=fifo", "RuntimeDirectory=crawl6",
      "StateDirectory=crawl6", "ConfigurationDirectory=crawl6",
      "ProtectSystem=strict",  "PrivateTmp=yes",
      "NoNewPrivileges=yes",   "DevicePolicy=closed",
      "DeviceAllow=char-i2c rw", "DeviceAllow=char-gpiochip rw",
  };
  for (const char* r : required) {
    if (!has(r)) fail_msg("crawl6.service lacks %s", r);
  }
  for (const char* key : {"WatchdogSec", "LimitMEMLOCK", "LimitRTPRIO", "CPUSchedulingPriority", "TimeoutStopSec"}) {
    if (value_of(key).empty()) fail_msg("crawl6.service lacks %s=", key);
  }
  // These would break the daemon: no /dev/i2c-* with PrivateDevices, no SCHED_FIFO with
  // RestrictRealtime.
  for (const char* bad : {"PrivateDevices=yes", "RestrictRealtime=yes"}) {
    if (has(bad)) fail_msg("crawl6.service must not set %s", bad);
  }
}

void priorities_and_timeouts_fit_the_daemon(void**) {
  const crawl6::firmware::DaemonConfig defaults;
  assert_int_equal(std::stoi(value_of("CPUSchedulingPriority")), defaults.loop.rt_priority);
  // The loop thread re-requests FIFO after the others drop it: RLIMIT_RTPRIO must allow it.
  assert_true(std::stoi(value_of("LimitRTPRIO")) >= defaults.loop.rt_priority);
  // SIGTERM parks the robot first: systemd must wait longer than the largest stop timeout the
  // config accepts, plus the shutdown after it, or it would SIGKILL a park still allowed to run.
  const std::string stop = value_of("TimeoutStopSec");
  assert_true(std::regex_match(stop, std::regex("[0-9]+s")));
  namespace schema = crawl6::firmware::schema;
  if (std::stod(stop) < schema::kMotionStopTimeoutS.hi + schema::kStopMarginS) {
    fail_msg("TimeoutStopSec=%s is shorter than motion.stop_timeout_s's maximum %g s + %g s", stop.c_str(),
             schema::kMotionStopTimeoutS.hi, schema::kStopMarginS);
  }
  const std::string exec = value_of("ExecStart");
  assert_string_equal(exec.c_str(), (std::string("/usr/sbin/crawl6d --config ") + crawl6::firmware::kDefaultConfigPath +
                                     " --calibration " + crawl6::firmware::kDefaultCalibrationPath)
                                        .c_str());
}

// After any end of crawl6d the unit turns every channel off with crawl6ctl --direct on the
// config's bus. Run here as written (against a config whose i2c.device is a plain file, as no
// I2C bus exists on the test host), it must get as far as the bus: exit 4 naming that device,
// not a usage error (2) nor a wrong device.
void exec_stop_post_turns_the_outputs_off_through_crawl6ctl_direct(void**) {
  const std::string post = value_of("ExecStopPost");
  expect_contains(post, "/usr/bin/crawl6ctl --direct --config /etc/crawl6/crawl6d.toml off");
  TempDir d;
  const std::string fake_bus = "/dev/shm/crawl6-unit-bus-" + std::to_string(getpid());
  std::ofstream(fake_bus) << "";
  std::string cfg = io_test::slurp(io_test::source_dir() + "/firmware/etc/crawl6d.toml");
  cfg.replace(cfg.find("device = \"/dev/i2c-2\""), std::string("device = \"/dev/i2c-2\"").size(),
              "device = \"" + fake_bus + "\"");
  std::ofstream(d.path() + "/crawl6d.toml") << cfg;
  std::string cmd = post;
  cmd.replace(cmd.find("/usr/bin/crawl6ctl"), std::string("/usr/bin/crawl6ctl").size(), CRAWL6CTL_PATH);
  cmd.replace(cmd.find("/etc/crawl6/crawl6d.toml"), std::string("/etc/crawl6/crawl6d.toml").size(),
              d.path() + "/crawl6d.toml");
  int rc = -1;
  const std::string out = run(cmd + " --socket " + d.path() + "/none.sock 2>&1", &rc);
  ::unlink(fake_bus.c_str());
  assert_int_equal(rc, 4);
  expect_contains(out, fake_bus);
}

void systemd_analyze_verify_is_clean(void**) {
  TempDir d;
  int rc = -1;
  const std::string out = run("systemd-analyze verify --man=no '" + write_unit(d, unit_text()) + "'", &rc);
  if (rc != 0 || !out.empty()) fail_msg("systemd-analyze verify (rc %d):\n%s", rc, out.c_str());
}

// verify exits 0 on unknown keys; the test above relies on "no output", so prove a typo shows.
void systemd_analyze_verify_reports_a_typo(void**) {
  TempDir d;
  std::string text = unit_text();
  const std::size_t at = text.find("WatchdogSec=");
  text.replace(at, 11, "WatchdgSec");
  int rc = -1;
  const std::string out = run("systemd-analyze verify --man=no '" + write_unit(d, text) + "'", &rc);
  if (out.find("Unknown key 'WatchdgSec'") == std::string::npos) fail_msg("typo not reported:\n%s", out.c_str());
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(has_every_required_directive),
      cmocka_unit_test(priorities_and_timeouts_fit_the_daemon),
      cmocka_unit_test(exec_stop_post_turns_the_outputs_off_through_crawl6ctl_direct),
      cmocka_unit_test(systemd_analyze_verify_is_clean),
      cmocka_unit_test(systemd_analyze_verify_reports_a_typo),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
