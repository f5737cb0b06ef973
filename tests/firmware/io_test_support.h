// Shared fixtures of the io tests (config, calibration, socket): temp dirs, files, error capture.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/config.h"
#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro
#include "tests/support/source_tree.h"

namespace io_test {

using crawl6::test::slurp;
using crawl6::test::source_dir;

using crawl6::test::TempDir;  // tests/support/test_helpers.h

// The ConfigError text of parse(text), or "" when it parses.
template <typename Parse>
std::string config_error_of(Parse parse, const std::string& text) {
  try {
    parse(text);
  } catch (const crawl6::firmware::ConfigError& e) {
    return e.what();
  }
  return "";
}

template <typename Parse>
void expect_config_error(Parse parse, const std::string& text, const std::string& message) {
  const std::string got = config_error_of(parse, text);
  if (got != message) {
    print_error("expected \"%s\"\n     got \"%s\"\n", message.c_str(), got.c_str());
    fail();
  }
}

// A blocking client of a Unix stream socket that reads reply lines.
class Client {
 public:
  explicit Client(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strcpy(a.sun_path, path.c_str());
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) fail_msg("connect: %s", std::strerror(errno));
  }
  ~Client() { ::close(fd_); }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  void send(const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::send(fd_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
      if (n <= 0) fail_msg("send: %s", std::strerror(errno));
      off += static_cast<std::size_t>(n);
    }
  }
  // Next reply line, "<eof>" when the server closed, "<timeout>" after 3 s.
  std::string line() {
    for (;;) {
      const std::size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 3000) != 1) return "<timeout>";
      char b[65536];
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n <= 0) return "<eof>";
      buf_.append(b, static_cast<std::size_t>(n));
    }
  }
  void shutdown_write() { ::shutdown(fd_, SHUT_WR); }
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  std::string buf_;
};

}  // namespace io_test
