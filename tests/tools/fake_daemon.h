// In-test stand-in for crawl6d's control socket: records request lines, answers from a script.
#pragma once

#include "tests/support/test_helpers.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace crawl6::test {

// TempDir: tests/support/test_helpers.h

// Reply script: request line -> reply line (no '\n'). Two magic replies let tests break
// framing on purpose: kSilent sends nothing (client must time out), kClose hangs up.
inline const std::string kSilent = "\x01silent";
inline const std::string kClose = "\x01close";

// Runs in a forked child process, not a thread: the client then has a real peer process and
// no locking is needed. (This machine's qemu-arm kills forked children and crashes on threads,
// so tests using it are HOST_ONLY.) The child reports each request line (before answering it)
// and each accepted connection through a pipe, so lines() is complete once the client has its reply.
// The script runs in the child: state it changes is not seen by the test, and changes the
// test makes after construction are not seen by the script.
class FakeDaemon {
 public:
  using Script = std::function<std::string(const std::string& line)>;

  FakeDaemon(std::string path, Script script) : path_(std::move(path)) {
    const int listen_fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    ::unlink(path_.c_str());
    if (::bind(listen_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listen_fd, 8) != 0) {
      throw std::runtime_error("fake daemon cannot listen on " + path_ + ": " + std::strerror(errno));
    }
    int report[2];
    if (::pipe(report) != 0) throw std::runtime_error("pipe failed");
    std::fflush(nullptr);  // nothing buffered may be written twice
    pid_ = ::fork();
    if (pid_ == 0) {
      // A failing CMocka assertion longjmps past ~FakeDaemon: die with the test process, and
      // keep no copy of its stdout/stderr, or ctest would wait on the pipe until its timeout.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int null_fd = ::open("/dev/null", O_WRONLY);
      ::dup2(null_fd, 1);
      ::dup2(null_fd, 2);
      ::close(report[0]);
      serve(listen_fd, report[1], script);
      ::_exit(0);
    }
    ::close(listen_fd);  // the child owns it; the socket file stays until unlink
    ::close(report[1]);
    report_fd_ = report[0];
    ::fcntl(report_fd_, F_SETFL, O_NONBLOCK);
  }
  ~FakeDaemon() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    ::close(report_fd_);
    ::unlink(path_.c_str());
  }
  FakeDaemon(const FakeDaemon&) = delete;
  FakeDaemon& operator=(const FakeDaemon&) = delete;

  std::vector<std::string> lines() {
    drain();
    return lines_;
  }
  int connections() {
    drain();
    return connections_;
  }

 private:
  void drain() {
    char tmp[4096];
    ssize_t n;
    while ((n = ::read(report_fd_, tmp, sizeof tmp)) > 0) pending_.append(tmp, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = pending_.find('\n')) != std::string::npos) {
      const std::string rec = pending_.substr(0, nl);
      pending_.erase(0, nl + 1);
      if (rec == "C") ++connections_;
      else lines_.push_back(rec.substr(2));  // "L <line>"
    }
  }

  static void report(int fd, const std::string& rec) {
    const std::string out = rec + "\n";
    (void)!::write(fd, out.data(), out.size());
  }

  // One client at a time is all crawl6ctl ever opens.
  static void serve(int listen_fd, int report_fd, const Script& script) {
    int client = -1;
    std::string buf;
    for (;;) {
      pollfd fds[2] = {{listen_fd, POLLIN, 0}, {client, POLLIN, 0}};
      if (::poll(fds, client >= 0 ? 2 : 1, -1) < 0) continue;
      if (fds[0].revents & POLLIN) {
        const int c = ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
        if (c >= 0) {
          if (client >= 0) ::close(client);
          client = c;
          buf.clear();
          report(report_fd, "C");
        }
        continue;
      }
      if (client < 0 || !fds[1].revents) continue;
      char tmp[512];
      const ssize_t n = ::read(client, tmp, sizeof tmp);
      if (n <= 0) {
        ::close(client);
        client = -1;
        continue;
      }
      buf.append(tmp, static_cast<std::size_t>(n));
      std::size_t nl;
      while (client >= 0 && (nl = buf.find('\n')) != std::string::npos) {
        const std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        report(report_fd, "L " + line);
        const std::string reply = script(line);
        if (reply == kSilent) continue;
        if (reply == kClose) {
          ::close(client);
          client = -1;
          break;
        }
        const std::string out = reply + "\n";
        (void)!::send(client, out.data(), out.size(), MSG_NOSIGNAL);
      }
    }
  }

  std::string path_;
  pid_t pid_ = -1;
  int report_fd_ = -1;
  std::string pending_;
  std::vector<std::string> lines_;
  int connections_ = 0;
};

}  // namespace crawl6::test
