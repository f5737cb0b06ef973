// Process-level part of the fault campaign: signals and kill -9 against the real crawl6d on the
// sim HAL, each while walking.
//
// With --hal sim the PCA9685 fake lives inside the crawl6d process, so these cases cannot read
// its registers: the checks are what crawl6d reports (status over the socket, its log lines, its
// exit code, the socket file). The register-level checks of the same shutdown paths are the
// in-process campaign, test_fault_campaign.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tables/builtin_tables.h"
#include "tests/firmware/daemon_test_support.h"

using namespace daemon_test;

namespace {

// The gait the cases walk: crawl_forward when the linked tables have it.
std::string walking_gait() {
  const crawl6::tables::TableSet& t = crawl6::tables::builtin_table_set();
  for (std::size_t i = 0; i < t.gait_count; ++i) {
    if (std::strcmp(t.gaits[i]->name, "crawl_forward") == 0) return "crawl_forward";
  }
  return "";
}

// stand, walk crawl_forward, and wait until status says walking. False (and nothing sent past
// stand) when the linked tables are the stand-only set: the caller then tests while standing
// and says so.
bool stand_and_walk(const std::string& sock) {
  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  const std::string gait = walking_gait();
  if (gait.empty()) {
    print_message("the linked tables have no crawl_forward (stand-only set): signalled while standing\n");
    return false;
  }
  expect_contains(request(sock, "walk " + gait), "OK walking " + gait);
  wait_status(sock, [](const nlohmann::json& j) { return j["state"] == "walking" && j["outputs_on"] == true; },
              "walked");
  return true;
}

// Each signal a daemon may get, sent while walking (all daemons at once: a park takes up to a
// gait cycle). SIGHUP (logged) and SIGPIPE leave crawl6d walking and serving; every other one
// takes SIGTERM's path: a log line naming it, a park at the next transition point (within
// motion.stop_timeout_s, 30 s), outputs off, the socket removed, exit 0. A second terminating
// signal during the park is logged and changes nothing.
void each_signal_while_walking_parks_then_turns_the_outputs_off_or_is_ignored(void**) {
  struct Case {
    int sig;
    bool ignored;
    TempDir d;
    std::string sock;
    pid_t pid = -1;
    bool walked = false;
  };
  const std::pair<int, bool> plan[] = {{SIGHUP, true},   {SIGINT, false},  {SIGQUIT, false}, {SIGUSR1, false},
                                       {SIGUSR2, false}, {SIGPIPE, true},  {SIGTERM, false}, {SIGALRM, false}};
  std::vector<std::unique_ptr<Case>> cases;
  for (const auto& [sig, ignored] : plan) {
    cases.push_back(std::make_unique<Case>());
    Case& c = *cases.back();
    c.sig = sig;
    c.ignored = ignored;
    c.sock = c.d.path() + "/control.sock";
    c.pid = start_sim_daemon(c.d, c.sock);
    c.walked = stand_and_walk(c.sock);
  }
  for (auto& c : cases) {
    // SIGTERM's daemon gets SIGINT 200 ms later, which must land during its park: signal it early
    // in a step of the cycle, so the next transition point (4 a cycle) is seconds away. Signalled
    // anywhere, a daemon near a transition point parked and exited before the SIGINT.
    if (c->sig == SIGTERM && c->walked) {
      wait_status(c->sock, [](const nlohmann::json& j) {
        const double in_step = std::fmod(j["phase"].get<double>() * 4.0, 1.0);
        return j["stage"] == "cycle" && in_step > 0.02 && in_step < 0.3;
      }, "early in a step of the cycle", 30);
    }
    assert_int_equal(kill(c->pid, c->sig), 0);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (auto& c : cases) {
    const std::string log = io_test::slurp(c->d.path() + "/log");
    if (c->ignored) {
      const nlohmann::json s = status(c->sock);  // still serving, still walking
      if (s["state"] != (c->walked ? "walking" : "standing") || s["outputs_on"] != true) {
        fail_msg("%s: status %s", strsignal(c->sig), s.dump().c_str());
      }
      if (c->sig == SIGHUP) expect_contains(log, "Hangup: ignored");
      assert_int_equal(kill(c->pid, SIGTERM), 0);
    } else {
      expect_contains(log, std::string(strsignal(c->sig)) + ": stopping at the next transition point, then outputs off");
      if (c->sig == SIGTERM) assert_int_equal(kill(c->pid, SIGINT), 0);  // during the park
    }
  }
  for (auto& c : cases) {
    const int rc = wait_exit(c->pid, 40000);
    const std::string log = io_test::slurp(c->d.path() + "/log");
    if (rc != 0) fail_msg("%s: exit %d; log:\n%s", strsignal(c->sig), rc, log.c_str());
    if (access(c->sock.c_str(), F_OK) == 0) fail_msg("%s left the socket file behind", strsignal(c->sig));
    expect_contains(log, c->ignored ? "Terminated: stopping at the next transition point"
                                    : std::string(strsignal(c->sig)) + ": stopping at the next transition point");
    // The reason names the signal that started the stop (SIGTERM for the ignored ones).
    const std::string sig = std::string("SIG") + sigabbrev_np(c->ignored ? SIGTERM : c->sig);
    expect_contains(log, "ticks; outputs off (" + sig +
                             (c->walked ? ": stopped at a transition point)" : ": outputs off)"));
    if (c->sig == SIGTERM) expect_contains(log, "Interrupt: already stopping");
  }
}

// kill -9 while walking: nothing runs on the way out, so the socket file stays behind. A
// restart on the same config and socket path replaces it and comes up off, outputs off.
void sigkill_while_walking_then_a_restart_replaces_the_stale_socket_and_comes_up_off(void**) {
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const pid_t first = start_sim_daemon(d, sock);
  stand_and_walk(sock);
  assert_int_equal(kill(first, SIGKILL), 0);
  assert_int_equal(wait_exit(first, 5000), 128 + SIGKILL);
  assert_int_equal(access(sock.c_str(), F_OK), 0);  // stale: kill -9 runs no clean-up
  assert_false(wait_serving(sock, 50));             // and nobody listens on it

  const pid_t second = spawn({"--config", d.path() + "/crawl6d.toml", "--calibration", d.path() + "/calibration.toml",
                              "--hal", "sim", "--socket", sock, "--no-realtime"},
                             d.path() + "/log2");
  if (!wait_serving(sock, 5000)) fail_msg("restart not serving; its log:\n%s", io_test::slurp(d.path() + "/log2").c_str());
  const nlohmann::json s = status(sock);
  assert_string_equal(s["state"].get<std::string>().c_str(), "off");
  assert_false(s["outputs_on"].get<bool>());
  assert_string_equal(s["shutdown_reason"].get<std::string>().c_str(), "");
  expect_contains(io_test::slurp(d.path() + "/log2"), "ready: ");
  // And it walks again; off first, so SIGTERM has nothing to park.
  stand_and_walk(sock);
  assert_string_equal(request(sock, "off").c_str(), "OK outputs off");
  assert_int_equal(kill(second, SIGTERM), 0);
  assert_int_equal(wait_exit(second, 5000), 0);
  assert_int_equal(access(sock.c_str(), F_OK), -1);
}

}  // namespace

int main() {
  signal(SIGPIPE, SIG_IGN);
  const CMUnitTest tests[] = {
      cmocka_unit_test_teardown(each_signal_while_walking_parks_then_turns_the_outputs_off_or_is_ignored,
                                kill_leftover_daemons),
      cmocka_unit_test_teardown(sigkill_while_walking_then_a_restart_replaces_the_stale_socket_and_comes_up_off,
                                kill_leftover_daemons),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
