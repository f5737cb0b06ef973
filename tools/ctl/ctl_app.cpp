// crawl6ctl subcommands (CLI11): each builds protocol lines, sends them, prints the reply.
#include "tools/ctl/ctl_app.h"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <nlohmann/json.hpp>
#include <thread>

#include "tools/ctl/ctl_format.h"
#include "tools/ctl/ctl_drive.h"
#include "tools/ctl/ctl_keys.h"
#include "units/units.h"

namespace crawl6::ctl {

std::unique_ptr<Transport> open_linux_direct(const DirectOptions& options);  // ctl_direct.cpp

namespace {

constexpr const char* kDefaultSocket = "/run/crawl6/control.sock";

constexpr const char* kExitCodesText =
    "Exit codes: 0 ok; 1 crawl6d replied ERR (the message says why); 2 usage error;\n"
    "3 cannot reach crawl6d (not running, permission, timeout); 4 --direct hardware error\n"
    "(bus, chip, lock or calibration file).";

class SocketTransport final : public Transport {
 public:
  SocketTransport(std::string path, int timeout_ms) : path_(std::move(path)), timeout_ms_(timeout_ms) {}
  Reply request(const std::string& line) override {
    if (!conn_) conn_ = std::make_unique<Connection>(path_, timeout_ms_);  // connect on first use
    return conn_->request(line);
  }

 private:
  std::string path_;
  int timeout_ms_;
  std::unique_ptr<Connection> conn_;
};

// A reply the command cannot go on from (ERR); carries the exit code 1 to run_ctl.
struct DaemonRefused {
  std::string text;
};

// Everything one invocation needs: options, streams and the transport (opened lazily).
struct Session {
  Session(std::ostream& o, std::ostream& e, const CtlEnv& v) : out(o), err(e), env(v) {}
  std::ostream& out;
  std::ostream& err;
  const CtlEnv& env;
  std::string socket_path = kDefaultSocket;
  double timeout_s = 5.0;
  bool direct = false;
  DirectOptions direct_options;
  std::unique_ptr<Transport> transport;

  Transport& t() {
    if (!transport) {
      if (direct) {
        direct_options.socket_path = socket_path;
        transport = env.open_direct ? env.open_direct(direct_options) : open_linux_direct(direct_options);
      } else {
        transport = std::make_unique<SocketTransport>(socket_path, static_cast<int>(std::lround(timeout_s * 1000)));
      }
    }
    return *transport;
  }

  // Sends a line; an ERR reply ends the command with exit code 1.
  std::string ok(const std::string& line) {
    Reply r = t().request(line);
    if (!r.ok) throw DaemonRefused{r.text};
    return r.text;
  }

  // For commands whose reply is only a confirmation.
  int simple(const std::string& line) {
    const std::string text = ok(line);
    out << (text.empty() ? "ok" : text) << "\n";
    return kExitOk;
  }
};

// Restores the terminal however interactive mode ends.
class RawTerminal {
 public:
  explicit RawTerminal(int fd) : fd_(fd) {
    if (::tcgetattr(fd_, &saved_) != 0) throw std::runtime_error("cannot read terminal settings");
    termios raw = saved_;
    // No line editing, no echo, Ctrl-C as a byte (so we leave through the same clean path);
    // output processing stays on so "\n" still returns the carriage.
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG | IEXTEN);
    raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    ::tcsetattr(fd_, TCSANOW, &raw);
  }
  ~RawTerminal() { ::tcsetattr(fd_, TCSANOW, &saved_); }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

 private:
  int fd_;
  termios saved_{};
};

// Waits up to idle_ms for terminal input (50 ms while a key sequence is pending: that tells a
// lone Esc from the start of an arrow sequence) and appends what came to *pending. *timed_out:
// nothing came (an EINTR is neither). False when polling failed or the terminal closed.
bool read_keys(int fd, int idle_ms, std::string* pending, bool* timed_out) {
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, pending->empty() ? idle_ms : 50);
  *timed_out = r == 0;
  if (r < 0 && errno != EINTR) return false;
  if (r > 0) {
    char buf[64];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) return false;  // terminal closed
    pending->append(buf, static_cast<std::size_t>(n));
  }
  return true;
}

