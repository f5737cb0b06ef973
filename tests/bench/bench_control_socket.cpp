// Control socket: reply latency of a new client's `stop` while others hold slots or pipeline.
//
// The handler simulates the daemon's cost per line (it waits for the real-time core's reply:
// about a tick, up to the 20 ms of a 50 Hz tick), so the figure is what a user pressing stop
// would wait on the socket side. Scenarios: every regular slot held by idle or half-line
// clients; one client pipelining a 500-line `stand` burst; both at once. The goal: < 100 ms.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "firmware/control_socket.h"

namespace ctl = crawl6::firmware::control;
using Clock = std::chrono::steady_clock;

namespace {

struct CostHandler : ctl::LineHandler {
  int stand_ms = 1;
  std::string handle_line(std::string_view line) override {
    if (line == "stand") std::this_thread::sleep_for(std::chrono::milliseconds(stand_ms));
    return "OK " + std::string(line);
  }
  std::string too_long_reply(std::size_t) override { return "ERR too long"; }
};

class Conn {
 public:
  explicit Conn(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("connect failed");
  }
  ~Conn() { ::close(fd_); }
  Conn(const Conn&) = delete;
  Conn& operator=(const Conn&) = delete;
  void send(const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::send(fd_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("send failed");
      off += static_cast<std::size_t>(n);
    }
  }
  std::string line() {
    for (;;) {
      const std::size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 30000) != 1) return "<timeout>";
      char b[4096];
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n <= 0) return "<eof>";
      buf_.append(b, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  std::string buf_;
};

std::string temp_dir() {
  char tmpl[] = "/tmp/crawl6-bench-socket-XXXXXX";
  if (!::mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
  return tmpl;
}

// Connect + "stop\n" -> "OK stop", in ms.
double stop_latency_ms(const std::string& path) {
  const auto t0 = Clock::now();
  Conn c(path);
  c.send("stop\n");
  const std::string reply = c.line();
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (reply != "OK stop") throw std::runtime_error("stop got '" + reply + "'");
  return ms;
}

struct Figures {
  double median_ms, p90_ms, max_ms;
};

Figures summarise(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 9 / 10)], v.back()};
}

// One trial: optional hogs, optional burst, then the measured stop.
double trial(const std::string& path, bool hogs, bool burst, int index) {
  // The burster connects first, so it has a regular slot (a late one would be on the
  // reserved slot, which takes only stop and off).
  std::unique_ptr<Conn> burster;
  if (burst) {
    burster = std::make_unique<Conn>(path);
    std::string lines;
    for (int i = 0; i < 500; ++i) lines += "stand\n";
    burster->send(lines);
    const std::string first = burster->line();
    if (first != "OK stand") throw std::runtime_error("burst's first reply: '" + first + "'");
  }
  std::vector<std::unique_ptr<Conn>> held;
  if (hogs) {
    for (int i = 0; i < 8; ++i) {
      held.push_back(std::make_unique<Conn>(path));
      if (i % 2) held.back()->send("sta");  // half a line; the others send nothing
    }
  }
  // All accepted, burst under way; the offset varies so the stop lands at different points
  // of a line being served (a fixed one would phase-lock with the handler's sleep).
  std::this_thread::sleep_for(std::chrono::microseconds(20000 + (index * 7919) % 23000));
  return stop_latency_ms(path);
}

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 10;
  const std::string dir = temp_dir();
  std::printf("control socket: new client's stop latency (connect to reply), %d trials each; goal < 100 ms\n", trials);
  std::printf("%-44s %10s %10s %10s\n", "scenario", "median ms", "p90 ms", "max ms");
  for (const int cost_ms : {1, 20}) {
    CostHandler h;
    h.stand_ms = cost_ms;
    ctl::ControlSocketOptions o;
    o.path = dir + "/control.sock";
    o.log = [](const std::string& l) { if (std::getenv("BENCH_LOG")) std::fprintf(stderr, "%s\n", l.c_str()); };
    ctl::ControlServer server(o, h);
    server.start();
    struct Scenario {
      const char* name;
      bool hogs, burst;
    };
    for (const Scenario& sc : {Scenario{"8 idle/half-line clients", true, false},
                               Scenario{"one client pipelining 500 stand", false, true},
                               Scenario{"8 idle + a 500-stand burst", true, true}}) {
      std::vector<double> ms;
      for (int i = 0; i < trials; ++i) ms.push_back(trial(o.path, sc.hogs, sc.burst, i));
      const Figures f = summarise(ms);
      char name[96];
      std::snprintf(name, sizeof name, "%s, %d ms/stand", sc.name, cost_ms);
      std::printf("%-44s %10.2f %10.2f %10.2f\n", name, f.median_ms, f.p90_ms, f.max_ms);
    }
  }
  ::rmdir(dir.c_str());
  return 0;
}
