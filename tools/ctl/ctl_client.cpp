// Control socket client: errno -> the fix the user needs, poll(2) deadlines, one line per reply.
#include "tools/ctl/ctl_client.h"

#include <grp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

namespace crawl6::ctl {

namespace {

constexpr const char* kStartHint = "start it: systemctl start crawl6";

std::string errno_text(int e) { return std::string(std::strerror(e)) + " (errno " + std::to_string(e) + ")"; }

// Milliseconds left until `deadline`, never negative.
int remaining_ms(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

ReachError connect_error_kind(int e, bool is_socket) {
  switch (e) {
    case ENOENT:
    case ENOTDIR: return ReachError::not_running;
    case EACCES:
    case EPERM: return ReachError::permission;
    case ECONNREFUSED: return is_socket ? ReachError::stale_socket : ReachError::not_a_socket;
    case ENAMETOOLONG: return ReachError::path_too_long;
    case ETIMEDOUT: return ReachError::timeout;
    default: return ReachError::io;
  }
}

std::string socket_group_of(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    const std::size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
    if (::stat(dir.c_str(), &st) != 0) return "";
  }
  std::vector<char> buf(16384);
  group gr{};
  group* found = nullptr;
  if (::getgrgid_r(st.st_gid, &gr, buf.data(), buf.size(), &found) == 0 && found) return found->gr_name;
  return std::to_string(st.st_gid);
}

std::string connect_error_message(int e, const std::string& path, bool is_socket, const std::string& group) {
  switch (connect_error_kind(e, is_socket)) {
    case ReachError::not_running:
      return "crawl6d is not running (no socket at " + path + "); " + kStartHint;
    case ReachError::permission:
      if (group.empty()) return "permission denied on " + path + ": join the group that owns it, then log in again";
      return "permission denied on " + path + ": join group " + group + " (sudo usermod -aG " + group +
             " $USER, then log in again)";
    case ReachError::stale_socket:
      return "crawl6d is not running (" + path + " is a stale socket, nobody is listening); " + kStartHint;
    case ReachError::not_a_socket:
      return path + " is not a socket (is --socket right? the daemon's is /run/crawl6/control.sock)";
    case ReachError::path_too_long:
      return "socket path " + path + " is longer than " + std::to_string(sizeof(sockaddr_un::sun_path) - 1) +
             " bytes";
    default: break;
  }
  if (e == EAGAIN) return "crawl6d is busy (" + path + " backlog full); try again";
  return "cannot connect to " + path + ": " + errno_text(e);
}

Reply parse_reply(std::string_view line) {
  Reply r;
  if (line == "OK" || line.substr(0, 3) == "OK ") {
    r.ok = true;
    r.text = std::string(line.size() > 3 ? line.substr(3) : std::string_view());
    return r;
  }
  if (line == "ERR" || line.substr(0, 4) == "ERR ") {
    r.text = std::string(line.size() > 4 ? line.substr(4) : std::string_view());
    return r;
  }
  std::string shown(line.substr(0, 80));
  throw ClientError(ReachError::protocol,
                    "crawl6d sent a reply that is neither OK nor ERR: '" + shown + (line.size() > 80 ? "...'" : "'"));
}

Connection::Connection(const std::string& path, int timeout_ms) : path_(path), timeout_ms_(timeout_ms) {
  if (path.empty() || path.size() >= sizeof(sockaddr_un::sun_path)) {
    throw ClientError(ReachError::path_too_long, connect_error_message(ENAMETOOLONG, path, false, ""));
  }
  connect_socket();
}

void Connection::connect_socket() {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string& path = path_;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw ClientError(ReachError::io, "cannot create a Unix socket: " + errno_text(errno));
  // A local connect completes or fails at once (EAGAIN only when the backlog is full), so
  // the timeout governs replies, not the connect.
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    struct stat st {};
    const bool is_socket = ::lstat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode);
    ::close(fd_);
    fd_ = -1;
    const std::string group = connect_error_kind(e, is_socket) == ReachError::permission ? socket_group_of(path) : "";
    throw ClientError(connect_error_kind(e, is_socket), connect_error_message(e, path, is_socket, group));
  }
}

Connection::~Connection() {
  if (fd_ >= 0) ::close(fd_);
}

void Connection::drain_closed() {
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT)) > 0) pending_.append(buf, static_cast<std::size_t>(n));
}

std::string Connection::checked(std::string reply) const {
  if (!reply.empty() && reply.back() == '\r') reply.pop_back();
  if (reply.rfind("ERR too many clients", 0) == 0) {
    throw ClientError(ReachError::busy, "crawl6d on " + path_ + " refused the connection: " + reply.substr(4) +
                                            "; close another crawl6ctl session (idle ones give way to a new one "
                                            "after a few seconds) and try again");
  }
  return reply;
}

std::string Connection::exchange(std::string_view line) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms_);
  std::string out(line);
  out += '\n';
  std::size_t sent = 0;
  bool reopened = false;
  while (sent < out.size()) {
    // MSG_NOSIGNAL: a daemon that went away must give an error message, not kill us by SIGPIPE.
    const ssize_t n = ::send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EPIPE || errno == ECONNRESET) {
        drain_closed();
        const std::size_t nl = pending_.find('\n');
        if (nl != std::string::npos) {  // the daemon said why before closing
          std::string reply = pending_.substr(0, nl);
          pending_.erase(0, nl + 1);
          return checked(std::move(reply));
        }
        if (sent == 0 && exchanges_ > 0 && !reopened && pending_.empty()) {
          ::close(fd_);
          fd_ = -1;
          connect_socket();
          reopened = true;
          continue;
        }
        throw ClientError(ReachError::closed, "crawl6d closed the connection on " + path_ + " (daemon stopping?)");
      }
      throw ClientError(ReachError::io, "cannot send to " + path_ + ": " + errno_text(errno));
    }
    sent += static_cast<std::size_t>(n);
  }
  ++exchanges_;
  for (;;) {
    const std::size_t nl = pending_.find('\n');
    if (nl != std::string::npos) {
      std::string reply = pending_.substr(0, nl);
      pending_.erase(0, nl + 1);
      return checked(std::move(reply));
    }
    pollfd p{fd_, POLLIN, 0};
    const int ms = remaining_ms(deadline);
    const int r = ms > 0 ? ::poll(&p, 1, ms) : 0;
    if (r < 0) {
      if (errno == EINTR) continue;
      throw ClientError(ReachError::io, "poll on " + path_ + " failed: " + errno_text(errno));
    }
    if (r == 0) {
      throw ClientError(ReachError::timeout, "no reply from crawl6d on " + path_ + " within " +
                                                 std::to_string(timeout_ms_) + " ms (is the daemon hung?)");
    }
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      // A reset is the daemon going away, reported like an orderly close below.
      if (errno != ECONNRESET) {
        throw ClientError(ReachError::io, "cannot read from " + path_ + ": " + errno_text(errno));
      }
    }
    if (n <= 0) {
      throw ClientError(ReachError::closed,
                        "crawl6d closed the connection on " + path_ + " before replying (daemon stopping?)");
    }
    pending_.append(buf, static_cast<std::size_t>(n));
  }
}

}  // namespace crawl6::ctl
