// Klipper-style safety: one shutdown path (all outputs off, reason latched) and its triggers.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/config_schema.h"
#include "hal/gpio.h"
#include "hal/pca9685.h"
#include "hal/status.h"

namespace crawl6::firmware {

// Defaults and ranges of the first three are crawl6d.toml's (config_schema.h).
struct SafetyConfig {
  int i2c_retry_budget = schema::kI2cRetryBudget.as_int();
  int missed_deadline_limit = schema::kLoopOverrunLimit.as_int();
  double terminate_timeout_s = schema::kMotionStopTimeoutS.def;
  int estop_read_retry_budget = 2;   // consecutive unreadable e-stop samples tolerated (0..10)
};
bool validate(const SafetyConfig& config, std::string* why);

// Optional GPIO lines (nullptr = not fitted). The e-stop line's active level is set where the
// line is requested (hal/gpio.h: backends map "active" to the electrical level).
struct SafetyLines {
  hal::GpioInput* estop = nullptr;
  hal::GpioOutput* servo_power = nullptr;  // active = servo supply on
  hal::GpioOutput* status_led = nullptr;   // on = outputs live, blinking = fault, off = off
};

constexpr std::size_t kReasonChars = 128;

class Safety {
 public:
  Safety(hal::pca9685::Driver& driver, const SafetyConfig& config, const SafetyLines& lines);
  Safety(const Safety&) = delete;
  Safety& operator=(const Safety&) = delete;

  // THE shutdown path: ALL_LED full-off (retried), servo power off, reason latched. The first
  // reason wins; later calls only repeat the outputs-off part. No allocation.
  void shutdown(const char* reason);
  bool tripped() const { return tripped_; }
  const char* reason() const { return reason_; }
  // Leave the latched state (reset/off). Refused, with *why_not set, while the e-stop is active.
  bool clear(const char** why_not);

  // Per-tick triggers; each returns false when it has just shut down (or already had).
  bool poll_estop();
  bool note_bus(hal::Status burst_status);
  bool note_deadlines(std::int64_t missed_streak);
  bool estop_active() const { return estop_active_; }
  unsigned bus_failures() const { return bus_failures_total_; }

  // Servo power and LED follow the outputs; writes a line only when its level changes.
  void set_outputs_live(bool live, std::int64_t tick);

 private:
  hal::pca9685::Driver& driver_;
  SafetyConfig config_;
  SafetyLines lines_;
  bool tripped_ = false;
  char reason_[kReasonChars] = "";
  bool estop_active_ = false;
  int estop_read_failures_ = 0;
  int bus_failures_ = 0;
  unsigned bus_failures_total_ = 0;
  int power_level_ = -1;  // -1 unknown, else last level written
  int led_level_ = -1;
};

}  // namespace crawl6::firmware