int run_interactive(Session& s, double step_deg) {
  const int fd = s.env.terminal_fd;
  if (!::isatty(fd)) {
    s.err << "crawl6ctl: interactive needs a terminal on stdin (use jog/set in scripts)\n";
    return kExitUsage;
  }
  JogState st;
  st.step_deg = step_deg;
  // Check the daemon is there before the terminal goes raw, so errors print normally.
  st.relaxed = relaxed_servos(s.ok("status"));
  s.out << interactive_keys_help() << "\n";
  RawTerminal raw(fd);
  std::string pending;
  for (;;) {
    bool timed_out = false;
    if (!read_keys(fd, 500, &pending, &timed_out)) break;
    for (const Key& key : parse_keys(pending, timed_out)) {
      const KeyAction a = interpret_key(key, st);
      if (a.kind == KeyAction::Kind::quit) {
        s.out << "bye\n";
        return kExitOk;
      }
      if (a.kind == KeyAction::Kind::help) s.out << interactive_keys_help() << "\n";
      if (a.kind == KeyAction::Kind::none && a.note.empty()) continue;
      std::string result;
      if (a.kind == KeyAction::Kind::request) {
        const Reply reply = s.t().request(a.line);
        result = reply.ok ? (reply.text.empty() ? "ok" : reply.text) : "ERR " + reply.text;
      }
      std::string where;
      const Reply status = s.t().request("status");
      if (status.ok) {
        st.relaxed = relaxed_servos(status.text);
        where = st.relaxed[st.servo - 1]
                    ? std::string("relaxed")
                    : "commanded " + format_number(std::round(commanded_deg(status.text)[st.servo - 1] * 100) / 100) + " deg";
      }
      s.out << "servo " << st.servo << "  step " << format_number(st.step_deg) << " deg  " << where
            << (a.note.empty() ? "" : "  [" + a.note + "]") << (result.empty() ? "" : "  " + a.line + ": " + result)
            << std::endl;
    }
  }
  return kExitOk;
}

// Teleoperation: keys -> drive lines (ctl_drive.h), re-sent before the deadman, one status
// line redrawn in place; leaving by any key path sends drive 0 0.
int run_drive(Session& s) {
  const int fd = s.env.terminal_fd;
  if (!::isatty(fd)) {
    s.err << "crawl6ctl: drive needs a terminal on stdin (send `drive V W` lines from scripts)\n";
    return kExitUsage;
  }
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto now_s = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  std::string status = s.ok("status");
  const std::string gaits = s.ok("gaits");
  auto deadman_of = [](const std::string& st) {
    const nlohmann::json j = nlohmann::json::parse(st, nullptr, false);
    if (j.is_discarded() || !j.contains("drive")) return 1.0;
    return j["drive"].value("deadman_s", 1.0);
  };
  auto period_of = [](const std::string& st) {
    const nlohmann::json j = nlohmann::json::parse(st, nullptr, false);
    return j.is_discarded() ? 0.0 : j.value("period_target_s", 0.0);
  };
  const double deadman_s = deadman_of(status);
  s.out << drive_keys_help() << "\n";
  DriveState st;
  double last_sent_s = now_s();
  double last_status_s = -1;
  std::string pending;
  RawTerminal raw(fd);
  auto send = [&](const std::string& line, bool quiet) {
    const Reply r = s.t().request(line);
    last_sent_s = now_s();
    if (!quiet || !r.ok) s.out << "\r\033[K" << line << ": " << (r.ok ? (r.text.empty() ? "ok" : r.text) : "ERR " + r.text) << "\n";
  };
  for (;;) {
    const double wait_s = std::clamp(next_resend_s(last_sent_s, deadman_s) - now_s(), 0.0, 0.25);
    bool timed_out = false;
    if (!read_keys(fd, static_cast<int>(wait_s * 1000), &pending, &timed_out)) break;
    bool quit = false;
    for (const Key& key : parse_keys(pending, timed_out)) {
      const DriveAction a = interpret_drive_key(key, st, period_of(status));
      if (a.kind == DriveAction::Kind::quit) quit = true;
      if (a.kind == DriveAction::Kind::help) s.out << "\r\033[K" << drive_keys_help() << "\n";
      if (a.kind == DriveAction::Kind::send) send(a.line, false);
      else if (!a.note.empty()) s.out << "\r\033[K" << a.note << "\n";
    }
    if (quit) break;
    if (resend_due(st, now_s(), last_sent_s, deadman_s)) send(drive_line(st), true);
    if (now_s() - last_status_s >= 0.25) {
      const Reply sr = s.t().request("status");
      if (sr.ok) status = sr.text;
      last_status_s = now_s();
      s.out << "\r\033[K" << drive_status_line(st, status, gaits) << std::flush;
    }
  }
  const Reply stop = s.t().request("drive 0 0");
  s.out << "\r\033[Kdrive 0 0: " << (stop.ok ? stop.text : "ERR " + stop.text) << "\nbye\n";
  return stop.ok ? kExitOk : kExitDaemonErr;
}

