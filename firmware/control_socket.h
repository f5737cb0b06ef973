// Unix stream control socket: own thread, poll(2), several clients, one reply line per request.
//
// One thread serves every client, and a request can take the handler a while (the daemon
// waits up to a tick for the real-time core), so who gets served when is a safety question:
// `stop` or `off` from a new client must get through whatever the other clients do.
//  - Fair turns: one request line per client per turn, round robin, and a client whose next
//    line is stop/off/drive 0 0 goes first. A pipelined burst delays another client by about one line.
//  - Replies are sent as they are made. A client whose unsent replies pass
//    max_pending_reply_bytes is not served further until it reads; it is dropped only when
//    the socket has taken none of its replies for stalled_reader_timeout_s.
//  - Slots: max_clients regular clients plus reserved_clients connections for stop, off and drive 0 0
//    only. When the regular slots are full, a newcomer takes the slot of the client that has
//    been idle longest, if it has been idle evict_idle_s; else it gets a reserved slot.
//  - Timeouts count activity, not connection age: a line begun and not ended within
//    half_line_timeout_s, or no request for idle_timeout_s, closes the connection.
// Every connection the server ends for one of these reasons is logged with the reason.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>

namespace crawl6::firmware::control {

// What the server does with one complete request line (no '\n'); returns the reply line
// (no '\n'). Called from the server thread only, one line at a time.
class LineHandler {
 public:
  virtual ~LineHandler() = default;
  virtual std::string handle_line(std::string_view line) = 0;
  // The single reply to a request longer than the limit.
  virtual std::string too_long_reply(std::size_t max_line_bytes) = 0;
  // Lines served first and on the reserved slots (default: the protocol's stop, off and drive 0 0).
  virtual bool is_urgent(std::string_view line);
};

// A start-up failure that only a change of config or system setup can fix (path too long, not
// a socket, directory missing, group the user may not chown to): crawl6d exits 78 on it so
// systemd does not restart it in a loop (the unit's RestartPreventExitStatus=78).
struct ControlSocketSetupError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ControlSocketOptions {
  std::string path;            // /run/crawl6/control.sock
  std::string group;           // chown to this group; "" = leave as created
  mode_t mode = 0660;
  std::size_t max_line_bytes = 256;  // request bytes before '\n' (a trailing '\r' counts)
  std::size_t max_clients = 8;       // regular clients (any request)
  // Extra connections that take only urgent lines (stop, off): another request there gets
  // "ERR too many clients" and the connection is closed, as is a connection past these.
  // A reserved connection silent for half_line_timeout_s is closed, so it cannot be held.
  std::size_t reserved_clients = 1;
  // Replies queued for one client past this are not added to: its next request waits until
  // it reads, so one slow reader cannot make the server buffer without bound.
  std::size_t max_pending_reply_bytes = 64 * 1024;
  // A client with unsent replies that the socket has taken nothing from for this long does
  // not read: dropped. 10 s: far past any scheduling hiccup of a reader that does read.
  double stalled_reader_timeout_s = 10;
  // A request line begun and not finished within this is dropped (ERR, then close). Lines
  // come from programs or from a terminal that sends them whole at Enter; 5 s is far past
  // both, and short enough that half lines cannot hold slots for long.
  double half_line_timeout_s = 5;
  // No request for this long closes the connection (no reply: the client's next request
  // would read it as its answer; crawl6ctl reconnects). It reclaims slots of forgotten
  // connections; 10 min lets `crawl6ctl interactive` sit while someone reads a protractor.
  // A full server does not wait for it: see evict_idle_s.
  double idle_timeout_s = 600;
  // With the regular slots full, a newcomer takes the slot of the longest-idle client once
  // that one has been idle this long: a person between two keys of an interactive session
  // loses the slot only to a new client, and crawl6ctl reconnects on its next key.
  double evict_idle_s = 10;
  // Where the server says why it ended a connection; default: stderr, "crawl6d: " prefix.
  std::function<void(const std::string&)> log;
};

class ControlServer {
 public:
  // Creates, binds and listens (start-up; throws std::runtime_error naming the path and the
  // reason: path too long, directory missing, path is not a socket, another crawl6d is
  // listening). A stale socket file (nobody listening) is replaced. A missing group is not
  // fatal: warning() says so and the socket keeps the creator's group.
  ControlServer(const ControlSocketOptions& options, LineHandler& handler);
  ~ControlServer();  // stop(), close, unlink the socket file
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  void start();  // spawns the poll thread
  void stop();   // wakes and joins it; idempotent

  const std::string& path() const { return options_.path; }
  const std::string& warning() const { return warning_; }  // "" when none

 private:
  struct Impl;
  void run();

  ControlSocketOptions options_;
  LineHandler& handler_;
  std::string warning_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;  // eventfd: stop() writes, the poll loop exits
  std::thread thread_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crawl6::firmware::control
