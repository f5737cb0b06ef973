// Control socket: real Unix sockets in a temp dir; every error path, limits and several clients.
#include <grp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <vector>
#include <fstream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "firmware/control_socket.h"
#include "tests/firmware/io_test_support.h"

using namespace crawl6::firmware::control;
using io_test::Client;
using io_test::TempDir;

namespace {

// Replies "OK <line>", or `reply_bytes` of 'x' when set (to fill a slow reader's buffer).
struct EchoHandler : LineHandler {
  std::size_t reply_bytes = 0;
  int lines = 0;
  std::string handle_line(std::string_view line) override {
    ++lines;
    if (line == "throw") throw std::runtime_error("boom");
    if (reply_bytes) return std::string(reply_bytes, 'x');
    return "OK " + std::string(line);
  }
  std::string too_long_reply(std::size_t n) override { return "ERR too long " + std::to_string(n); }
};

// Costs `stand_ms` per "stand" line, like the daemon's wait for the real-time core's reply;
// counts the stand lines handled before the first "stop".
struct SlowHandler : LineHandler {
  int stand_ms = 5;
  std::atomic<int> stands{0};
  std::atomic<int> stands_before_stop{-1};
  std::string handle_line(std::string_view line) override {
    if (line == "stand") {
      std::this_thread::sleep_for(std::chrono::milliseconds(stand_ms));
      ++stands;
    }
    if (line == "stop" && stands_before_stop < 0) stands_before_stop = stands.load();
    if (line == "status") return "OK " + std::string(500, 's');  // about a status JSON line
    return "OK " + std::string(line);
  }
  std::string too_long_reply(std::size_t n) override { return "ERR too long " + std::to_string(n); }
};

// What the server logged, readable from the test thread.
struct LogLines {
  std::mutex mutex;
  std::vector<std::string> lines;
  void attach(ControlSocketOptions& o) {
    o.log = [this](const std::string& l) {
      std::lock_guard<std::mutex> lock(mutex);
      lines.push_back(l);
    };
  }
  // The first line containing `part`, or "" (waits up to 3 s for it).
  std::string find(const std::string& part) {
    for (int i = 0; i < 300; ++i) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (const std::string& l : lines) {
          if (l.find(part) != std::string::npos) return l;
        }
      }
      ::usleep(10000);
    }
    return "";
  }
};