// Waits until the daemon's commanded angle of `servo` is within 0.05 deg of target_deg
// (it slews there at the jog speed).
void wait_for_angle(Session& s, int servo, double target_deg, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const double now_deg = commanded_deg(s.ok("status"))[servo - 1];
    if (std::fabs(now_deg - target_deg) <= 0.05) return;
    if (std::chrono::steady_clock::now() > deadline) {
      throw DaemonRefused{"calib check: servo " + std::to_string(servo) + " did not reach " +
                          format_number(target_deg) + " deg within " + format_number(timeout_s) + " s (commanded " +
                          format_number(now_deg) + " deg)"};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// Each servo in turn: +deg, -deg, back to where it was, pausing dwell_s at each so the
// engineer can watch the horn (and a protractor) move the right way by the right amount.
int run_calib_check(Session& s, int only_servo, double deg, double dwell_s, double move_timeout_s) {
  const std::array<double, 6> start = commanded_deg(s.ok("status"));
  for (int servo = 1; servo <= 6; ++servo) {
    if (only_servo != 0 && servo != only_servo) continue;
    const double base = start[servo - 1];
    for (const double target : {base + deg, base - deg, base}) {
      const std::string line = "set " + std::to_string(servo) + " " + format_number(target);
      const Reply r = s.t().request(line);
      if (!r.ok) {
        s.t().request("set " + std::to_string(servo) + " " + format_number(base));  // best effort back
        throw DaemonRefused{r.text};
      }
      wait_for_angle(s, servo, target, move_timeout_s);
      s.out << "servo " << servo << ": at " << format_number(target) << " deg ("
            << (target == base ? "back" : (target > base ? "+" : "-") + format_number(deg)) << ")" << std::endl;
      if (s.env.dwell) {
        s.env.dwell(dwell_s);
      } else {
        std::this_thread::sleep_for(std::chrono::duration<double>(dwell_s));
      }
    }
  }
  s.out << "calib check done: each servo should have turned +" << format_number(deg) << " then -"
        << format_number(deg) << " deg about its start and returned\n";
  return kExitOk;
}

// The subcommands' arguments and the one action the parsed subcommand chose; the callbacks
// registered below refer to it, so it outlives the parse.
struct Invocation {
  std::function<int()> action;
  bool json = false;  // status, gaits, calib show: the raw reply
  std::string gait;
  std::optional<double> period_s;
  std::optional<unsigned> cycles;
  double new_period_s = 0;
  int servo = 0;
  double angle_deg = 0;
  bool in_us = false;
  double step_deg = 1.0;
  int check_servo = 0;
  double check_deg = 10, dwell_s = 1.0, move_timeout_s = 10;
};

// --socket, --timeout, --direct and the --direct options. Returns --config, whose use is read after the parse.
CLI::Option* add_global_options(CLI::App& app, Session& s) {
  app.add_option("--socket", s.socket_path, "control socket of crawl6d")
      ->envname("CRAWL6_SOCKET")
      ->capture_default_str();
  app.add_option("--timeout", s.timeout_s, "seconds to wait for each reply")
      ->check(CLI::Range(0.01, 600.0))
      ->capture_default_str();
  app.add_flag("--direct", s.direct,
               "drive the PCA9685 directly for bring-up, without crawl6d (refused while crawl6d runs or holds "
               "the bus)");
  DirectOptions& d = s.direct_options;
  app.add_option("--i2c", d.i2c_device, "--direct: I2C device of the Servo pHAT (default: the config's i2c.device)")
      ->capture_default_str();
  app.add_option("--address", d.address, "--direct: PCA9685 7-bit address (default: the config's i2c.address)")
      ->check(CLI::Range(0x08, 0x77))
      ->default_str("0x40");
  auto* config_opt = app.add_option("--config", d.config_path, "--direct: daemon config (PWM frequency, oscillator)")
                         ->capture_default_str();
  app.add_option("--calibration", d.calibration_path, "--direct: calibration file")->capture_default_str();
  return config_opt;
}

// Callback of a subcommand that prints a JSON reply: raw with --json, else the human view.
std::function<void()> show_reply(Session& s, Invocation& v, const char* line, std::string (*human)(const std::string&)) {
  return [&s, &v, line, human] {
    v.action = [&s, &v, line, human] {
      const std::string text = s.ok(line);
      s.out << (v.json ? text + "\n" : human(text));
      return kExitOk;
    };
  };
}

// status, gaits, walk, period, stop, stand, off.
void add_motion_commands(CLI::App& app, Session& s, Invocation& v) {
  auto* status = app.add_subcommand("status", "state, gait, commanded angles, loop timing, faults");
  status->add_flag("--json", v.json, "print the daemon's JSON line unchanged");
  status->callback(show_reply(s, v, "status", format_status_human));

  auto* gaits = app.add_subcommand("gaits", "gaits compiled into the daemon, with period ranges");
  gaits->add_flag("--json", v.json, "print the daemon's JSON line unchanged");
  gaits->callback(show_reply(s, v, "gaits", format_gaits_human));

  auto* walk = app.add_subcommand("walk", "start (or switch to) a gait at its next transition point");
  walk->add_option("GAIT", v.gait, "gait name (see `crawl6ctl gaits`)")->required();
  walk->add_option("--period", v.period_s, "cycle period in seconds (default: the gait's)");
  walk->add_option("--cycles", v.cycles, "cycles to walk, then stop (default: until `stop`)")->check(CLI::Range(1u, 100000u));
  walk->callback([&] { v.action = [&] { return s.simple(walk_line(v.gait, v.period_s, v.cycles)); }; });

  auto* period = app.add_subcommand("period", "while walking: change the cycle period (eased in, phase kept)");
  period->add_option("S", v.new_period_s, "seconds, within the gait's range (see `crawl6ctl gaits`)")
      ->required()
      ->check(CLI::PositiveNumber);
  period->callback([&] { v.action = [&] { return s.simple("period " + format_number(v.new_period_s)); }; });

  for (const char* name : {"stop", "stand", "off"}) {
    const std::string line = name;
    const char* help = line == "stop"    ? "finish to the next transition point with an exit, then stand"
                       : line == "stand" ? "ramp to the stand pose"
                                         : "all outputs full off (servos limp)";
    app.add_subcommand(name, help)->callback([&, line] { v.action = [&, line] { return s.simple(line); }; });
  }
}

// jog, set, relax, hold, interactive. Returns interactive, whose footer also lists its keys.
CLI::App* add_servo_commands(CLI::App& app, Session& s, Invocation& v) {
  auto* jog = app.add_subcommand("jog", "move one servo relative to its present setpoint");
  jog->add_option("SERVO", v.servo, "servo 1..6 (PCA9685 channel SERVO-1)")->required()->check(CLI::Range(1, 6));
  jog->add_option("DELTA", v.angle_deg, "degrees (or microseconds with --us); negative = the other way")->required();
  jog->add_flag("--us", v.in_us, "DELTA is a pulse change in microseconds (converted with the servo's us_per_rad)");
  jog->callback([&] {
    v.action = [&] {
      double delta_deg = v.angle_deg;
      if (v.in_us) {
        const PulseLine pl = pulse_line(s.ok("calib show"), v.servo);
        delta_deg = units::deg_from_rad(v.angle_deg / (pl.direction * pl.us_per_rad));
        s.out << "servo " << v.servo << ": " << format_number(v.angle_deg) << " us = "
              << format_number(std::round(delta_deg * 1000) / 1000) << " deg\n";
      }
      return s.simple("jog " + std::to_string(v.servo) + " " + format_number(delta_deg));
    };
  });

  auto* set = app.add_subcommand("set", "move one servo to an absolute joint angle (robot description frame)");
  set->add_option("SERVO", v.servo, "servo 1..6")->required()->check(CLI::Range(1, 6));
  set->add_option("DEG", v.angle_deg, "joint angle in degrees")->required();
  set->callback([&] {
    v.action = [&] { return s.simple("set " + std::to_string(v.servo) + " " + format_number(v.angle_deg)); };
  });

  auto* relax = app.add_subcommand("relax", "make one servo limp (its channel full off); the others keep holding");
  relax->add_option("SERVO", v.servo, "servo 1..6")->required()->check(CLI::Range(1, 6));
  relax->callback([&] { v.action = [&] { return s.simple("relax " + std::to_string(v.servo)); }; });
  auto* hold = app.add_subcommand("hold", "drive a relaxed servo again, at its last commanded angle");
  hold->add_option("SERVO", v.servo, "servo 1..6")->required()->check(CLI::Range(1, 6));
  hold->callback([&] { v.action = [&] { return s.simple("hold " + std::to_string(v.servo)); }; });

  auto* inter = app.add_subcommand("interactive", "jog servos with the arrow keys (others held or relaxed)");
  inter->add_option("--step", v.step_deg, "initial jog step in degrees")->check(CLI::IsMember({0.1, 0.5, 1.0, 2.0, 5.0}))->capture_default_str();
  inter->footer(interactive_keys_help());
  inter->callback([&] { v.action = [&] { return run_interactive(s, v.step_deg); }; });
  auto* drive = app.add_subcommand("drive", "drive the robot with the arrow keys (teleoperation over `drive V W`)");
  drive->footer(drive_keys_help());
  drive->callback([&] { v.action = [&] { return run_drive(s); }; });
  return inter;
}

// calib zero, show, save, load, check. Returns calib, whose subcommands get the exit-code footer.
CLI::App* add_calib_commands(CLI::App& app, Session& s, Invocation& v) {
  auto* calib = app.add_subcommand("calib", "calibration: zero, show, save, load, check");
  calib->require_subcommand(1);
  auto* zero = calib->add_subcommand("zero", "the servo's present pulse becomes its zero (joint angle 0), at once");
  zero->add_option("SERVO", v.servo, "servo 1..6")->required()->check(CLI::Range(1, 6));
  zero->callback([&] { v.action = [&] { return s.simple("calib zero " + std::to_string(v.servo)); }; });
  auto* show = calib->add_subcommand("show", "the calibration in use (channel, direction, zero, limits)");
  show->add_flag("--json", v.json, "print the daemon's JSON line unchanged");
  show->callback(show_reply(s, v, "calib show", format_calibration_human));
  calib->add_subcommand("save", "write the calibration file (atomic: temp file, fsync, rename)")
      ->callback([&] { v.action = [&] { return s.simple("calib save"); }; });
  calib->add_subcommand("load", "re-read the calibration file and use it at once, dropping unsaved changes")
      ->callback([&] { v.action = [&] { return s.simple("calib load"); }; });
  auto* check = calib->add_subcommand("check", "move each servo to +DEG, -DEG and back, one at a time");
  check->add_option("--servo", v.check_servo, "only this servo (default: all six in turn)")->check(CLI::Range(1, 6));
  check->add_option("--deg", v.check_deg, "swing in degrees")->check(CLI::Range(0.5, 15.0))->capture_default_str();
  check->add_option("--dwell", v.dwell_s, "seconds to hold each position")->check(CLI::Range(0.0, 30.0))->capture_default_str();
  check->add_option("--move-timeout", v.move_timeout_s, "seconds a move may take")->check(CLI::Range(0.1, 120.0))->capture_default_str();
  check->callback([&] {
    v.action = [&] { return run_calib_check(s, v.check_servo, v.check_deg, v.dwell_s, v.move_timeout_s); };
  });
  return calib;
}

// The chosen action, its failures mapped to crawl6ctl's exit codes.
int run_action(const std::function<int()>& action, std::ostream& err) {
  try {
    return action();
  } catch (const DaemonRefused& e) {
    err << "crawl6ctl: " << e.text << "\n";
    return kExitDaemonErr;
  } catch (const ClientError& e) {
    err << "crawl6ctl: " << e.what() << "\n";
    return kExitUnreachable;
  } catch (const HardwareError& e) {
    err << "crawl6ctl --direct: " << e.what() << "\n";
    return kExitHardware;
  } catch (const std::exception& e) {
    err << "crawl6ctl: " << e.what() << "\n";
    return kExitUnreachable;
  }
}

}  // namespace

int run_ctl(const std::vector<std::string>& args, std::ostream& out, std::ostream& err, const CtlEnv& env) {
  Session s(out, err, env);
  Invocation v;

  CLI::App app{"crawl6ctl: command-line client of the crawl6d control socket (jog, calibrate, walk)", "crawl6ctl"};
  app.footer(kExitCodesText);
  app.require_subcommand(1);
  app.fallthrough();  // global options may follow the subcommand: `crawl6ctl status --socket X`
  CLI::Option* config_opt = add_global_options(app, s);
  add_motion_commands(app, s, v);
  CLI::App* inter = add_servo_commands(app, s, v);
  CLI::App* calib = add_calib_commands(app, s, v);
  for (CLI::App* sub : app.get_subcommands({})) sub->footer(kExitCodesText);
  for (CLI::App* sub : calib->get_subcommands({})) sub->footer(kExitCodesText);
  inter->footer(std::string(interactive_keys_help()) + "\n" + kExitCodesText);

  std::vector<const char*> argv{"crawl6ctl"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e, out, err);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  s.direct_options.config_given = config_opt->count() > 0;
  s.direct_options.i2c_given = app.count("--i2c") > 0;
  s.direct_options.address_given = app.count("--address") > 0;
  return run_action(v.action, err);
}

}  // namespace crawl6::ctl
