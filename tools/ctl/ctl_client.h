// crawl6ctl's side of the control socket: connect, send one line, read one reply line, clear errors.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace crawl6::ctl {

// Why the daemon could not be reached; every kind maps to exit code 3.
enum class ReachError {
  not_running,     // no socket file (ENOENT/ENOTDIR)
  permission,      // EACCES/EPERM: not in the socket's group
  stale_socket,    // ECONNREFUSED on a socket file nobody listens on
  not_a_socket,    // the path exists but is something else
  path_too_long,   // longer than sun_path
  timeout,         // connect or reply took longer than the timeout
  closed,          // daemon closed the connection before a whole reply line
  busy,            // daemon refused the connection: it serves its maximum of clients
  io,              // any other syscall failure
  protocol,        // reply neither "OK..." nor "ERR..."
};

class ClientError : public std::runtime_error {
 public:
  ClientError(ReachError kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ReachError kind() const { return kind_; }

 private:
  ReachError kind_;
};

// The message for a failed connect(2) to `path` with `errno_value`. Pure; `is_socket` tells
// whether the path names a socket (lstat), which separates "stale" from "not a socket";
// `group` is the group whose members may connect (socket_group_of), named in the EACCES hint.
std::string connect_error_message(int errno_value, const std::string& path, bool is_socket,
                                  const std::string& group);
// The group of the socket file, or of its directory when the file cannot be looked at (the
// directory is what denies then); a gid number when it has no name, "" when neither is known.
std::string socket_group_of(const std::string& path);
ReachError connect_error_kind(int errno_value, bool is_socket);

// A reply line split into its verdict and text: "OK 12" -> {true, "12"},
// "ERR walk: unknown gait" -> {false, "walk: unknown gait"}.
struct Reply {
  bool ok = false;
  std::string text;
};

// Throws ClientError(protocol) for anything else (names the line).
Reply parse_reply(std::string_view line);

// One connection; several requests may share it (interactive mode, calib check). Not copyable.
class Connection {
 public:
  // Connects within timeout_ms; throws ClientError with the mapped message.
  Connection(const std::string& path, int timeout_ms);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Sends `line` + '\n' and returns the reply line (without '\n'), waiting at most
  // timeout_ms for it. Throws ClientError (timeout, closed, io, busy). What the daemon sent
  // before closing is read before anything is reported, so its "ERR too many clients" is
  // what the user sees. A connection the daemon closed since the last exchange (idle, or
  // its slot given to a newcomer) is opened again once: the daemon read nothing of the line
  // (the send failed with EPIPE), so sending it again cannot run it twice.
  std::string exchange(std::string_view line);
  // exchange() + parse_reply().
  Reply request(std::string_view line) { return parse_reply(exchange(line)); }

  const std::string& path() const { return path_; }

 private:
  void connect_socket();
  // Reads what the daemon sent before it closed, without waiting.
  void drain_closed();
  // "ERR too many clients ..." -> ClientError(busy); anything else is returned.
  std::string checked(std::string reply) const;

  std::string path_;
  int timeout_ms_;
  int fd_ = -1;
  int exchanges_ = 0;
  std::string pending_;  // bytes read past the last reply line
};

}  // namespace crawl6::ctl
