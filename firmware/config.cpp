// crawl6d.toml loader: every key checked against ConfigBounds, unknown keys rejected.
#include "firmware/config.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "firmware/config_fields.h"

namespace crawl6::firmware {

namespace {

using config_fields::Section;

// A line given as an offset: decimal digits only (anything else is a line name).
bool is_line_offset(const std::string& line) {
  return !line.empty() && line.find_first_not_of("0123456789") == std::string::npos;
}

GpioLineConfig read_gpio(Section s, bool output) {
  GpioLineConfig g;
  g.enabled = s.boolean("enabled", false);
  g.chip = s.string("chip", "");
  g.line = s.string("line", "");
  // Outputs default to active-high (MOSFET gate, LED to ground); the e-stop input to
  // active-low (normally-closed switch to ground with a pull-up opens on press).
  g.active_low = s.choice("active_level", {"low", "high"}, output ? "high" : "low") == "low";
  if (!output) g.bias = s.choice("bias", {"as-is", "pull-up", "pull-down", "disabled"}, "as-is");
  if (g.enabled) {
    if (g.chip.empty()) s.fail("chip", "missing (required when enabled, e.g. \"gpiochip0\")");
    if (g.line.empty()) s.fail("line", "missing (required when enabled: line name or offset)");
  }
  if (is_line_offset(g.line)) {
    // The kernel counts a chip's lines in 16 bits (struct gpio_chip's ngpio): a bigger offset
    // is a typo, and would not even fit the unsigned the backend passes to libgpiod.
    unsigned long offset = 0;  // saturating: "99999999999999999999" must not wrap or throw
    for (char ch : g.line) offset = std::min(offset * 10 + static_cast<unsigned long>(ch - '0'), 1UL << 20);
    if (offset > ConfigBounds::kMaxGpioLineOffset) {
      s.fail("line", "offset " + g.line + " is outside [0, " + std::to_string(ConfigBounds::kMaxGpioLineOffset) +
                         "] (or give the line's name, e.g. \"P9_12\")");
    }
  }
  s.finish();
  return g;
}

bool is_lower_hex(const std::string& s) {
  for (char c : s) {
    if (!std::isxdigit(static_cast<unsigned char>(c)) || std::isupper(static_cast<unsigned char>(c))) {
      return false;
    }
  }
  return true;
}

}  // namespace

DaemonConfig parse_daemon_config(const std::string& text, const std::string& file) {
  using B = ConfigBounds;
  const toml::table doc = config_fields::parse_document(text, file);
  Section root(&doc, file, "");
  DaemonConfig c;
  c.source = file;

  {
    Section s = root.table("i2c");
    c.i2c.device = s.string("device", c.i2c.device);
    if (c.i2c.device.rfind("/dev/", 0) != 0) s.fail("device", "\"" + c.i2c.device + "\" must be a /dev/ path");
    // "/dev/../etc/passwd" starts with /dev/ too: check where it leads (symlinks resolved as
    // far as the path exists, so a host without the i2c node can still check the file).
    std::error_code ec;
    const std::string real = std::filesystem::weakly_canonical(c.i2c.device, ec).string();
    if (ec || real.rfind("/dev/", 0) != 0 || real.size() <= 5) {
      s.fail("device", "\"" + c.i2c.device + "\" leads to \"" + (ec ? ec.message() : real) +
                           "\", outside /dev/ (must name an i2c-dev node, e.g. \"/dev/i2c-2\")");
    }
    // 7-bit addresses outside 0x08..0x77 are reserved (I2C spec 3.1.12).
    c.i2c.address = static_cast<std::uint8_t>(s.integer("address", 0x08, 0x77, c.i2c.address));
    c.i2c.retry_budget = static_cast<unsigned>(s.integer("retry_budget", 0, B::kMaxRetryBudget, c.i2c.retry_budget));
    s.finish();
  }
  {
    Section s = root.table("pwm");
    c.pwm.oscillator_hz = s.number("oscillator_hz", B::kMinOscillatorHz, B::kMaxOscillatorHz, c.pwm.oscillator_hz);
    c.pwm.freq_hz = s.number("freq_hz", B::kMinPwmFreqHz, B::kMaxPwmFreqHz, c.pwm.freq_hz);
    s.finish();
  }
  {
    Section s = root.table("loop");
    c.loop.rate_hz = s.number("rate_hz", B::kMinRateHz, B::kMaxRateHz, c.loop.rate_hz);
    c.loop.overrun_streak_limit = static_cast<unsigned>(
        s.integer("overrun_streak_limit", 1, B::kMaxOverrunStreak, c.loop.overrun_streak_limit));
    c.loop.rt_priority = static_cast<int>(s.integer("rt_priority", B::kMinRtPriority, B::kMaxRtPriority, c.loop.rt_priority));
    s.finish();
  }
  {
    Section s = root.table("motion");
    c.motion.deadband_deg = s.number("deadband_deg", 0, B::kMaxDeadbandDeg, c.motion.deadband_deg);
    c.motion.deadband_steps = s.choice("deadband_steps", {"synchronous", "independent"},
                                       to_string(c.motion.deadband_steps)) == std::string("synchronous")
                                  ? DeadbandSteps::synchronous
                                  : DeadbandSteps::independent;
    c.motion.slew_limit_deg_per_tick = s.number("slew_limit_deg_per_tick", B::kMinSlewDegPerTick,
                                                B::kMaxSlewDegPerTick, c.motion.slew_limit_deg_per_tick);
    c.motion.stop_timeout_s = s.number("stop_timeout_s", B::kMinStopTimeoutS, B::kMaxStopTimeoutS,
                                       c.motion.stop_timeout_s);
    s.finish();
  }
  {
    Section s = root.table("gpio");
    c.estop = read_gpio(s.table("estop"), false);
    c.power_enable = read_gpio(s.table("power_enable"), true);
    c.status_led = read_gpio(s.table("status_led"), true);
    s.finish();
  }
  {
    Section s = root.table("robot");
    c.robot.description_hash = s.required_string("description_hash");
    if (c.robot.description_hash.size() != 16 || !is_lower_hex(c.robot.description_hash)) {
      s.fail("description_hash", "\"" + c.robot.description_hash +
                                     "\" must be 16 lower-case hex digits (content_hash of the robot description)");
    }
    s.finish();
  }
  {
    Section s = root.table("control");
    c.control.socket_path = s.string("socket_path", c.control.socket_path);
    if (c.control.socket_path.empty() || c.control.socket_path[0] != '/') {
      s.fail("socket_path", "\"" + c.control.socket_path + "\" must be an absolute path");
    }
    // sockaddr_un.sun_path holds 108 bytes with the NUL; the server binds at path + "~" first.
    if (c.control.socket_path.size() > 106) {
      s.fail("socket_path", "is " + std::to_string(c.control.socket_path.size()) +
                                " bytes long, the limit for the control socket path is 106");
    }
    c.control.socket_group = s.string("socket_group", c.control.socket_group);
    c.control.max_line_bytes = static_cast<unsigned>(
        s.integer("max_line_bytes", B::kMinLineBytes, B::kMaxLineBytes, c.control.max_line_bytes));
    c.control.max_clients = static_cast<unsigned>(s.integer("max_clients", 1, B::kMaxClients, c.control.max_clients));
    s.finish();
  }
  root.finish();
  return c;
}

DaemonConfig load_daemon_config(const std::string& path) {
  return parse_daemon_config(config_fields::read_file(path), path);
}

std::string summarize(const DaemonConfig& c) {
  std::ostringstream o;
  auto gpio = [&](const char* name, const GpioLineConfig& g) {
    o << ", " << name << " ";
    if (g.enabled) {
      o << g.chip << ":" << g.line << (g.active_low ? " active-low" : " active-high");
      if (g.bias != "as-is") o << " " << g.bias;
    } else {
      o << "off";
    }
  };
  char addr[8];
  std::snprintf(addr, sizeof addr, "0x%02x", c.i2c.address);
  o << "i2c " << c.i2c.device << " @" << addr << " (retry budget " << c.i2c.retry_budget << ")"
    << ", pwm " << c.pwm.freq_hz << " Hz (osc " << c.pwm.oscillator_hz / 1e6 << " MHz)"
    << ", loop " << c.loop.rate_hz << " Hz (overrun streak " << c.loop.overrun_streak_limit << ", fifo "
    << c.loop.rt_priority << ")"
    << ", deadband " << c.motion.deadband_deg << " deg (" << to_string(c.motion.deadband_steps) << " steps), slew " << c.motion.slew_limit_deg_per_tick
    << " deg/tick, stop timeout " << c.motion.stop_timeout_s << " s";
  gpio("estop", c.estop);
  gpio("power", c.power_enable);
  gpio("led", c.status_led);
  o << ", robot " << c.robot.description_hash << ", socket " << c.control.socket_path;
  if (!c.control.socket_group.empty()) o << " (group " << c.control.socket_group << ")";
  return o.str();
}

}  // namespace crawl6::firmware
