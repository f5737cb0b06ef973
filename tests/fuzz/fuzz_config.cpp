// libFuzzer harness: crawl6d.toml loader. Only ConfigError may escape; an accepted file holds
// values within the schema's ranges (config_schema.h) and, written back as TOML, loads to the same configuration.
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>

#include "firmware/config.h"
#include "firmware/config_fields.h"
#include "tests/fuzz/fuzz_check.h"

using namespace crawl6::firmware;
using config_fields::format_round_trip;

namespace {

const char* kFile = "fuzz/crawl6d.toml";

bool in(double v, double lo, double hi) { return v >= lo && v <= hi; }

// A TOML basic string: quotes, backslashes and control characters escaped, the rest as is.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += ch;
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04X", u);
      o += buf;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

std::string gpio(const char* name, const GpioLineConfig& g, bool output) {
  std::string s = std::string("[gpio.") + name + "]\nenabled = " + (g.enabled ? "true" : "false") +
                  "\nchip = " + quoted(g.chip) + "\nline = " + quoted(g.line) +
                  "\nactive_level = " + (g.active_low ? "\"low\"" : "\"high\"") + "\n";
  if (!output) s += "bias = " + quoted(g.bias) + "\n";
  return s;
}

// Every field of the configuration, in the file format.
std::string to_toml(const DaemonConfig& c) {
  return "[i2c]\ndevice = " + quoted(c.i2c.device) + "\naddress = " + std::to_string(c.i2c.address) +
         "\nretry_budget = " + std::to_string(c.i2c.retry_budget) + "\n[pwm]\noscillator_hz = " +
         format_round_trip(c.pwm.oscillator_hz) + "\nfreq_hz = " + format_round_trip(c.pwm.freq_hz) +
         "\n[loop]\nrate_hz = " + format_round_trip(c.loop.rate_hz) +
         "\noverrun_streak_limit = " + std::to_string(c.loop.overrun_streak_limit) +
         "\noverrun_window_limit = " + std::to_string(c.loop.overrun_window_limit) +
         "\noverrun_window_s = " + format_round_trip(c.loop.overrun_window_s) +
         "\nrt_priority = " + std::to_string(c.loop.rt_priority) + "\n[motion]\ndeadband_deg = " +
         format_round_trip(c.motion.deadband_deg) + "\ndeadband_steps = \"" + to_string(c.motion.deadband_steps) +
         "\"\nslew_limit_deg_per_tick = " + format_round_trip(c.motion.slew_limit_deg_per_tick) +
         "\nstop_timeout_s = " + format_round_trip(c.motion.stop_timeout_s) + "\n" +
         gpio("estop", c.estop, false) + gpio("power_enable", c.power_enable, true) +
         gpio("status_led", c.status_led, true) + "[robot]\ndescription_hash = " + quoted(c.robot.description_hash) +
         "\n[control]\nsocket_path = " + quoted(c.control.socket_path) + "\nsocket_group = " +
         quoted(c.control.socket_group) + "\nmax_line_bytes = " + std::to_string(c.control.max_line_bytes) +
         "\nmax_clients = " + std::to_string(c.control.max_clients) +
         "\nreserved_clients = " + std::to_string(c.control.reserved_clients) +
         "\nhalf_line_timeout_s = " + format_round_trip(c.control.half_line_timeout_s) +
         "\nidle_timeout_s = " + format_round_trip(c.control.idle_timeout_s) +
         "\nevict_idle_s = " + format_round_trip(c.control.evict_idle_s) + "\n";
}

bool same_gpio(const GpioLineConfig& a, const GpioLineConfig& b) {
  return a.enabled == b.enabled && a.chip == b.chip && a.line == b.line && a.active_low == b.active_low &&
         a.bias == b.bias;
}

bool same(const DaemonConfig& a, const DaemonConfig& b) {
  return a.i2c.device == b.i2c.device && a.i2c.address == b.i2c.address && a.i2c.retry_budget == b.i2c.retry_budget &&
         a.pwm.oscillator_hz == b.pwm.oscillator_hz && a.pwm.freq_hz == b.pwm.freq_hz &&
         a.loop.rate_hz == b.loop.rate_hz && a.loop.overrun_streak_limit == b.loop.overrun_streak_limit &&
         a.loop.overrun_window_limit == b.loop.overrun_window_limit && a.loop.overrun_window_s == b.loop.overrun_window_s &&
         a.loop.rt_priority == b.loop.rt_priority && a.motion.deadband_deg == b.motion.deadband_deg &&
         a.motion.deadband_steps == b.motion.deadband_steps &&
         a.motion.slew_limit_deg_per_tick == b.motion.slew_limit_deg_per_tick &&
         a.motion.stop_timeout_s == b.motion.stop_timeout_s && same_gpio(a.estop, b.estop) &&
         same_gpio(a.power_enable, b.power_enable) && same_gpio(a.status_led, b.status_led) &&
         a.robot.description_hash == b.robot.description_hash && a.control.socket_path == b.control.socket_path &&
         a.control.socket_group == b.control.socket_group && a.control.max_line_bytes == b.control.max_line_bytes &&
         a.control.max_clients == b.control.max_clients && a.control.reserved_clients == b.control.reserved_clients &&
         a.control.half_line_timeout_s == b.control.half_line_timeout_s &&
         a.control.idle_timeout_s == b.control.idle_timeout_s && a.control.evict_idle_s == b.control.evict_idle_s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  DaemonConfig c;
  try {
    c = parse_daemon_config(text, kFile);
  } catch (const ConfigError& e) {
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ":", 0) == 0, std::string("unnamed: ") + e.what());
    return 0;
  }
  namespace sc = schema;
  const std::pair<const sc::Param*, double> numbers[] = {
      {&sc::kI2cAddress, c.i2c.address},
      {&sc::kI2cRetryBudget, c.i2c.retry_budget},
      {&sc::kPwmOscillatorHz, c.pwm.oscillator_hz},
      {&sc::kPwmFreqHz, c.pwm.freq_hz},
      {&sc::kLoopRateHz, c.loop.rate_hz},
      {&sc::kLoopOverrunLimit, c.loop.overrun_streak_limit},
      {&sc::kLoopOverrunWindowLimit, c.loop.overrun_window_limit},
      {&sc::kLoopOverrunWindowS, c.loop.overrun_window_s},
      {&sc::kLoopRtPriority, c.loop.rt_priority},
      {&sc::kMotionDeadbandDeg, c.motion.deadband_deg},
      {&sc::kMotionSlewDegPerTick, c.motion.slew_limit_deg_per_tick},
      {&sc::kMotionStopTimeoutS, c.motion.stop_timeout_s},
      {&sc::kControlMaxLineBytes, c.control.max_line_bytes},
      {&sc::kControlMaxClients, c.control.max_clients},
      {&sc::kControlReservedClients, c.control.reserved_clients},
      {&sc::kControlHalfLineTimeoutS, c.control.half_line_timeout_s},
      {&sc::kControlIdleTimeoutS, c.control.idle_timeout_s},
      {&sc::kControlEvictIdleS, c.control.evict_idle_s},
  };
  for (const auto& [p, v] : numbers) FUZZ_CHECK(in(v, p->lo, p->hi), std::string(p->key) + ": " + summarize(c));
  FUZZ_CHECK(c.robot.description_hash.size() == 16, summarize(c));
  FUZZ_CHECK(!c.control.socket_path.empty() && c.control.socket_path[0] == '/' && c.control.socket_path.size() <= 106,
             summarize(c));

  // Accepted => written back in the file format, it loads to the same configuration.
  const std::string written = to_toml(c);
  DaemonConfig again;
  try {
    again = parse_daemon_config(written, kFile);
  } catch (const ConfigError& e) {
    FUZZ_CHECK(false, std::string("written config refused: ") + e.what() + "\n" + written);
  }
  FUZZ_CHECK(same(c, again), summarize(c) + "\n  vs " + summarize(again));
  return 0;
}
