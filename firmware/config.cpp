// crawl6d.toml loader: every key read through its schema entry (config_schema.h), unknown keys rejected.
#include "firmware/config.h"

#include <algorithm>
#include <cctype>
#include <string>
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

// The schema entries of one line; bias is null for outputs.
struct GpioParams {
  const schema::Param& enabled;
  const schema::Param& chip;
  const schema::Param& line;
  const schema::Param& active_level;
  const schema::Param* bias;
};

GpioLineConfig read_gpio(Section s, const GpioParams& p) {
  GpioLineConfig g;
  g.enabled = s.boolean(p.enabled);
  g.chip = s.string(p.chip);
  g.line = s.string(p.line);
  // Outputs default to active-high (MOSFET gate, LED to ground); the e-stop input to
  // active-low (normally-closed switch to ground with a pull-up opens on press).
  g.active_low = s.choice(p.active_level) == "low";
  if (p.bias) g.bias = s.choice(*p.bias);
  if (g.enabled) {
    if (g.chip.empty()) s.fail("chip", "missing (required when enabled, e.g. \"gpiochip0\")");
    if (g.line.empty()) s.fail("line", "missing (required when enabled: line name or offset)");
  }
  if (is_line_offset(g.line)) {
    // A bigger offset would not even fit the unsigned the backend passes to libgpiod.
    unsigned long offset = 0;  // saturating: "99999999999999999999" must not wrap or throw
    for (char ch : g.line) offset = std::min(offset * 10 + static_cast<unsigned long>(ch - '0'), 1UL << 20);
    if (offset > schema::kMaxGpioLineOffset) {
      s.fail("line", "offset " + g.line + " is outside [0, " + std::to_string(schema::kMaxGpioLineOffset) +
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
  const toml::table doc = config_fields::parse_document(text, file);
  Section root(&doc, file, "");
  DaemonConfig c;
  c.source = file;

  {
    Section s = root.table("i2c");
    c.i2c.device = s.string(schema::kI2cDevice);
    if (c.i2c.device.rfind("/dev/", 0) != 0) s.fail("device", "\"" + c.i2c.device + "\" must be a /dev/ path");
    // "/dev/../etc/passwd" starts with /dev/ too: check where it leads (symlinks resolved as
    // far as the path exists, so a host without the i2c node can still check the file).
    std::error_code ec;
    const std::string real = std::filesystem::weakly_canonical(c.i2c.device, ec).string();
    if (ec || real.rfind("/dev/", 0) != 0 || real.size() <= 5) {
      s.fail("device", "\"" + c.i2c.device + "\" leads to \"" + (ec ? ec.message() : real) +
                           "\", outside /dev/ (must name an i2c-dev node, e.g. \"/dev/i2c-2\")");
    }
    c.i2c.address = static_cast<std::uint8_t>(s.integer(schema::kI2cAddress));
    c.i2c.retry_budget = static_cast<unsigned>(s.integer(schema::kI2cRetryBudget));
    s.finish();
  }
  {
    Section s = root.table("pwm");
    c.pwm.oscillator_hz = s.number(schema::kPwmOscillatorHz);
    c.pwm.freq_hz = s.number(schema::kPwmFreqHz);
    s.finish();
  }
  {
    Section s = root.table("loop");
    c.loop.rate_hz = s.number(schema::kLoopRateHz);
    c.loop.overrun_streak_limit = static_cast<unsigned>(s.integer(schema::kLoopOverrunLimit));
    c.loop.overrun_window_limit = static_cast<unsigned>(s.integer(schema::kLoopOverrunWindowLimit));
    c.loop.overrun_window_s = s.number(schema::kLoopOverrunWindowS);
    c.loop.rt_priority = static_cast<int>(s.integer(schema::kLoopRtPriority));
    s.finish();
  }
  {
    Section s = root.table("motion");
    c.motion.deadband_deg = s.number(schema::kMotionDeadbandDeg);
    c.motion.deadband_steps = s.choice(schema::kMotionDeadbandSteps) == "synchronous" ? DeadbandSteps::synchronous
                                                                                     : DeadbandSteps::independent;
    c.motion.slew_limit_deg_per_tick = s.number(schema::kMotionSlewDegPerTick);
    c.motion.stop_timeout_s = s.number(schema::kMotionStopTimeoutS);
    s.finish();
  }
  {
    Section s = root.table("drive");
    c.drive.deadman_s = s.number(schema::kDriveDeadmanS);
    s.finish();
  }
  {
    Section s = root.table("gpio");
    using namespace schema;
    c.estop = read_gpio(s.table("estop"), {kEstopEnabled, kEstopChip, kEstopLine, kEstopActiveLevel, &kEstopBias});
    c.power_enable =
        read_gpio(s.table("power_enable"), {kPowerEnabled, kPowerChip, kPowerLine, kPowerActiveLevel, nullptr});
    c.status_led = read_gpio(s.table("status_led"), {kLedEnabled, kLedChip, kLedLine, kLedActiveLevel, nullptr});
    s.finish();
  }
  {
    Section s = root.table("robot");
    c.robot.description_hash = s.required_string(schema::leaf(schema::kRobotDescriptionHash));
    if (c.robot.description_hash.size() != 16 || !is_lower_hex(c.robot.description_hash)) {
      s.fail("description_hash", "\"" + c.robot.description_hash +
                                     "\" must be 16 lower-case hex digits (content_hash of the robot description)");
    }
    s.finish();
  }
  {
    Section s = root.table("control");
    c.control.socket_path = s.string(schema::kControlSocketPath);
    if (c.control.socket_path.empty() || c.control.socket_path[0] != '/') {
      s.fail("socket_path", "\"" + c.control.socket_path + "\" must be an absolute path");
    }
    // sockaddr_un.sun_path holds 108 bytes with the NUL; the server binds at path + "~" first.
    if (c.control.socket_path.size() > 106) {
      s.fail("socket_path", "is " + std::to_string(c.control.socket_path.size()) +
                                " bytes long, the limit for the control socket path is 106");
    }
    c.control.socket_group = s.string(schema::kControlSocketGroup);
    c.control.max_line_bytes = static_cast<unsigned>(s.integer(schema::kControlMaxLineBytes));
    c.control.max_clients = static_cast<unsigned>(s.integer(schema::kControlMaxClients));
    c.control.reserved_clients = static_cast<unsigned>(s.integer(schema::kControlReservedClients));
    c.control.half_line_timeout_s = s.number(schema::kControlHalfLineTimeoutS);
    c.control.idle_timeout_s = s.number(schema::kControlIdleTimeoutS);
    c.control.evict_idle_s = s.number(schema::kControlEvictIdleS);
    s.finish();
  }
  root.finish();
  return c;
}

DaemonConfig load_daemon_config(const std::string& path) {
  return parse_daemon_config(config_fields::read_file(path), path);
}

std::string config_reference_markdown() {
  using schema::Kind;
  std::ostringstream o;
  o << "<!-- Generated by `crawl6d --config-reference` from firmware/config_schema.h; do not edit. -->\n"
    << "# crawl6d.toml keys\n\n"
    << "Every key is optional except `robot.description_hash`; unknown keys are errors. "
    << "Check a file with `crawl6d --config FILE --check-config`.\n\n"
    << "| key | type | default | range | unit | meaning |\n|---|---|---|---|---|---|\n";
  for (const schema::Param* p : schema::kAll) {
    std::string type, def, range;
    switch (p->kind) {
      case Kind::number:
        type = "number";
        def = config_fields::format_number(p->def);
        range = "[" + config_fields::format_number(p->lo) + ", " + config_fields::format_number(p->hi) + "]";
        break;
      case Kind::integer:
        type = "integer";
        def = config_fields::format_number(p->def);
        range = "[" + config_fields::format_number(p->lo) + ", " + config_fields::format_number(p->hi) + "]";
        break;
      case Kind::boolean:
        type = "boolean";
        def = p->def != 0 ? "true" : "false";
        break;
      case Kind::string:
        type = "string";
        def = std::string("\"") + p->text_def + "\"";
        break;
      case Kind::choice: {
        type = "string";
        def = std::string("\"") + p->text_def + "\"";
        std::string c = p->choices;
        for (std::size_t i = c.find('|'); i != std::string::npos; i = c.find('|', i)) c.replace(i, 1, ", ");
        range = "one of " + c;
        break;
      }
    }
    if (p == &schema::kRobotDescriptionHash) def = "required";
    o << "| `" << p->key << "` | " << type << " | " << def << " | " << range << " | " << p->unit << " | " << p->doc
      << " |\n";
  }
  return o.str();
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
    << ", loop " << c.loop.rate_hz << " Hz (overrun streak " << c.loop.overrun_streak_limit << ", "
    << c.loop.overrun_window_limit << " in " << c.loop.overrun_window_s << " s, fifo "
    << c.loop.rt_priority << ")"
    << ", deadband " << c.motion.deadband_deg << " deg (" << to_string(c.motion.deadband_steps) << " steps), slew " << c.motion.slew_limit_deg_per_tick
    << " deg/tick, stop timeout " << c.motion.stop_timeout_s << " s, drive deadman " << c.drive.deadman_s << " s";
  gpio("estop", c.estop);
  gpio("power", c.power_enable);
  gpio("led", c.status_led);
  o << ", robot " << c.robot.description_hash << ", socket " << c.control.socket_path;
  if (!c.control.socket_group.empty()) o << " (group " << c.control.socket_group << ")";
  return o.str();
}

}  // namespace crawl6::firmware
