// tools/ctl/ctl_client against a peer process: permission, line framing, timeouts, hang-ups.
#include <grp.h>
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

// A listening socket at `path` for a hand-written peer process.
int listen_at(const std::string& path) {
  const int lfd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  assert_int_equal(::bind(lfd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  assert_int_equal(::listen(lfd, 1), 0);
  return lfd;
}

}  // namespace

// EACCES needs a user the socket does not admit: as root, a child drops to nobody (root
// bypasses permissions); otherwise the socket is chmod 000. The hint names the socket's own
// group (as root, one that is not crawl6's), not a fixed "crawl6".
static void permission_denied_names_the_sockets_group_to_join(void**) {
  TempDir dir;
  const std::string path = dir.file("control.sock");
  FakeDaemon daemon(path, [](const std::string&) { return std::string("OK"); });
  ::chmod(dir.path().c_str(), 0711);  // the socket, not its directory, is what denies
  ::chmod(path.c_str(), 0);
  if (::geteuid() == 0) assert_int_equal(::chown(path.c_str(), static_cast<uid_t>(-1), 1), 0);
  struct stat st {};
  assert_int_equal(::stat(path.c_str(), &st), 0);
  const group* owner = ::getgrgid(st.st_gid);
  const std::string group_name = owner ? owner->gr_name : std::to_string(st.st_gid);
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
  assert_string_equal(buf, ("permission denied on " + path + ": join group " + group_name +
                            " (sudo usermod -aG " + group_name + " $USER, then log in again)")
                               .c_str());
}

// A full daemon writes its refusal and closes; the send then fails with EPIPE, and the user
// must see the refusal, not "closed the connection (daemon stopping?)".
static void too_many_clients_is_reported_as_such_not_as_a_closed_connection(void**) {
  TempDir dir;
  const std::string path = dir.file("s");
  const int lfd = listen_at(path);
  int done[2];
  assert_int_equal(::pipe(done), 0);
  std::fflush(nullptr);
  const pid_t server = ::fork();  // a process, not a thread: see fake_daemon.h
  if (server == 0) {
    const int c = ::accept(lfd, nullptr, nullptr);
    (void)!::write(c, "ERR too many clients (limit 8)\n", 31);
    ::close(c);
    (void)!::write(done[1], "x", 1);
    ::_exit(0);
  }
  Connection c(path, 2000);
  char b;
  assert_int_equal(::read(done[0], &b, 1), 1);  // refused and closed before we send
  const ClientError e = exchange_failure(c, "status");
  ::waitpid(server, nullptr, 0);
  ::close(lfd);
  ::close(done[0]);
  ::close(done[1]);
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::busy));
  assert_string_equal(e.what(), ("crawl6d on " + path +
                                 " refused the connection: too many clients (limit 8); close another crawl6ctl "
                                 "session (idle ones give way to a new one after a few seconds) and try again")
                                    .c_str());
}

// The daemon closed a connection that sat idle (here: the fake serves one client and closes
// the old one when another connects): the next request opens a new one, sent once.
static void a_connection_closed_while_idle_is_opened_again_once(void**) {
  TempDir dir;
  FakeDaemon daemon(dir.file("s"), [](const std::string& line) { return "OK got " + line; });
  Connection c(dir.file("s"), 1000);
  assert_string_equal(c.exchange("status").c_str(), "OK got status");
  Connection other(dir.file("s"), 1000);
  assert_string_equal(other.exchange("x").c_str(), "OK got x");  // c's connection is closed now
  assert_string_equal(c.exchange("jog 1 2").c_str(), "OK got jog 1 2");
  const std::vector<std::string> lines = daemon.lines();
  assert_int_equal(lines.size(), 3);
  assert_string_equal(lines[2].c_str(), "jog 1 2");
  assert_int_equal(daemon.connections(), 3);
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
  const int lfd = listen_at(path);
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
      cmocka_unit_test(permission_denied_names_the_sockets_group_to_join),
      cmocka_unit_test(too_many_clients_is_reported_as_such_not_as_a_closed_connection),
      cmocka_unit_test(a_connection_closed_while_idle_is_opened_again_once),
      cmocka_unit_test(sends_each_request_as_one_line_and_returns_the_reply_line),
      cmocka_unit_test(silent_daemon_times_out_with_the_timeout_in_the_message),
      cmocka_unit_test(hang_up_before_reply_is_reported_as_closed),
      cmocka_unit_test(reassembles_split_replies_and_keeps_bytes_past_the_first_line),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
