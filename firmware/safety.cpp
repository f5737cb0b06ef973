// The single shutdown path and the triggers that take it (bus errors, overruns, e-stop).
#include "firmware/safety.h"

#include <cstdio>
#include <sstream>

namespace crawl6::firmware {
namespace {

constexpr int kAllOffAttempts = 3;

template <typename T>
bool in_range(T v, T lo, T hi) {
  return v >= lo && v <= hi;
}

}  // namespace

bool validate(const SafetyConfig& c, std::string* why) {
  std::ostringstream os;
  auto outside = [&](const schema::Param& p, double v) {
    if (v >= p.lo && v <= p.hi) return false;
    os << p.key << " (" << v << ") must be within [" << p.lo << ", " << p.hi << "]";
    return true;
  };
  if (outside(schema::kI2cRetryBudget, c.i2c_retry_budget) ||
      outside(schema::kLoopOverrunLimit, c.missed_deadline_limit) ||
      outside(schema::kMotionStopTimeoutS, c.terminate_timeout_s)) {
  } else if (!in_range(c.estop_read_retry_budget, 0, 10)) {
    os << "safety estop_read_retry_budget (" << c.estop_read_retry_budget << ") must be within [0, 10]";
  } else {
    return true;
  }
  if (why) *why = os.str();
  return false;
}

Safety::Safety(hal::pca9685::Driver& driver, const SafetyConfig& config, const SafetyLines& lines)
    : driver_(driver), config_(config), lines_(lines) {}

void Safety::shutdown(const char* reason) {
  hal::Status st = hal::Status::io_error;
  for (int i = 0; i < kAllOffAttempts && !hal::ok(st); ++i) st = driver_.all_off();
  if (lines_.servo_power) lines_.servo_power->set_active(false);
  power_level_ = 0;
  if (tripped_) return;
  tripped_ = true;
  if (hal::ok(st)) {
    std::snprintf(reason_, sizeof reason_, "%s", reason);
  } else {
    // Say so: the PWM may still be running; only the power line (if fitted) cut the servos.
    std::snprintf(reason_, sizeof reason_, "%s; all-off write also failed (%s)", reason, hal::to_string(st));
  }
}

bool Safety::clear(const char** why_not) {
  if (estop_active_) {
    if (why_not) *why_not = "e-stop is still active";
    return false;
  }
  tripped_ = false;
  reason_[0] = '\0';
  bus_failures_ = 0;
  estop_read_failures_ = 0;
  return true;
}

bool Safety::poll_estop() {
  if (lines_.estop == nullptr) return !tripped_;
  bool active = false;
  const hal::Status st = lines_.estop->read_active(active);
  if (!hal::ok(st)) {
    if (++estop_read_failures_ > config_.estop_read_retry_budget) {
      char why[kReasonChars];
      std::snprintf(why, sizeof why, "e-stop input unreadable %d times in a row (%s)", estop_read_failures_,
                    hal::to_string(st));
      estop_active_ = true;  // fail safe: an unreadable e-stop counts as pressed
      shutdown(why);
      return false;
    }
    return !tripped_;
  }
  estop_read_failures_ = 0;
  estop_active_ = active;
  if (active) {
    shutdown("e-stop input active");
    return false;
  }
  return !tripped_;
}

bool Safety::note_bus(hal::Status burst_status) {
  if (hal::ok(burst_status)) {
    bus_failures_ = 0;
    return !tripped_;
  }
  ++bus_failures_total_;
  if (++bus_failures_ > config_.i2c_retry_budget) {
    char why[kReasonChars];
    std::snprintf(why, sizeof why, "PCA9685 burst failed %d ticks in a row (%s)", bus_failures_,
                  hal::to_string(burst_status));
    shutdown(why);
    return false;
  }
  return !tripped_;
}

bool Safety::note_deadlines(std::int64_t missed_streak) {
  if (missed_streak > config_.missed_deadline_limit) {
    char why[kReasonChars];
    std::snprintf(why, sizeof why, "missed %lld loop deadlines in a row (limit %d)",
                  static_cast<long long>(missed_streak), config_.missed_deadline_limit);
    shutdown(why);
    return false;
  }
  return !tripped_;
}

void Safety::set_outputs_live(bool live, std::int64_t tick) {
  const int power = live ? 1 : 0;
  if (lines_.servo_power && power != power_level_ &&
      hal::ok(lines_.servo_power->set_active(live))) {
    power_level_ = power;
  }
  // 1 Hz blink on fault at 50 Hz ticks: 25 on, 25 off.
  const int led = tripped_ ? static_cast<int>((tick / 25) % 2) : power;
  if (lines_.status_led && led != led_level_ && hal::ok(lines_.status_led->set_active(led != 0))) {
    led_level_ = led;
  }
}

}  // namespace crawl6::firmware
