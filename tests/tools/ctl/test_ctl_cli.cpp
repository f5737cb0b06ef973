// crawl6ctl without a daemon: --help of every subcommand, usage errors (exit 2, nothing sent:
// a connection attempt would exit 3), unreachable daemon (exit 3), interactive needs a tty.
#include <unistd.h>

#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cmocka_cpp.h"
#include "tests/tools/fake_daemon.h"
#include "tools/ctl/ctl_app.h"
#include "tests/tools/ctl_run.h"

using crawl6::ctl::CtlEnv;
using crawl6::ctl::run_ctl;
using crawl6::test::TempDir;

using crawl6::test::assert_contains;
using Run = crawl6::test::CtlRun;

namespace {

// crawl6ctl --socket SOCKET ARGS...
Run ctl(std::vector<std::string> args, const std::string& socket, const CtlEnv& env = {}) {
  return crawl6::test::run_crawl6ctl(std::move(args), socket, env);
}

}  // namespace

static void every_subcommand_has_help_that_lists_the_exit_codes(void**) {
  const std::vector<std::vector<std::string>> helps = {
      {"--help"}, {"status", "--help"}, {"gaits", "--help"}, {"walk", "--help"}, {"stop", "--help"},
      {"stand", "--help"}, {"off", "--help"}, {"jog", "--help"}, {"set", "--help"}, {"interactive", "--help"},
      {"calib", "--help"}, {"calib", "zero", "--help"}, {"calib", "show", "--help"}, {"calib", "save", "--help"},
      {"calib", "load", "--help"}, {"calib", "check", "--help"}, {"period", "--help"}, {"relax", "--help"},
      {"hold", "--help"}};
  for (const auto& args : helps) {
    const Run r = ctl(args, "/nonexistent/sock");
    if (r.rc != 0) fail_msg("%s --help exited %d", args[0].c_str(), r.rc);
    assert_contains(r.out, "Exit codes: 0 ok; 1 crawl6d replied ERR");
    assert_contains(r.out, "4 --direct hardware error");
  }
  assert_contains(ctl({"interactive", "--help"}, "/x").out, "Up/Down jog the selected servo");
  assert_contains(ctl({"interactive", "--help"}, "/x").out, "r = relax the selected servo");
  assert_contains(ctl({"--help"}, "/x").out, "period");
}

static void usage_errors_exit_2_before_contacting_the_daemon(void**) {
  const std::vector<std::vector<std::string>> bad = {
      {},
      {"frobnicate"},
      {"walk"},
      {"jog", "7", "1"},
      {"jog", "0", "1"},
      {"jog", "3"},
      {"jog", "3", "abc"},
      {"set", "2"},
      {"walk", "crawl_forward", "--cycles", "0"},
      {"calib"},
      {"calib", "zero"},
      {"calib", "check", "--deg", "40"},
      {"interactive", "--step", "3"},
      {"period"},
      {"period", "0"},
      {"period", "-5"},
      {"period", "fast"},
      {"relax"},
      {"relax", "7"},
      {"hold", "0"},
      {"status", "--timeout", "0"},
  };
  for (const auto& args : bad) {
    TempDir dir;  // no daemon: any connection attempt would exit 3, not 2
    const Run r = ctl(args, dir.file("control.sock"));
    if (r.rc != 2) fail_msg("%s: rc %d (want 2)", args.empty() ? "(none)" : args[0].c_str(), r.rc);
    assert_false(r.err.empty());
  }
}

static void unreachable_daemon_exits_3_with_the_fix(void**) {
  TempDir dir;
  const Run r = ctl({"status"}, dir.file("control.sock"));
  assert_int_equal(r.rc, 3);
  assert_string_equal(r.err.c_str(), ("crawl6ctl: crawl6d is not running (no socket at " + dir.file("control.sock") +
                                      "); start it: systemctl start crawl6\n")
                                         .c_str());
}

static void interactive_needs_a_terminal(void**) {
  TempDir dir;  // no daemon: the terminal check comes first (exit 2, not 3)
  int p[2];
  assert_int_equal(::pipe(p), 0);
  CtlEnv env;
  env.terminal_fd = p[0];
  const Run r = ctl({"interactive"}, dir.file("control.sock"), env);
  ::close(p[0]);
  ::close(p[1]);
  assert_int_equal(r.rc, 2);
  assert_contains(r.err, "interactive needs a terminal");
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(every_subcommand_has_help_that_lists_the_exit_codes),
      cmocka_unit_test(usage_errors_exit_2_before_contacting_the_daemon),
      cmocka_unit_test(unreachable_daemon_exits_3_with_the_fix),
      cmocka_unit_test(interactive_needs_a_terminal),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
