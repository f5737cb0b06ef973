// tools/ctl/ctl_client without a server: errno -> message mapping on real paths, reply parsing.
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

// Connects and returns the ClientError it must throw.
ClientError connect_failure(const std::string& path, int timeout_ms = 500) {
  try {
    Connection c(path, timeout_ms);
  } catch (const ClientError& e) {
    return e;
  }
  fail_msg("connect to %s unexpectedly succeeded", path.c_str());
  return ClientError(ReachError::io, "");
}

// Binds a socket file and closes it without unlinking: what a crashed daemon leaves.
void make_stale_socket(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  assert_int_equal(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ::close(fd);
}

}  // namespace

static void missing_socket_says_daemon_not_running_and_how_to_start_it(void**) {
  TempDir dir;
  const std::string path = dir.file("control.sock");
  const ClientError e = connect_failure(path);
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::not_running));
  assert_string_equal(e.what(), ("crawl6d is not running (no socket at " + path +
                                 "); start it: systemctl start crawl6").c_str());
}

static void missing_directory_also_says_not_running(void**) {
  const ClientError e = connect_failure("/nonexistent-crawl6-dir/control.sock");
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::not_running));
}

static void socket_nobody_listens_on_is_called_stale(void**) {
  TempDir dir;
  const std::string path = dir.file("control.sock");
  make_stale_socket(path);
  const ClientError e = connect_failure(path);
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::stale_socket));
  assert_string_equal(e.what(), ("crawl6d is not running (" + path +
                                 " is a stale socket, nobody is listening); start it: systemctl start crawl6")
                                    .c_str());
}

static void regular_file_is_reported_as_not_a_socket(void**) {
  TempDir dir;
  const std::string path = dir.file("control.sock");
  std::ofstream(path) << "not a socket\n";
  const ClientError e = connect_failure(path);
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::not_a_socket));
  assert_non_null(std::strstr(e.what(), "is not a socket"));
}

static void overlong_path_is_refused_before_connecting(void**) {
  const ClientError e = connect_failure("/tmp/" + std::string(200, 'x'));
  assert_int_equal(static_cast<int>(e.kind()), static_cast<int>(ReachError::path_too_long));
  assert_non_null(std::strstr(e.what(), "longer than 107 bytes"));
}

static void parse_reply_splits_verdict_and_text(void**) {
  auto ok = parse_reply("OK");
  assert_true(ok.ok);
  assert_string_equal(ok.text.c_str(), "");
  ok = parse_reply("OK {\"state\":\"off\"}");
  assert_true(ok.ok);
  assert_string_equal(ok.text.c_str(), "{\"state\":\"off\"}");
  const auto err = parse_reply("ERR walk: unknown gait 'x' (known: crawl_forward)");
  assert_false(err.ok);
  assert_string_equal(err.text.c_str(), "walk: unknown gait 'x' (known: crawl_forward)");
}

static void parse_reply_rejects_lines_that_are_neither_ok_nor_err(void**) {
  for (const char* bad : {"OKAY", "", "ERROR x", "hello"}) {
    bool threw = false;
    try {
      parse_reply(bad);
    } catch (const ClientError& e) {
      threw = e.kind() == ReachError::protocol && std::strstr(e.what(), "neither OK nor ERR");
    }
    if (!threw) fail_msg("'%s' was accepted as a reply", bad);
  }
}

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(missing_socket_says_daemon_not_running_and_how_to_start_it),
      cmocka_unit_test(missing_directory_also_says_not_running),
      cmocka_unit_test(socket_nobody_listens_on_is_called_stale),
      cmocka_unit_test(regular_file_is_reported_as_not_a_socket),
      cmocka_unit_test(overlong_path_is_refused_before_connecting),
      cmocka_unit_test(parse_reply_splits_verdict_and_text),
      cmocka_unit_test(parse_reply_rejects_lines_that_are_neither_ok_nor_err),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
