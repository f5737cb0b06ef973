// crawl6d configuration (/etc/crawl6/crawl6d.toml): structs, bounds, validating TOML loader.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "firmware/config_schema.h"
#include "firmware/deadband.h"

namespace crawl6::firmware {

// Any bad config or calibration input; what() names file, key and the allowed range, e.g.
// "/etc/crawl6/crawl6d.toml: loop.rate_hz: 500 is outside [10, 200]".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr const char* kDefaultConfigPath = "/etc/crawl6/crawl6d.toml";
constexpr const char* kDefaultCalibrationPath = "/var/lib/crawl6/calibration.toml";
constexpr const char* kDefaultSocketPath = schema::kControlSocketPath.text_def;

// One optional libgpiod line. `active_low` is applied by the backend at request time so the
// daemon only ever speaks of "active" (hal/gpio.h).
struct GpioLineConfig {
  bool enabled = false;
  std::string chip;       // "gpiochip0" or "/dev/gpiochip0"
  std::string line;       // line name ("P9_12") or offset as decimal text ("28")
  bool active_low = false;
  // Inputs only: "as-is" (board resistor), "pull-up", "pull-down", "disabled" (libgpiod bias).
  std::string bias = "as-is";
};

struct DaemonConfig {
  std::string source;  // file the values came from ("" for built-in defaults)

  struct I2c {
    std::string device = schema::kI2cDevice.text_def;
    std::uint8_t address = static_cast<std::uint8_t>(schema::kI2cAddress.def);
    unsigned retry_budget = schema::kI2cRetryBudget.as_unsigned();
  } i2c;

  struct Pwm {
    double oscillator_hz = schema::kPwmOscillatorHz.def;
    // 50 Hz: 20 ms period, 4.88 us per count, what every analogue servo accepts. Digital servos
    // often take 200..333 Hz: 5.0..3.0 ms periods give 1.22..0.73 us per count (4-6x finer than
    // the 0.5 deg deadband needs) but an analogue servo fed that overheats or jitters.
    double freq_hz = schema::kPwmFreqHz.def;
  } pwm;

  struct Loop {
    double rate_hz = schema::kLoopRateHz.def;
    unsigned overrun_streak_limit = schema::kLoopOverrunLimit.as_unsigned();
    unsigned overrun_window_limit = schema::kLoopOverrunWindowLimit.as_unsigned();
    double overrun_window_s = schema::kLoopOverrunWindowS.def;
    // The socket and main threads run SCHED_OTHER; only the loop thread gets this.
    int rt_priority = schema::kLoopRtPriority.as_int();
  } loop;

  struct Motion {
    double deadband_deg = schema::kMotionDeadbandDeg.def;
    // independent (default): each servo's staircase on its own, the tighter tracking;
    // synchronous: servos due a step take it in the same tick (less sliding, more overshoot).
    DeadbandSteps deadband_steps = DeadbandSteps::independent;
    double slew_limit_deg_per_tick = schema::kMotionSlewDegPerTick.def;
    double stop_timeout_s = schema::kMotionStopTimeoutS.def;
  } motion;

  struct Drive {
    double deadman_s = schema::kDriveDeadmanS.def;
  } drive;

  GpioLineConfig estop;         // input: active = stop now
  GpioLineConfig power_enable;  // output: active = servo power on
  GpioLineConfig status_led;    // output: active = LED lit

  struct Robot {
    // content_hash of the robot description (16 lower-case hex, gait/robot_description.h); the
    // daemon refuses gait tables built for another robot.
    std::string description_hash;
  } robot;

  struct Control {
    std::string socket_path = schema::kControlSocketPath.text_def;
    std::string socket_group = schema::kControlSocketGroup.text_def;
    unsigned max_line_bytes = schema::kControlMaxLineBytes.as_unsigned();
    unsigned max_clients = schema::kControlMaxClients.as_unsigned();
    unsigned reserved_clients = schema::kControlReservedClients.as_unsigned();
    double half_line_timeout_s = schema::kControlHalfLineTimeoutS.def;
    double idle_timeout_s = schema::kControlIdleTimeoutS.def;
    double evict_idle_s = schema::kControlEvictIdleS.def;
  } control;
};

// Parses and validates TOML text; `file` names the source in errors. Unknown keys are errors.
// robot.description_hash is required; everything else has the defaults above.
DaemonConfig parse_daemon_config(const std::string& text, const std::string& file);
// Reads and parses a file (ConfigError when it cannot be read).
DaemonConfig load_daemon_config(const std::string& path);

// Markdown table of every key of the schema (key, type, default, range, unit, meaning):
// `crawl6d --config-reference` prints it; docs/config-keys.md is this text, checked by a test.
std::string config_reference_markdown();

// One line for logs and --check-config, e.g. "i2c /dev/i2c-2 @0x40, pwm 50 Hz, loop 50 Hz, ...".
std::string summarize(const DaemonConfig& config);

}  // namespace crawl6::firmware
