// Control socket server: non-blocking fds, one poll loop, bounded buffers per client.
#include "firmware/control_socket.h"

#include "firmware/control_protocol.h"

#include <grp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <vector>

namespace crawl6::firmware::control {

namespace {

std::string sys_error(const std::string& what) { return what + ": " + std::strerror(errno); }

// The socket is bound at path + "~" and renamed into place once it listens, so a client that
// sees the file can connect (no window where connect() is refused); hence one byte less.
constexpr const char* kStagingSuffix = "~";
constexpr std::size_t kMaxPathBytes = sizeof(sockaddr_un::sun_path) - 2;

// Address of `path`; callers check the length first (check_path_length).
sockaddr_un make_address(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

void check_path_length(const std::string& path) {
  if (path.empty() || path.size() > kMaxPathBytes) {
    throw ControlSocketSetupError("control socket path \"" + path + "\" is " + std::to_string(path.size()) +
                             " bytes, allowed 1.." + std::to_string(kMaxPathBytes));
  }
}

std::string parent_dir(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// An existing socket file is either a live daemon (refuse) or left over from a crash (replace).
void clear_stale_socket(const std::string& path, const sockaddr_un& addr) {
  struct stat st{};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw std::runtime_error(sys_error("control socket " + path));
  }
  if (!S_ISSOCK(st.st_mode)) {
    throw ControlSocketSetupError("control socket " + path + ": exists and is not a socket (remove it or pick another path)");
  }
  const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (probe < 0) throw std::runtime_error(sys_error("control socket probe"));
  const int rc = ::connect(probe, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
  const int err = errno;
  ::close(probe);
  if (rc == 0) {
    throw std::runtime_error("control socket " + path + ": another process is listening on it (is crawl6d already running?)");
  }
  if (err != ECONNREFUSED) {
    errno = err;
    throw std::runtime_error(sys_error("control socket " + path + ": probing existing socket"));
  }
  if (::unlink(path.c_str()) != 0) throw std::runtime_error(sys_error("control socket " + path + ": removing stale socket"));
}

using Clock = std::chrono::steady_clock;

// Bytes read ahead of the line being served; past this the server stops reading the client,
// whose writes then block: a burst waits in its own socket, not in the server.
constexpr std::size_t kReadAheadBytes = 4096;

// A request as read: its text, or a stand-in for a line over the limit (answered in its place).
struct Request {
  std::string text;
  bool too_long = false;
};

struct Client {
  int fd = -1;
  std::string who;                // "client 3 (pid 123, uid 1000)" for the log
  std::deque<Request> requests;   // whole lines read, not yet served
  std::size_t request_bytes = 0;
  std::string partial;            // the line being received
  std::string out;                // replies not yet sent
  bool reserved = false;          // on a reserved slot: urgent lines only
  bool discarding = false;        // inside an over-long line: drop until '\n'
  bool read_closed = false;       // peer sent EOF; close once served and flushed
  bool close_after_flush = false;
  bool dead = false;
  Clock::time_point last_request;  // connect, or the last line served
  Clock::time_point line_started;  // when the server began waiting for the rest of a line
  bool waiting_for_line = false;
  Clock::time_point last_drain;    // the socket last took reply bytes, or out became non-empty

  // Nothing asked and nothing owed: what idle means.
  bool idle() const {
    return requests.empty() && partial.empty() && !discarding && out.empty() && !read_closed;
  }
};

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

Clock::duration to_duration(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

}  // namespace

struct ControlServer::Impl {
  std::vector<Client> clients;
  std::size_t next_turn = 0;  // round robin: the client scanned first for the next line
  std::uint64_t accepted = 0;
};

bool LineHandler::is_urgent(std::string_view line) { return is_urgent_request(line); }

ControlServer::ControlServer(const ControlSocketOptions& options, LineHandler& handler)
    : options_(options), handler_(handler), impl_(std::make_unique<Impl>()) {
  check_path_length(options_.path);
  const std::string staging = options_.path + kStagingSuffix;
  const sockaddr_un addr = make_address(options_.path);
  const sockaddr_un staged = make_address(staging);
  bool bound = false;
  bool renamed = false;
  try {
    clear_stale_socket(options_.path, addr);
    ::unlink(staging.c_str());  // left by a crash between bind and rename; ENOENT is fine
    listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) throw std::runtime_error(sys_error("control socket"));
    if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&staged), sizeof staged) != 0) {
      if (errno == ENOENT) {
        throw ControlSocketSetupError("control socket " + options_.path + ": directory " + parent_dir(options_.path) +
                                 " does not exist (systemd creates it with RuntimeDirectory=crawl6)");
      }
      throw std::runtime_error(sys_error("control socket " + options_.path + ": bind"));
    }
    bound = true;
    // Unix sockets take their permissions from the file; chmod before anyone can connect.
    if (::chmod(staging.c_str(), options_.mode) != 0) {
      throw std::runtime_error(sys_error("control socket " + options_.path + ": chmod"));
    }
    if (!options_.group.empty()) {
      std::vector<char> buf(16384);
      group gr{};
      group* found = nullptr;
      const int rc = ::getgrnam_r(options_.group.c_str(), &gr, buf.data(), buf.size(), &found);
      if (rc != 0 || !found) {
        warning_ = "control socket " + options_.path + ": group '" + options_.group +
                   "' does not exist, socket keeps the daemon's group (create it: groupadd --system " +
                   options_.group + ")";
      } else if (::chown(staging.c_str(), static_cast<uid_t>(-1), found->gr_gid) != 0) {
        // EPERM: the daemon's user is not in that group. A restart cannot fix it: the config
        // (control.socket_group) or the user's groups must change.
        throw ControlSocketSetupError(sys_error("control socket " + options_.path + ": chown to group '" +
                                                options_.group + "'") +
                                      " (is the daemon's user a member of it?)");
      }
    }
    if (::listen(listen_fd_, 16) != 0) throw std::runtime_error(sys_error("control socket " + options_.path + ": listen"));
    if (::rename(staging.c_str(), options_.path.c_str()) != 0) {
      throw std::runtime_error(sys_error("control socket " + options_.path + ": rename from " + staging));
    }
    renamed = true;
    wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd_ < 0) throw std::runtime_error(sys_error("control socket eventfd"));
  } catch (...) {
    if (listen_fd_ >= 0) ::close(listen_fd_);
    if (bound) {
      ::unlink(staging.c_str());
      if (renamed) ::unlink(options_.path.c_str());
    }
    throw;
  }
}

