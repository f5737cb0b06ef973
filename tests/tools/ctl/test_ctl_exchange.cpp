// tools/ctl/ctl_client against a peer process: permission, line framing, timeouts, hang-ups.
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

#include "tests/support/cmocka_cpp.h"
#include "tests/tools/fake_daemon.h"
#include "tools/ctl/ctl_client.h"

using crawl6::ctl::ClientError;
using crawl6::ctl::Connection;
using crawl6::ctl::parse_reply;
using crawl6::ctl::ReachError;
using crawl6::test::FakeDaemon;
using crawl6::test::TempDir;

namespace {

ClientError exchange_failure(Connection& c, const std::string& line) {
  try {
    c.exchange(line);
  } catch (const ClientError& e) {
    return e;
  }
  fail_msg("exchange of '%s' unexpectedly succeeded", line.c_str());
  return ClientError(ReachError::io, "");
}

}  // namespace

// EACCES needs a user the socket does not admit: as root, a child drops to nobody (root
// bypasses permissions); otherwise the socket is chmod 000.
static void permission_denied_names_the_group_to_join(void**) {
  TempDir dir;
  const std::string path = dir.file("control.sock");
  FakeDaemon daemon(path, [](const std::string&) { return std::string("OK"); });
  ::chmod(path.c_str(), 0);
  int pipefd[2];
  assert_int_equal(::pipe(pipefd), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipefd[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(2);
    int code = 1;
    std::string msg;
    try {
      Connection c(path, 500);
    } catch (const ClientError& e) {
      msg = e.what();
      code = e.kind() == ReachError::permission ? 0 : 3;
    }
    (void)!::write(pipefd[1], msg.data(), msg.size());
    ::_exit(code);
  }
  ::close(pipefd[1]);
  char buf[512] = {};
  const ssize_t n = ::read(pipefd[0], buf, sizeof buf - 1);
  ::close(pipefd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  assert_true(WIFEXITED(status));
  assert_int_equal(WEXITSTATUS(status), 0);
  assert_true(n > 0);
  assert_string_equal(buf, ("permission denied on " + path +
                            ": join group crawl6 (sudo usermod -aG crawl6 $USER, then log in again)")
                               .c_str());
}

static void sends_each_request_as_one_line_and_returns_the_reply_line(void**) {
  TempDir dir;
  FakeDaemon daemon(dir.file("s"), [](const std::string& line) { return "OK got " + line; });
  Connection c(dir.file("s"), 1000);
  assert_string_equal(c.exchange("status").c_str(), "OK got status");
  assert_string_equal(c.exchange("jog 3 -1.5").c_str(), "OK got jog 3 -1.5");
  const std::vector<std::string> lines = daemon.lines();
  assert_int_equal(lines.size(), 2);
  assert_string_equal(lines[0].c_str(), "status");
  assert_string_equal(lines[1].c_str(), "jog 3 -1.5");
  assert_int_equal(daemon.connections(), 1);
}

static void silent_daemon_times_out_with_the_timeout_in_the_message(void**) {
  TempDir dir;
  FakeDaemon daemon(dir.file("s"), [](const std::string&) { return crawl6::test::kSilent; });
  Connection c(dir.file("s"), 100);
  const ClientError e = exchange_failure(c, "status");
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::timeout));
  assert_non_null(std::strstr(e.what(), "within 100 ms"));
}

static void hang_up_before_reply_is_reported_as_closed(void**) {
  TempDir dir;
  FakeDaemon daemon(dir.file("s"), [](const std::string&) { return crawl6::test::kClose; });
  Connection c(dir.file("s"), 1000);
  const ClientError e = exchange_failure(c, "status");
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::closed));
  assert_non_null(std::strstr(e.what(), "closed the connection"));
}

// A reply in pieces, then two replies in one segment: framing must go by '\n', not by read().
static void reassembles_split_replies_and_keeps_bytes_past_the_first_line(void**) {
  TempDir dir;
  const std::string path = dir.file("s");
  const int lfd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  assert_int_equal(::bind(lfd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  assert_int_equal(::listen(lfd, 1), 0);
  std::fflush(nullptr);
  const pid_t server = ::fork();  // a process, not a thread: see fake_daemon.h
  if (server == 0) {
    const int c = ::accept(lfd, nullptr, nullptr);
    char buf[64];
    (void)!::read(c, buf, sizeof buf);
    (void)!::write(c, "OK pa", 5);
    ::usleep(30000);
    (void)!::write(c, "rt\r\nOK second\n", 15);
    (void)!::read(c, buf, sizeof buf);  // the second request, answered above already
    ::_exit(0);
  }
  Connection c(path, 2000);
  assert_string_equal(c.exchange("status").c_str(), "OK part");
  assert_string_equal(c.exchange("status").c_str(), "OK second");  // already buffered
  ::waitpid(server, nullptr, 0);
  ::close(lfd);
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(permission_denied_names_the_group_to_join),
      cmocka_unit_test(sends_each_request_as_one_line_and_returns_the_reply_line),
      cmocka_unit_test(silent_daemon_times_out_with_the_timeout_in_the_message),
      cmocka_unit_test(hang_up_before_reply_is_reported_as_closed),
      cmocka_unit_test(reassembles_split_replies_and_keeps_bytes_past_the_first_line),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
