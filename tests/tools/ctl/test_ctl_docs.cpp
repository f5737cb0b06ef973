// docs/calibration.md: every crawl6ctl command in its ```sh blocks runs and succeeds, in order,
// against the in-test daemon (daemon commands) or the simulated PCA9685 (--direct ones).
#include <sstream>
#include <string>
#include <vector>

#include "tests/tools/direct_harness.h"
#include "tests/tools/doc_commands.h"
#include "tests/tools/fake_robot.h"
// CMocka last: its fail() macro would clash with Driver::fail in the HAL headers.
#include "tests/support/cmocka_cpp.h"

using crawl6::ctl::CtlEnv;
using crawl6::test::DirectHarness;
using crawl6::test::RobotFixture;

using crawl6::test::documented_commands;
using crawl6::test::has_word;
using crawl6::test::joined;

static void every_documented_command_runs_and_exits_0(void**) {
  const auto cmds = documented_commands();
  // Guards against the extraction silently finding nothing after an edit of the guide.
  assert_true(cmds.size() >= 20);
  RobotFixture daemon;
  DirectHarness board;
  board.env.dwell = [](double) {};
  CtlEnv daemon_env;
  daemon_env.dwell = [](double) {};
  int direct = 0, via_daemon = 0;
  for (const auto& args : cmds) {
    std::ostringstream out, err;
    int rc;
    if (has_word(args, "--direct")) {
      std::vector<std::string> a(args.begin() + 1, args.end());  // DirectHarness adds --direct itself
      const auto r = board.ctl(a);
      rc = r.rc;
      err << r.err;
      ++direct;
    } else {
      std::vector<std::string> a = args;
      a.insert(a.begin(), {"--socket", daemon.sock()});
      rc = crawl6::ctl::run_ctl(a, out, err, daemon_env);
      ++via_daemon;
    }
    if (rc != 0) fail_msg("%s: exit %d: %s", joined(args).c_str(), rc, err.str().c_str());
  }
  assert_true(direct >= 5);
  assert_true(via_daemon >= 15);
  // The walkthrough leaves servo 3's zero recorded by the daemon (calib zero 3).
  bool zeroed = false;
  for (const std::string& l : daemon.lines()) zeroed = zeroed || l == "calib zero 3";
  assert_true(zeroed);
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(every_documented_command_runs_and_exits_0),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