ControlServer::~ControlServer() {
  stop();
  for (Client& c : impl_->clients) ::close(c.fd);
  ::close(listen_fd_);
  ::close(wake_fd_);
  ::unlink(options_.path.c_str());
}

void ControlServer::start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
}

void ControlServer::stop() {
  if (!thread_.joinable()) return;
  const std::uint64_t one = 1;
  // eventfd writes of 8 bytes cannot be short; failure would mean a bad fd (a bug).
  if (::write(wake_fd_, &one, sizeof one) != sizeof one) std::abort();
  thread_.join();
}

namespace {

// Sends what the socket takes now; never blocks.
void flush(Client& c, Clock::time_point now) {
  while (!c.out.empty()) {
    const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) c.dead = true;  // EPIPE, ECONNRESET
      return;
    }
    c.out.erase(0, static_cast<std::size_t>(n));
    c.last_drain = now;
  }
}

// The peer closed its socket (not only its writing side): nothing sent can be read.
bool peer_gone(int fd) {
  pollfd p{fd, 0, 0};
  return ::poll(&p, 1, 0) == 1 && (p.revents & (POLLHUP | POLLERR));
}

std::string peer_text(int fd, std::uint64_t n) {
  std::string who = "client " + std::to_string(n);
  ucred cred{};
  socklen_t len = sizeof cred;
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
    who += " (pid " + std::to_string(cred.pid) + ", uid " + std::to_string(cred.uid) + ")";
  }
  return who;
}

}  // namespace