void expect_logged(LogLines& log, const std::string& part) {
  if (log.find(part).empty()) {
    std::lock_guard<std::mutex> lock(log.mutex);
    std::string all;
    for (const std::string& l : log.lines) all += "\n  " + l;
    fail_msg("nothing logged containing \"%s\"; log:%s", part.c_str(), all.c_str());
  }
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

ControlSocketOptions options(const TempDir& d) {
  ControlSocketOptions o;
  o.path = d.path() + "/control.sock";
  o.group = "";
  return o;
}

std::string start_error(const ControlSocketOptions& o) {
  EchoHandler h;
  try {
    ControlServer s(o, h);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

void expect_prefix(const std::string& got, const std::string& prefix) {
  if (got.rfind(prefix, 0) != 0) {
    print_error("expected prefix \"%s\"\n     got \"%s\"\n", prefix.c_str(), got.c_str());
    fail();
  }
}

void serves_several_clients_with_pipelined_lines(void**) {
  TempDir d;
  EchoHandler h;
  ControlServer s(options(d), h);
  s.start();
  Client a(s.path()), b(s.path()), c(s.path());
  a.send("status\nstop\n");
  b.send("wa");
  c.send("help\n");
  b.send("lk crawl\r\n");
  assert_string_equal(a.line().c_str(), "OK status");
  assert_string_equal(a.line().c_str(), "OK stop");
  assert_string_equal(c.line().c_str(), "OK help");
  assert_string_equal(b.line().c_str(), "OK walk crawl\r");  // '\r' is the protocol's to strip
  assert_string_equal(s.warning().c_str(), "");
}

void socket_is_mode_0660_and_removed_at_stop(void**) {
  TempDir d;
  EchoHandler h;
  const ControlSocketOptions o = options(d);
  {
    ControlServer s(o, h);
    struct stat st{};
    assert_int_equal(::stat(o.path.c_str(), &st), 0);
    assert_true(S_ISSOCK(st.st_mode));
    assert_int_equal(st.st_mode & 07777, 0660);
    assert_int_equal(::access((o.path + "~").c_str(), F_OK), -1);  // staged name renamed away
    s.start();
    s.stop();
    s.stop();  // idempotent
  }
  struct stat st{};
  assert_int_equal(::stat(o.path.c_str(), &st), -1);
}

void long_line_gets_one_err_and_the_rest_is_discarded(void**) {
  TempDir d;
  EchoHandler h;
  ControlServer s(options(d), h);
  s.start();
  Client a(s.path());
  a.send(std::string(256, 'a') + "\n");  // exactly the limit: accepted
  assert_int_equal(a.line().size(), 3 + 256);
  a.send(std::string(200, 'b'));
  a.send(std::string(5000, 'c'));  // over the limit across several writes
  a.send(std::string(300, 'd') + "\nstatus\n");
  assert_string_equal(a.line().c_str(), "ERR too long 256");
  assert_string_equal(a.line().c_str(), "OK status");
  assert_int_equal(h.lines, 2);  // the long line never reached the handler
}

void too_many_clients_are_told_and_closed(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  o.max_clients = 2;
  o.reserved_clients = 0;
  ControlServer s(o, h);
  s.start();
  auto a = std::make_unique<Client>(s.path());
  Client b(s.path());
  a->send("1\n");
  b.send("2\n");
  assert_string_equal(a->line().c_str(), "OK 1");
  assert_string_equal(b.line().c_str(), "OK 2");
  Client c(s.path());
  assert_string_equal(c.line().c_str(), "ERR too many clients (limit 2)");
  assert_string_equal(c.line().c_str(), "<eof>");
  a.reset();  // a slot frees up
  for (int tries = 0; tries < 100; ++tries) {
    Client e(s.path());
    e.send("3\n");
    const std::string l = e.line();
    if (l == "OK 3") return;
    assert_string_equal(l.c_str(), "ERR too many clients (limit 2)");
    ::usleep(10000);
  }
  fail_msg("slot was never freed");
}

void half_closed_client_gets_its_last_reply_and_others_are_unaffected(void**) {
  TempDir d;
  EchoHandler h;
  ControlServer s(options(d), h);
  s.start();
  Client idle(s.path());
  idle.send("partial line that never ends");
  {
    Client gone(s.path());
    gone.send("half");  // vanishes mid-line
  }
  Client a(s.path());
  a.send("status");
  a.shutdown_write();
  assert_string_equal(a.line().c_str(), "OK status");
  assert_string_equal(a.line().c_str(), "<eof>");
  Client b(s.path());
  b.send("stop\n");
  assert_string_equal(b.line().c_str(), "OK stop");
}

// Dropped once the socket has taken none of its replies for the stall timeout, and logged;
// another client is served all the while.
void client_that_never_reads_is_dropped(void**) {
  TempDir d;
  EchoHandler h;
  h.reply_bytes = 4000;
  ControlSocketOptions o = options(d);
  o.max_pending_reply_bytes = 16 * 1024;
  o.stalled_reader_timeout_s = 0.3;
  LogLines log;
  log.attach(o);
  ControlServer s(o, h);
  s.start();
  Client slow(s.path());
  const std::string burst(4000, '\n');  // 4000 requests, 16 MB of replies if all were kept
  for (int i = 0; i < 1000; ++i) {
    if (::send(slow.fd(), burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT) < 0) break;
    ::usleep(1000);
  }
  Client ok(s.path());
  ok.send("?\n");
  assert_true(ok.line().size() == 4000);
  expect_logged(log, "not reading its replies");
  // The server closed us: reading drains what was queued, then EOF or a reset (not a timeout).
  timeval tv{3, 0};
  ::setsockopt(slow.fd(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char b[65536];
  ssize_t n;
  std::size_t got = 0;
  while ((n = ::recv(slow.fd(), b, sizeof b, 0)) > 0) got += static_cast<std::size_t>(n);
  assert_true(n == 0 || errno == ECONNRESET);
  assert_true(got < 4000u * 4001u);
}

void handler_exception_becomes_one_err_line(void**) {
  TempDir d;
  EchoHandler h;
  ControlServer s(options(d), h);
  s.start();
  Client c(s.path());
  c.send("throw\nstatus\n");
  assert_string_equal(c.line().c_str(), "ERR internal error: boom");
  assert_string_equal(c.line().c_str(), "OK status");
}

void stale_socket_file_is_replaced(void**) {
  TempDir d;
  const ControlSocketOptions o = options(d);
  {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strcpy(a.sun_path, o.path.c_str());
    assert_int_equal(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ::close(fd);  // file stays, nobody listens: what a crash leaves behind
  }
  EchoHandler h;
  ControlServer s(o, h);
  s.start();
  Client c(s.path());
  c.send("x\n");
  assert_string_equal(c.line().c_str(), "OK x");
}

void second_server_on_a_live_socket_is_refused(void**) {
  TempDir d;
  EchoHandler h;
  ControlServer s(options(d), h);
  s.start();
  assert_string_equal(start_error(options(d)).c_str(),
                      ("control socket " + s.path() +
                       ": another process is listening on it (is crawl6d already running?)").c_str());
  Client c(s.path());  // the first one still works
  c.send("x\n");
  assert_string_equal(c.line().c_str(), "OK x");
}

void bad_paths_are_named(void**) {
  TempDir d;
  ControlSocketOptions o = options(d);
  std::ofstream(o.path) << "not a socket";
  assert_string_equal(start_error(o).c_str(),
                      ("control socket " + o.path + ": exists and is not a socket (remove it or pick another path)").c_str());
  assert_string_equal(io_test::slurp(o.path).c_str(), "not a socket");  // left alone

  o.path = d.path() + "/missing/control.sock";
  assert_string_equal(start_error(o).c_str(),
                      ("control socket " + o.path + ": directory " + d.path() +
                       "/missing does not exist (systemd creates it with RuntimeDirectory=crawl6)").c_str());
  o.path = "/" + std::string(120, 'p');
  assert_string_equal(start_error(o).c_str(), ("control socket path \"" + o.path + "\" is 121 bytes, allowed 1..106").c_str());
  o.path = "";
  expect_prefix(start_error(o), "control socket path \"\" is 0 bytes");
}

// A group the daemon's user may not chown to is a setup error (ControlSocketSetupError, which
// crawl6d turns into exit 78), not a plain runtime failure that systemd would restart. As root
// the case is made by dropping to nobody in a child; group "root" is one nobody is not in.
void a_group_the_user_may_not_chown_to_is_a_setup_error(void**) {
  TempDir d;
  ::chmod(d.path().c_str(), 0777);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::getuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) _exit(3);
    EchoHandler h;
    ControlSocketOptions o = options(d);
    o.group = "root";
    try {
      ControlServer s(o, h);
    } catch (const ControlSocketSetupError& e) {
      _exit(std::strstr(e.what(), "chown to group 'root'") ? 0 : 4);
    } catch (...) {
      _exit(5);
    }
    _exit(6);  // chown succeeded: this user is in group root
  }
  int status = 0;
  assert_int_equal(::waitpid(pid, &status, 0), pid);
  assert_true(WIFEXITED(status));
  if (WEXITSTATUS(status) == 6) {
    print_message("skipped: this user may chown to group root\n");
    skip();
  }
  assert_int_equal(WEXITSTATUS(status), 0);
}

void group_is_applied_or_missing_group_is_a_clear_warning(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  const group* own = ::getgrgid(::getgid());
  assert_non_null(own);
  o.group = own->gr_name;
  {
    ControlServer s(o, h);
    struct stat st{};
    assert_int_equal(::stat(o.path.c_str(), &st), 0);
    assert_int_equal(st.st_gid, ::getgid());
    assert_string_equal(s.warning().c_str(), "");
  }
  o.group = "crawl6-no-such-group";
  ControlServer s(o, h);
  assert_string_equal(s.warning().c_str(),
                      ("control socket " + o.path + ": group 'crawl6-no-such-group' does not exist, socket keeps the "
                       "daemon's group (create it: groupadd --system crawl6-no-such-group)").c_str());
  s.start();
  Client c(s.path());
  c.send("x\n");
  assert_string_equal(c.line().c_str(), "OK x");
}

// Every regular slot held by a client that sends nothing or half a line: stop still gets in.
void stop_gets_through_while_every_slot_is_held_by_idle_or_half_line_clients(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  ControlServer s(o, h);
  s.start();
  std::vector<std::unique_ptr<Client>> hogs;
  for (std::size_t i = 0; i < o.max_clients; ++i) {
    hogs.push_back(std::make_unique<Client>(s.path()));
    if (i % 2) continue;  // connects and sends nothing
    hogs.back()->send("x\n");
    assert_string_equal(hogs.back()->line().c_str(), "OK x");
    if (i % 4) hogs.back()->send("sta");  // half a line, never finished
  }
  ::usleep(100000);  // the silent ones are accepted too
  const auto t0 = std::chrono::steady_clock::now();
  Client stopper(s.path());
  stopper.send("stop\n");
  assert_string_equal(stopper.line().c_str(), "OK stop");
  assert_true(seconds_since(t0) < 1.0);
  Client off(s.path());
  off.send("off\n");
  assert_string_equal(off.line().c_str(), "OK off");
}

// One client pipelines 500 slow lines; another's stop is served within a few lines, not after
// the burst (round robin, one line per client per turn).
void a_pipelined_burst_does_not_delay_another_clients_stop(void**) {
  TempDir d;
  SlowHandler h;
  ControlServer s(options(d), h);
  s.start();
  Client burst(s.path());
  std::string lines;
  for (int i = 0; i < 500; ++i) lines += "stand\n";
  burst.send(lines);
  assert_string_equal(burst.line().c_str(), "OK stand");  // the burst is being served
  const auto t0 = std::chrono::steady_clock::now();
  Client stopper(s.path());
  stopper.send("stop\n");
  assert_string_equal(stopper.line().c_str(), "OK stop");
  const double latency_s = seconds_since(t0);
  // Before: after all 500 stands (2.5 s). Now within a few; generous bound for a loaded machine.
  if (h.stands_before_stop >= 250 || latency_s >= 1.0) {
    fail_msg("stop served after %d of 500 stands, %.3f s", h.stands_before_stop.load(), latency_s);
  }
  for (int i = 1; i < 500; ++i) assert_string_equal(burst.line().c_str(), "OK stand");
}

// Replies go out as they are made: a client that pipelines 1000 status lines (500 kB of
// replies, far past the pending-reply bound) and reads them all gets every reply.
void a_pipelining_client_that_reads_gets_every_reply(void**) {
  TempDir d;
  SlowHandler h;
  ControlServer s(options(d), h);
  s.start();
  Client c(s.path());
  std::string lines;
  for (int i = 0; i < 1000; ++i) lines += "status\n";
  c.send(lines);
  for (int i = 0; i < 1000; ++i) {
    const std::string l = c.line();
    if (l.size() != 503) fail_msg("reply %d: '%.20s' (%zu bytes)", i, l.c_str(), l.size());
  }
}

// Half a line left hanging gets one ERR and the connection closes; a line sent in pieces
// that ends in time is served.
void half_line_is_closed_after_the_half_line_timeout(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  o.half_line_timeout_s = 0.3;
  LogLines log;
  log.attach(o);
  ControlServer s(o, h);
  s.start();
  Client slow_typist(s.path());
  Client hanging(s.path());
  hanging.send("sta");
  slow_typist.send("sta");
  ::usleep(100000);
  slow_typist.send("tus\n");
  assert_string_equal(slow_typist.line().c_str(), "OK status");
  assert_string_equal(hanging.line().c_str(), "ERR request line not finished within 0.3 s (no newline): closing");
  assert_string_equal(hanging.line().c_str(), "<eof>");
  expect_logged(log, "request line not finished within 0.3 s, closed");
  slow_typist.send("x\n");
  assert_string_equal(slow_typist.line().c_str(), "OK x");
}

// Idleness is measured from the last request, not from the connect: a session that keeps
// sending outlives the idle timeout many times over.
void idle_client_is_closed_and_an_active_one_is_kept(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  o.idle_timeout_s = 0.3;
  LogLines log;
  log.attach(o);
  ControlServer s(o, h);
  s.start();
  Client idle(s.path());
  Client active(s.path());
  for (int i = 0; i < 12; ++i) {
    active.send("jog\n");
    assert_string_equal(active.line().c_str(), "OK jog");
    ::usleep(100000);
  }
  assert_string_equal(idle.line().c_str(), "<eof>");  // closed without a reply line
  expect_logged(log, "idle for 0.3 s, closed");
}

// Regular slots full: a newcomer takes the slot of the longest-idle client.
void full_server_evicts_its_longest_idle_client_for_a_newcomer(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  o.max_clients = 2;
  o.evict_idle_s = 0.2;
  LogLines log;
  log.attach(o);
  ControlServer s(o, h);
  s.start();
  Client a(s.path()), b(s.path());
  a.send("a\n");
  assert_string_equal(a.line().c_str(), "OK a");
  ::usleep(300000);
  b.send("b\n");  // b is busy again, a has been idle 0.3 s
  assert_string_equal(b.line().c_str(), "OK b");
  Client c(s.path());
  c.send("status\n");
  assert_string_equal(c.line().c_str(), "OK status");
  assert_string_equal(a.line().c_str(), "<eof>");
  b.send("b\n");
  assert_string_equal(b.line().c_str(), "OK b");
  expect_logged(log, "with every slot taken: closed to make room for client 3");
}

// Past the regular slots, only stop and off are served; anything else is told why.
void reserved_slot_serves_only_stop_and_off(void**) {
  TempDir d;
  EchoHandler h;
  ControlSocketOptions o = options(d);
  o.max_clients = 1;
  o.evict_idle_s = 100;
  ControlServer s(o, h);
  s.start();
  Client a(s.path());
  a.send("a\n");
  assert_string_equal(a.line().c_str(), "OK a");
  Client b(s.path());
  b.send("status\n");
  assert_string_equal(b.line().c_str(), "ERR too many clients (limit 1); a reserved connection takes only stop and off");
  assert_string_equal(b.line().c_str(), "<eof>");
  Client c(s.path());
  c.send(" stop\r\n");
  assert_string_equal(c.line().c_str(), "OK  stop\r");
  Client e(s.path());  // c was answered: its reserved slot gives way
  e.send("off\n");
  assert_string_equal(e.line().c_str(), "OK off");
  a.send("a\n");
  assert_string_equal(a.line().c_str(), "OK a");
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(serves_several_clients_with_pipelined_lines),
      cmocka_unit_test(socket_is_mode_0660_and_removed_at_stop),
      cmocka_unit_test(long_line_gets_one_err_and_the_rest_is_discarded),
      cmocka_unit_test(too_many_clients_are_told_and_closed),
      cmocka_unit_test(half_closed_client_gets_its_last_reply_and_others_are_unaffected),
      cmocka_unit_test(client_that_never_reads_is_dropped),
      cmocka_unit_test(handler_exception_becomes_one_err_line),
      cmocka_unit_test(stale_socket_file_is_replaced),
      cmocka_unit_test(second_server_on_a_live_socket_is_refused),
      cmocka_unit_test(bad_paths_are_named),
      cmocka_unit_test(group_is_applied_or_missing_group_is_a_clear_warning),
      cmocka_unit_test(a_group_the_user_may_not_chown_to_is_a_setup_error),
      cmocka_unit_test(stop_gets_through_while_every_slot_is_held_by_idle_or_half_line_clients),
      cmocka_unit_test(a_pipelined_burst_does_not_delay_another_clients_stop),
      cmocka_unit_test(a_pipelining_client_that_reads_gets_every_reply),
      cmocka_unit_test(half_line_is_closed_after_the_half_line_timeout),
      cmocka_unit_test(idle_client_is_closed_and_an_active_one_is_kept),
      cmocka_unit_test(full_server_evicts_its_longest_idle_client_for_a_newcomer),
      cmocka_unit_test(reserved_slot_serves_only_stop_and_off),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
