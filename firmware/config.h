// crawl6d configuration (/etc/crawl6/crawl6d.toml): structs, bounds, validating TOML loader.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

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
constexpr const char* kDefaultSocketPath = "/run/crawl6/control.sock";

// One optional libgpiod line. `active_low` is applied by the backend at request time so the
// daemon only ever speaks of "active" (hal/gpio.h).
struct GpioLineConfig {
  bool enabled = false;
  std::string chip;       // "gpiochip0" or "/dev/gpiochip0"
  std::string line;       // line name ("P9_12") or offset as decimal text ("28", <= 65535)
  bool active_low = false;
  // Inputs only: "as-is" (board resistor), "pull-up", "pull-down", "disabled" (libgpiod bias).
  std::string bias = "as-is";
};

struct DaemonConfig {
  std::string source;  // file the values came from ("" for built-in defaults)

  struct I2c {
    std::string device = "/dev/i2c-2";  // BeagleBone Black P9_19/P9_20 (SparkFun Servo pHAT)
    std::uint8_t address = 0x40;
    // Consecutive failed bursts tolerated (each retried next tick) before the shutdown path.
    unsigned retry_budget = 3;
  } i2c;

  struct Pwm {
    double oscillator_hz = 25e6;  // PCA9685 internal RC, 23..27 MHz on real parts: trim per board
    // 50 Hz: 20 ms period, 4.88 us per count, what every analogue servo accepts. Digital servos
    // often take 200..333 Hz: 5.0..3.0 ms periods give 1.22..0.73 us per count (4-6x finer than
    // the 0.5 deg deadband needs) but an analogue servo fed that overheats or jitters.
    double freq_hz = 50.0;
  } pwm;

  struct Loop {
    double rate_hz = 50.0;
    // Consecutive ticks that miss their deadline before the shutdown path.
    unsigned overrun_streak_limit = 5;
    // SCHED_FIFO priority of the loop thread (the unit's LimitRTPRIO must allow it); the
    // socket and main threads run SCHED_OTHER.
    int rt_priority = 40;
  } loop;

  struct Motion {
    double deadband_deg = 0.5;             // servo ignores a change smaller than this
    // independent (default): each servo's staircase on its own, the tighter tracking;
    // synchronous: servos due a step take it in the same tick (less sliding, more overshoot).
    DeadbandSteps deadband_steps = DeadbandSteps::independent;
    double slew_limit_deg_per_tick = 2.0;  // largest commanded step between ticks (ramps)
    double stop_timeout_s = 30.0;          // SIGTERM: reach a transition point within this
  } motion;

  GpioLineConfig estop;         // input: active = stop now
  GpioLineConfig power_enable;  // output: active = servo power on
  GpioLineConfig status_led;    // output: active = LED lit

  struct Robot {
    // content_hash of the robot description (16 lower-case hex, gait/robot_description.h); the
    // daemon refuses gait tables built for another robot.
    std::string description_hash;
  } robot;

  struct Control {
    std::string socket_path = kDefaultSocketPath;
    std::string socket_group = "crawl6";  // "" leaves the group as created
    unsigned max_line_bytes = 256;
    unsigned max_clients = 8;
  } control;
};

// Bounds used by the loader and printed in its errors, one place for both.
struct ConfigBounds {
  static constexpr double kMinOscillatorHz = 20e6, kMaxOscillatorHz = 30e6;
  static constexpr double kMinPwmFreqHz = 24, kMaxPwmFreqHz = 333;
  static constexpr double kMinRateHz = 10, kMaxRateHz = 200;
  static constexpr double kMaxDeadbandDeg = 5;
  static constexpr double kMinSlewDegPerTick = 0.01, kMaxSlewDegPerTick = 30;
  static constexpr double kMinStopTimeoutS = 1, kMaxStopTimeoutS = 120;
  static constexpr unsigned kMaxRetryBudget = 10;
  static constexpr unsigned kMaxOverrunStreak = 1000;
  static constexpr int kMinRtPriority = 1, kMaxRtPriority = 98;
  static constexpr unsigned kMinLineBytes = 64, kMaxLineBytes = 4096;
  static constexpr unsigned kMaxClients = 64;
  static constexpr unsigned long kMaxGpioLineOffset = 65535;
};

// Parses and validates TOML text; `file` names the source in errors. Unknown keys are errors.
// robot.description_hash is required; everything else has the defaults above.
DaemonConfig parse_daemon_config(const std::string& text, const std::string& file);
// Reads and parses a file (ConfigError when it cannot be read).
DaemonConfig load_daemon_config(const std::string& path);

// One line for logs and --check-config, e.g. "i2c /dev/i2c-2 @0x40, pwm 50 Hz, loop 50 Hz, ...".
std::string summarize(const DaemonConfig& config);

}  // namespace crawl6::firmware
