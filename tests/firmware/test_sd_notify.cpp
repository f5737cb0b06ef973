// sd_notify wrapper against a fake NOTIFY_SOCKET: messages arrive, watchdog pings at half interval.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "firmware/sd_notify.h"
#include "tests/firmware/io_test_support.h"

using crawl6::firmware::SystemdNotifier;
using io_test::TempDir;

namespace {

// The datagram socket systemd would listen on.
struct FakeSystemd {
  TempDir dir;
  int fd = -1;
  std::string path;
  FakeSystemd() {
    path = dir.path() + "/notify";
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strcpy(a.sun_path, path.c_str());
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) fail_msg("bind");
    ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  }
  ~FakeSystemd() {
    ::close(fd);
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  // Next datagram, "<none>" if nothing arrives within 100 ms.
  std::string take() {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) != 1) return "<none>";
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    return n < 0 ? "<error>" : std::string(buf, static_cast<std::size_t>(n));
  }
};

void messages_arrive_at_the_notify_socket(void**) {
  FakeSystemd sd;
  SystemdNotifier n;
  assert_true(n.enabled());
  assert_int_equal(n.watchdog_interval_ns(), 0);
  assert_true(n.ready("walking\nnowhere"));
  assert_string_equal(sd.take().c_str(), "READY=1\nSTATUS=walking nowhere");
  assert_true(n.status("standing"));
  assert_string_equal(sd.take().c_str(), "STATUS=standing");
  assert_true(n.stopping("SIGTERM: parking"));
  assert_string_equal(sd.take().c_str(), "STOPPING=1\nSTATUS=SIGTERM: parking");
  assert_false(n.watchdog(0, true));  // no watchdog configured
  assert_string_equal(sd.take().c_str(), "<none>");
}

void watchdog_pings_at_half_the_interval_only_while_healthy(void**) {
  FakeSystemd sd;
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  SystemdNotifier n;
  assert_int_equal(n.watchdog_interval_ns(), 2000000000LL);
  assert_int_equal(n.ping_interval_ns(), 1000000000LL);
  const std::int64_t t0 = 5'000'000'000;
  assert_true(n.watchdog(t0, true));
  assert_string_equal(sd.take().c_str(), "WATCHDOG=1");
  assert_false(n.watchdog(t0 + 999'999'999, true));  // not due yet
  assert_string_equal(sd.take().c_str(), "<none>");
  assert_false(n.watchdog(t0 + 1'000'000'000, false));  // due, but the loop is stuck: no ping
  assert_string_equal(sd.take().c_str(), "<none>");
  assert_true(n.watchdog(t0 + 1'100'000'000, true));
  assert_string_equal(sd.take().c_str(), "WATCHDOG=1");
}

void watchdog_for_another_pid_is_ignored(void**) {
  FakeSystemd sd;
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ::setenv("WATCHDOG_PID", "1", 1);  // meant for someone else (e.g. our parent)
  SystemdNotifier n;
  assert_int_equal(n.watchdog_interval_ns(), 0);
}

void without_notify_socket_everything_is_a_no_op(void**) {
  ::unsetenv("NOTIFY_SOCKET");
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  SystemdNotifier n;
  assert_false(n.enabled());
  assert_false(n.ready("x"));
  assert_false(n.watchdog(0, true));
  ::unsetenv("WATCHDOG_USEC");
}

void vanished_notify_socket_reports_failure(void**) {
  ::setenv("NOTIFY_SOCKET", "/nonexistent/notify", 1);
  SystemdNotifier n;
  assert_true(n.enabled());
  assert_false(n.ready("x"));
  ::unsetenv("NOTIFY_SOCKET");
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(messages_arrive_at_the_notify_socket),
      cmocka_unit_test(watchdog_pings_at_half_the_interval_only_while_healthy),
      cmocka_unit_test(watchdog_for_another_pid_is_ignored),
      cmocka_unit_test(without_notify_socket_everything_is_a_no_op),
      cmocka_unit_test(vanished_notify_socket_reports_failure),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
