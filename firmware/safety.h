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
  int overrun_window_limit = schema::kLoopOverrunWindowLimit.as_int();
  double overrun_window_s = schema::kLoopOverrunWindowS.def;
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

// Room for the longest reason: a trigger's text plus "; all-off write also failed (...)".
constexpr std::size_t kReasonChars = 256;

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
  // Overruns in a sliding window: overruns_total is the loop's running count, now_ns the
  // tick's wake time. Trips when more than overrun_window_limit fell within overrun_window_s.
  bool note_overruns(std::int64_t overruns_total, std::int64_t now_ns);
  bool estop_active() const { return estop_active_; }
  unsigned bus_failures() const { return bus_failures_total_; }

  // Servo power and LED follow the outputs; writes a line only when its level changes.
  // unconfirmed_off: outputs asked off but the chip not yet read back dark (LED blinks).
  void set_outputs_live(bool live, std::int64_t tick, bool unconfirmed_off = false);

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
  // Wake times of the most recent overruns (a ring of limit + 1): the oldest of them inside
  // the window means one too many.
  static constexpr std::size_t kOverrunRing = 1001;  // schema max of overrun_window_limit + 1
  std::int64_t overrun_ns_[kOverrunRing] = {};
  std::size_t overrun_count_ = 0;  // entries written to overrun_ns_ so far
  std::int64_t overruns_seen_ = 0;
  int power_level_ = -1;  // -1 unknown, else last level written
  int led_level_ = -1;
};

}  // namespace crawl6::firmware
