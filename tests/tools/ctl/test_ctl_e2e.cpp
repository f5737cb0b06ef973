// crawl6ctl against the real crawl6d (--hal sim, temp socket): every subcommand, then the
// error paths once the daemon is gone. Host only: it runs the host crawl6d binary.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "firmware/calibration_store.h"
#include "tests/tools/fake_daemon.h"
#include "tools/ctl/ctl_app.h"
#include "tools/ctl/ctl_client.h"
#include "tools/ctl/ctl_format.h"
#include "tests/tools/ctl_run.h"
#include "tests/tools/doc_commands.h"
// CMocka last: its fail() macro clashes with names in the C++ headers above.
#include "tests/support/cmocka_cpp.h"

using crawl6::ctl::CtlEnv;
using crawl6::ctl::run_ctl;
using crawl6::test::TempDir;

using crawl6::test::assert_contains;
using Run = crawl6::test::CtlRun;

namespace {

// crawl6d --hal sim on a temp socket and calibration file; SIGTERM and reaped at the end.
class Daemon {
 public:
  explicit Daemon(const TempDir& dir) : socket_(dir.file("control.sock")), calibration_(dir.file("calibration.toml")) {
    // The shipped file, with the overrun limits out of reach: the test shares 2 cores with
    // builds and sanitizers, and late ticks are test_rt_core's subject, not this one's.
    std::string cfg_text;
    {
      std::ifstream in(crawl6::test::source_dir() + "/firmware/etc/crawl6d.toml");
      cfg_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    for (const std::string key : {"overrun_streak_limit = ", "overrun_window_limit = "}) {
      const std::size_t at = cfg_text.find(key);
      if (at != std::string::npos) cfg_text.replace(at + key.size(), cfg_text.find(' ', at + key.size()) - at - key.size(), "1000");
    }
    const std::string config = dir.file("crawl6d.toml");
    std::ofstream(config) << cfg_text;
    log_ = dir.file("crawl6d.log");
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string log = log_;
      (void)!std::freopen(log.c_str(), "w", stderr);
      (void)!std::freopen(log.c_str(), "a", stdout);
      ::unsetenv("NOTIFY_SOCKET");
      ::execl(CRAWL6D_PATH, "crawl6d", "--hal", "sim", "--no-realtime", "--config", config.c_str(),
              "--calibration", calibration_.c_str(), "--socket", socket_.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Ready when the socket answers (start-up loads tables and inits the simulated chip).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    int status = 0;
    while (std::chrono::steady_clock::now() < deadline) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {  // exited at start-up: say why now
        pid_ = -1;
        break;
      }
      try {
        crawl6::ctl::Connection c(socket_, 1000);
        if (c.request("status").ok) return;
      } catch (const crawl6::ctl::ClientError&) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::ifstream log(log_);
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    fail_msg("crawl6d %s; its log:\n%s",
             pid_ < 0 ? ("exited with status " + std::to_string(WEXITSTATUS(status))).c_str()
                      : ("did not answer on " + socket_ + " within 10 s").c_str(),
             text.c_str());
  }
  ~Daemon() { stop(); }
  // SIGTERM, then the exit status (0 = orderly park and exit).
  int stop() {
    if (pid_ <= 0) return exit_status_;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return exit_status_;
  }
  const std::string& socket() const { return socket_; }
  const std::string& calibration() const { return calibration_; }

 private:
  std::string socket_, calibration_, log_;
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

Run ctl(const Daemon& d, std::vector<std::string> args) {
  CtlEnv env;
  env.dwell = [](double) {};
  return crawl6::test::run_crawl6ctl(std::move(args), d.socket(), env);
}

Run ok(const Daemon& d, const std::vector<std::string>& args) {
  Run r = ctl(d, args);
  if (r.rc != 0) {
    std::string joined;
    for (const auto& a : args) joined += " " + a;
    fail_msg("crawl6ctl%s: exit %d: %s", joined.c_str(), r.rc, r.err.c_str());
  }
  return r;
}

nlohmann::json status(const Daemon& d) { return nlohmann::json::parse(ok(d, {"status", "--json"}).out); }

// The daemon slews; wait until it reports the state / angle asked for.
void wait_for(const Daemon& d, const std::function<bool(const nlohmann::json&)>& done, const char* what) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  nlohmann::json s;
  while (std::chrono::steady_clock::now() < deadline) {
    s = status(d);
    if (done(s)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  fail_msg("crawl6d never reached %s; last status %s", what, s.dump().c_str());
}

}  // namespace

static void every_subcommand_works_against_crawl6d_on_the_sim_hal(void**) {
  TempDir dir;
  Daemon d(dir);

  Run r = ok(d, {"status"});
  assert_contains(r.out, "state      off");
  assert_contains(r.out, "outputs    off (servos limp)");
  const nlohmann::json gaits = nlohmann::json::parse(ok(d, {"gaits", "--json"}).out).at("gaits");
  ok(d, {"gaits"});

  ok(d, {"stand"});
  wait_for(d, [](const nlohmann::json& s) { return s.at("state") == "standing" && s.at("outputs_on") == true; },
           "standing");

  ok(d, {"set", "3", "5"});
  wait_for(d, [](const nlohmann::json& s) { return std::fabs(s.at("commanded_deg")[2].get<double>() - 5) < 0.01; },
           "servo 3 at 5 deg");
  ok(d, {"jog", "3", "-2"});
  wait_for(d, [](const nlohmann::json& s) { return std::fabs(s.at("commanded_deg")[2].get<double>() - 3) < 0.01; },
           "servo 3 at 3 deg");
  r = ok(d, {"jog", "3", "--us", "5"});
  assert_contains(r.out, "servo 3: 5 us = ");

  r = ok(d, {"calib", "zero", "3"});
  assert_contains(r.out, "servo 3 zero_pulse_us");
  r = ok(d, {"calib", "show"});
  assert_contains(r.out, "SERVO CH DIR");
  const nlohmann::json cal = nlohmann::json::parse(ok(d, {"calib", "show", "--json"}).out);
  const double zero3 = cal.at("servos")[2].at("zero_pulse_us").get<double>();
  assert_true(zero3 > 1500);  // servo 3 sits above its old zero (+3 deg and a bit)
  ok(d, {"calib", "save"});
  const auto saved = crawl6::firmware::load_calibration(d.calibration());
  assert_true(saved.servos[2].zero_pulse_us == zero3);
  ok(d, {"calib", "load"});

  r = ok(d, {"calib", "check", "--servo", "3", "--deg", "3"});
  assert_contains(r.out, "calib check done");

  r = ok(d, {"relax", "2"});
  assert_contains(r.out, "servo 2 relaxed");
  assert_true(status(d).at("relaxed")[1].get<bool>());
  assert_contains(ok(d, {"status"}).out, "relaxed (limp): s2");
  r = ctl(d, {"jog", "2", "1"});
  assert_int_equal(r.rc, 1);
  assert_contains(r.err, "jog: servo 2 is relaxed (send hold 2 first)");
  ok(d, {"hold", "2"});
  assert_false(status(d).at("relaxed")[1].get<bool>());

  if (!gaits.empty()) {
    const std::string g = gaits[0].at("name").get<std::string>();
    ok(d, {"stand"});
    wait_for(d, [](const nlohmann::json& s) { return s.at("state") == "standing"; }, "standing again");
    r = ctl(d, {"period", "30"});  // not walking yet
    assert_int_equal(r.rc, 1);
    assert_contains(r.err, "period: not allowed in state standing (only while walking)");
    ok(d, {"walk", g, "--cycles", "1"});
    const double lo = gaits[0].at("min_period_s").get<double>(), hi = gaits[0].at("max_period_s").get<double>();
    r = ctl(d, {"period", crawl6::ctl::format_number(hi + 5)});
    assert_int_equal(r.rc, 1);
    assert_contains(r.err, "is outside [");
    const double mid = 0.5 * (lo + hi);
    ok(d, {"period", crawl6::ctl::format_number(mid)});
    assert_true(status(d).at("period_target_s").get<double>() == mid);
    ok(d, {"stop"});
  } else {
    r = ctl(d, {"walk", "crawl_forward"});
    assert_int_equal(r.rc, 1);  // no gaits compiled in: the daemon says so
  }

  // ERR from the daemon, usage error, --direct refused while the daemon runs.
  r = ctl(d, {"set", "3", "90"});
  assert_int_equal(r.rc, 1);
  assert_contains(r.err, "set: angle 90 is outside");
  assert_int_equal(ctl(d, {"jog", "9", "1"}).rc, 2);
  r = ctl(d, {"--direct", "--i2c", dir.file("i2c"), "status"});
  assert_int_equal(r.rc, 4);
  assert_contains(r.err, "crawl6d is running");

  ok(d, {"off"});
  wait_for(d, [](const nlohmann::json& s) { return s.at("state") == "off" && s.at("outputs_on") == false; }, "off");

  assert_int_equal(d.stop(), 0);
  r = ctl(d, {"status"});
  assert_int_equal(r.rc, 3);
  assert_contains(r.err, "crawl6d is not running");
}

// The guide's daemon commands, in its order, against the real daemon (the --direct ones need
// the bus, which crawl6d holds; test_ctl_docs runs those on the simulated chip). A person
// waits for `stand` to finish before the next command; so does this test.
static void documented_daemon_commands_work_against_crawl6d(void**) {
  TempDir dir;
  Daemon d(dir);
  int ran = 0;
  for (const auto& args : crawl6::test::documented_commands()) {
    if (crawl6::test::has_word(args, "--direct")) continue;
    const Run r = ctl(d, args);
    if (r.rc != 0) fail_msg("%s: exit %d: %s", crawl6::test::joined(args).c_str(), r.rc, r.err.c_str());
    if (args[0] == "stand") {
      wait_for(d, [](const nlohmann::json& s) { return s.at("state") == "standing"; }, "standing");
    }
    ++ran;
  }
  assert_true(ran >= 15);
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(every_subcommand_works_against_crawl6d_on_the_sim_hal),
      cmocka_unit_test(documented_daemon_commands_work_against_crawl6d),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