void ControlServer::run() {
  std::vector<pollfd> fds;
  std::vector<Client>& clients = impl_->clients;
  const auto log = [&](const std::string& text) {
    if (options_.log) {
      options_.log("control socket: " + text);
    } else {
      std::fprintf(stderr, "crawl6d: control socket: %s\n", text.c_str());
    }
  };
  // A handler exception must not end the thread (and with it the daemon): one ERR line.
  const auto answer = [&](const std::string& line) {
    try {
      return handler_.handle_line(line);
    } catch (const std::exception& e) {
      return std::string("ERR internal error: ") + e.what();
    }
  };
  const auto urgent = [&](const std::string& line) {
    try {
      return handler_.is_urgent(line);
    } catch (const std::exception&) {
      return false;
    }
  };
  const auto queue = [&](Client& c, const std::string& reply, Clock::time_point now) {
    if (c.out.empty()) c.last_drain = now;  // the stall clock starts with the first unsent byte
    c.out += reply;
    c.out += '\n';
  };
  const std::string too_many = "ERR too many clients (limit " + std::to_string(options_.max_clients) + ")";

  // Serves the first request of `c`.
  const auto serve_one = [&](Client& c, Clock::time_point now) {
    const Request r = std::move(c.requests.front());
    c.requests.pop_front();
    c.request_bytes -= r.text.size();
    c.last_request = now;
    if (r.too_long) {
      queue(c, handler_.too_long_reply(options_.max_line_bytes), now);
    } else if (c.reserved && !urgent(r.text)) {
      queue(c, too_many + "; a reserved connection takes only stop and off", now);
      c.close_after_flush = true;
      log(c.who + " on a reserved slot sent a request other than stop/off: told too many clients, closing");
    } else {
      queue(c, answer(r.text), now);
    }
    flush(c, Clock::now());
  };
  const auto push_request = [](Client& c, Request r) {
    c.request_bytes += r.text.size();
    c.requests.push_back(std::move(r));
  };
  // Moves bytes from the socket into whole requests while there is room (read-ahead bound).
  const auto read_some = [&](Client& c) {
    char buf[4096];
    while (!c.dead && !c.read_closed && c.request_bytes + c.partial.size() < kReadAheadBytes) {
      const std::size_t room = std::min(sizeof buf, kReadAheadBytes - c.request_bytes - c.partial.size());
      const ssize_t n = ::recv(c.fd, buf, room, MSG_DONTWAIT);
      if (n > 0) {
        for (ssize_t i = 0; i < n; ++i) {
          const char ch = buf[i];
          if (c.discarding) {
            if (ch == '\n') c.discarding = false;
          } else if (ch == '\n') {
            push_request(c, Request{std::move(c.partial), false});
            c.partial.clear();
          } else if (c.partial.size() >= options_.max_line_bytes) {
            c.partial.clear();
            push_request(c, Request{"", true});
            c.discarding = true;
          } else {
            c.partial += ch;
          }
        }
        continue;
      }
      if (n == 0) {
        // A last request without '\n' still gets its reply (e.g. printf 'status' | nc -U).
        if (!c.partial.empty()) push_request(c, Request{std::move(c.partial), false});
        c.partial.clear();
        c.discarding = false;
        c.read_closed = true;
      } else if (errno == EINTR) {
        continue;
      } else if (errno != EAGAIN && errno != EWOULDBLOCK) {
        c.dead = true;
      }
      break;
    }
  };
  // Ends the connection of `c` for `why` (logged).
  const auto drop = [&](Client& c, const std::string& why) {
    log(c.who + ": " + why);
    c.dead = true;
  };
  // Whether `c` has a request the server may serve now (its reader keeps up).
  const auto servable = [&](const Client& c) {
    return !c.dead && !c.close_after_flush && !c.requests.empty() && c.out.size() < options_.max_pending_reply_bytes;
  };
  const auto seconds_to = [](Clock::time_point deadline, Clock::time_point now) {
    return std::max(0.0, seconds_between(now, deadline));
  };

  for (;;) {
    Clock::time_point now = Clock::now();
    // Timers, and the earliest one still running (the poll timeout).
    double wait_s = -1;
    const auto until = [&](Clock::time_point deadline) {
      const double left = seconds_to(deadline, now);
      if (wait_s < 0 || left < wait_s) wait_s = left;
      return left <= 0;
    };
    bool work = false;
    for (Client& c : clients) {
      if (c.dead) continue;
      const bool waiting = !c.read_closed && c.requests.empty() && (!c.partial.empty() || c.discarding);
      if (waiting && !c.waiting_for_line) c.line_started = now;
      c.waiting_for_line = waiting;
      if (waiting && until(c.line_started + to_duration(options_.half_line_timeout_s))) {
        queue(c, "ERR request line not finished within " + seconds_text(options_.half_line_timeout_s) +
                     " (no newline): closing", now);
        flush(c, now);
        drop(c, "request line not finished within " + seconds_text(options_.half_line_timeout_s) + ", closed");
        continue;
      }
      if (!c.out.empty() && until(c.last_drain + to_duration(options_.stalled_reader_timeout_s))) {
        drop(c, "not reading its replies (" + std::to_string(c.out.size()) + " bytes unsent for " +
                    seconds_text(options_.stalled_reader_timeout_s) + "), dropped");
        continue;
      }
      const double idle_limit_s = c.reserved ? options_.half_line_timeout_s : options_.idle_timeout_s;
      // A request already in the socket is activity: look before closing.
      if (c.idle() && seconds_to(c.last_request + to_duration(idle_limit_s), now) <= 0) read_some(c);
      if (c.idle() && until(c.last_request + to_duration(idle_limit_s))) {
        drop(c, std::string("idle for ") + seconds_text(idle_limit_s) + (c.reserved ? " on a reserved slot" : "") +
                    ", closed");
        continue;
      }
      if (servable(c)) work = true;
    }
    // Gone clients leave before newcomers are counted.
    for (std::size_t k = 0; k < clients.size();) {
      if (clients[k].dead) {
        ::close(clients[k].fd);
        clients.erase(clients.begin() + static_cast<std::ptrdiff_t>(k));
        if (impl_->next_turn > k) --impl_->next_turn;
      } else {
        ++k;
      }
    }

    fds.clear();
    fds.push_back({wake_fd_, POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const Client& c : clients) {
      const bool room = c.request_bytes + c.partial.size() < kReadAheadBytes;
      short ev = c.read_closed || !room || c.close_after_flush ? 0 : POLLIN;
      if (!c.out.empty()) ev |= POLLOUT;
      fds.push_back({c.fd, ev, 0});
    }
    int timeout_ms = -1;
    if (work) {
      timeout_ms = 0;
    } else if (wait_s >= 0) {
      timeout_ms = static_cast<int>(std::ceil(wait_s * 1000));
    }
    if (::poll(fds.data(), fds.size(), timeout_ms) < 0) {
      if (errno == EINTR) continue;
      break;  // EFAULT/EINVAL/ENOMEM: nothing sensible left to do in this thread
    }
    if (fds[0].revents) break;
    now = Clock::now();

    for (std::size_t k = 0; k < clients.size(); ++k) {
      Client& c = clients[k];
      const short rev = fds[k + 2].revents;
      if (rev & (POLLIN | POLLHUP | POLLERR)) read_some(c);
      if (!c.dead && (rev & (POLLOUT | POLLERR | POLLHUP))) flush(c, now);
    }

    if (fds[1].revents & POLLIN) {
      for (;;) {
        const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) break;  // EAGAIN, or a client that vanished before accept
        Client c;
        c.fd = fd;
        c.who = peer_text(fd, ++impl_->accepted);
        c.last_request = c.last_drain = now;
        // Bytes a client sent before this turn count: a stop already on its way is not idle.
        // Likewise a client that has hung up with nothing left to answer, or closed for good
        // (its pending replies could not be read), is gone already.
        for (Client& o : clients) {
          if (!o.dead) read_some(o);
          if (o.read_closed && ((o.requests.empty() && o.out.empty()) || peer_gone(o.fd))) o.dead = true;
        }
        std::size_t regular = 0, reserved = 0;
        Client* idlest = nullptr;        // regular, idle longest
        Client* spare_reserved = nullptr;  // reserved, with nothing asked or owed
        for (Client& o : clients) {
          if (o.dead) continue;
          (o.reserved ? reserved : regular) += 1;
          if (!o.reserved && o.idle() && (!idlest || o.last_request < idlest->last_request)) idlest = &o;
          if (o.reserved && o.requests.empty() && o.out.empty()) spare_reserved = &o;
        }
        if (regular >= options_.max_clients && idlest &&
            seconds_between(idlest->last_request, now) >= options_.evict_idle_s) {
          drop(*idlest, "idle for " + seconds_text(std::floor(seconds_between(idlest->last_request, now))) +
                            " with every slot taken: closed to make room for " + c.who);
          --regular;
        }
        if (regular >= options_.max_clients) {
          // A reserved slot is for one urgent request: one that has been answered, or has
          // none complete yet, gives way, so holding a reserved slot cannot lock stop out.
          if (reserved >= options_.reserved_clients && spare_reserved && options_.reserved_clients > 0) {
            drop(*spare_reserved, "on a reserved slot with no request pending: closed to make room for " + c.who);
            --reserved;
          }
          if (reserved >= options_.reserved_clients) {
            const std::string msg = too_many + "\n";
            // Best effort: the socket buffer of a fresh connection always holds one line.
            (void)!::send(fd, msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
            ::close(fd);
            log(c.who + ": refused, every slot taken (" + std::to_string(options_.max_clients) + " + " +
                std::to_string(options_.reserved_clients) + " reserved)");
            continue;
          }
          c.reserved = true;
        }
        clients.push_back(std::move(c));
        read_some(clients.back());  // a request sent with the connect is served this turn
      }
    }

    // One request of one client per turn, round robin, stop/off first; then poll again so a
    // newcomer is heard after at most one request of anybody else.
    const std::size_t n = clients.size();
    std::size_t pick = n;
    for (std::size_t i = 0; i < n && pick == n; ++i) {
      const std::size_t k = (impl_->next_turn + i) % n;
      if (servable(clients[k]) && !clients[k].requests.front().too_long && urgent(clients[k].requests.front().text)) {
        pick = k;
      }
    }
    for (std::size_t i = 0; i < n && pick == n; ++i) {
      const std::size_t k = (impl_->next_turn + i) % n;
      if (servable(clients[k])) pick = k;
    }
    if (pick < n) {
      serve_one(clients[pick], now);
      impl_->next_turn = pick + 1;
    }
    for (Client& c : clients) {
      if ((c.read_closed && c.requests.empty() && c.out.empty()) || (c.close_after_flush && c.out.empty())) {
        c.dead = true;
      }
    }
  }
}

}  // namespace crawl6::firmware::control
