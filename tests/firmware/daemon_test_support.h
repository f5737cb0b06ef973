// crawl6d as a child process on the sim HAL: spawn with a temp config and socket, wait for its
// exit, talk to its control socket (request/status), and kill what a failed test left running.
//
// CRAWL6D_PATH (the binary) is a compile definition of each test that includes this.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/firmware/io_test_support.h"

namespace daemon_test {

using io_test::Client;
using io_test::source_dir;
using io_test::TempDir;

// Every daemon a test started. A failing assertion longjmps out of the test (no destructors),
// so the per-test teardown kills whatever is still running instead.
inline std::vector<pid_t> g_daemons;

inline int kill_leftover_daemons(void**) {
  for (pid_t p : g_daemons) {
    if (kill(p, SIGKILL) == 0) waitpid(p, nullptr, 0);
  }
  g_daemons.clear();
  return 0;
}

// Runs crawl6d with `args`, stderr to `log`; returns the pid.
inline pid_t spawn(const std::vector<std::string>& args, const std::string& log, const std::string& notify_socket = "") {
  const pid_t pid = fork();
  if (pid == 0) {
    std::freopen(log.c_str(), "w", stderr);
    std::freopen(log.c_str(), "a", stdout);
    if (!notify_socket.empty()) {
      setenv("NOTIFY_SOCKET", notify_socket.c_str(), 1);
      setenv("WATCHDOG_USEC", "100000", 1);  // pings every 50 ms while the loop runs
      setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(CRAWL6D_PATH));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CRAWL6D_PATH, argv.data());
    _exit(127);
  }
  g_daemons.push_back(pid);
  return pid;
}

inline void forget(pid_t pid) {  // reaped: its number may be reused, never signal it again
  for (std::size_t i = 0; i < g_daemons.size(); ++i) {
    if (g_daemons[i] == pid) g_daemons.erase(g_daemons.begin() + static_cast<std::ptrdiff_t>(i));
  }
}

// Exit status, or -1 if it did not exit within timeout_ms (then it is killed).
inline int wait_exit(pid_t pid, int timeout_ms) {
  for (int t = 0; t < timeout_ms; t += 10) {
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) {
      forget(pid);
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  forget(pid);
  return -1;
}

inline int run_to_exit(const std::vector<std::string>& args, const std::string& log) { return wait_exit(spawn(args, log), 10000); }

inline bool wait_for_file(const std::string& path, int timeout_ms) {
  for (int t = 0; t < timeout_ms; t += 10) {
    if (access(path.c_str(), F_OK) == 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// True once a client can connect to sock (a stale socket file left by a killed daemon refuses).
inline bool wait_serving(const std::string& sock, int timeout_ms) {
  for (int t = 0; t < timeout_ms; t += 10) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", sock.c_str());
    const bool up = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    ::close(fd);
    if (up) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

inline std::string request(const std::string& sock, const std::string& line) {
  Client c(sock);
  c.send(line + "\n");
  return c.line();
}

inline nlohmann::json status(const std::string& sock) {
  const std::string r = request(sock, "status");
  assert_true(r.rfind("OK {", 0) == 0);
  return nlohmann::json::parse(r.substr(3));
}

// expect_contains: tests/support/test_helpers.h
inline std::string config_file(const TempDir& d, const std::string& extra = "", const std::string& hash = "") {
  std::string text = io_test::slurp(source_dir() + "/firmware/etc/crawl6d.toml");
  // The test shares 2 cores with builds: tolerate late ticks instead of tripping the
  // missed-deadline shutdowns, streak and window (which test_rt_core covers).
  for (const std::string& limit : {std::string("overrun_streak_limit = 5"), std::string("overrun_window_limit = 5")}) {
    text.replace(text.find(limit), limit.size(), limit.substr(0, limit.size() - 1) + "1000");
  }
  if (!hash.empty()) {
    const std::string key = "description_hash = \"";
    const std::size_t at = text.find(key) + key.size();
    text.replace(at, 16, hash);
  }
  const std::string path = d.path() + "/crawl6d.toml";
  std::ofstream(path) << text << extra;
  return path;
}

// The shipped config with `from` replaced by `to`.
inline std::string config_with(const TempDir& d, const std::string& from, const std::string& to) {
  const std::string path = config_file(d);
  std::string text = io_test::slurp(path);
  const std::size_t at = text.find(from);
  assert_true(at != std::string::npos);
  text.replace(at, from.size(), to);
  std::ofstream(path) << text;
  return path;
}

// A daemon on the sim HAL with its calibration file at d.path()/calibration.toml (absent at start).
inline pid_t start_sim_daemon(const TempDir& d, const std::string& sock) {
  const pid_t pid = spawn({"--config", config_file(d), "--calibration", d.path() + "/calibration.toml", "--hal", "sim",
                           "--socket", sock, "--no-realtime"},
                          d.path() + "/log");
  assert_true(wait_for_file(sock, 5000));
  return pid;
}

inline nlohmann::json wait_status(const std::string& sock, const std::function<bool(const nlohmann::json&)>& done,
                           const char* what, int timeout_s = 5) {
  nlohmann::json s;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    s = status(sock);
    if (done(s)) return s;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  fail_msg("never %s; status %s", what, s.dump().c_str());
  return s;
}

}  // namespace daemon_test
