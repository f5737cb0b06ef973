// Whether crawl6d would start with a generated gait set under a given calibration: the set seen as
// the daemon's tables and checked by crawl6d's own start-up check (firmware/calibration_limits.h).
#pragma once

#include <array>
#include <string>

#include "firmware/servo_map.h"
#include "tools/tablegen/generate.h"

namespace crawl6::tools::tablegen {

struct CalibrationCheck {
  std::array<firmware::ServoCalibration, 6> servos{};  // servo 1..6 at index 0..5
  double period_us = 0.0;                              // PWM period the driver runs at
  std::string source;                                  // where the calibration came from, for messages
};

// The shipped default calibration (firmware::default_calibration, = firmware/etc/calibration.toml)
// at the period of the built-in default PWM settings (firmware::DaemonConfig): what a robot
// without its own calibration file starts with.
CalibrationCheck shipped_calibration_check();

// A calibration file (firmware::load_calibration; throws naming the file and key) at the
// default PWM period.
CalibrationCheck calibration_check_from_file(const std::string& path);

// firmware::check_calibration_limits over every gait of `set` (keyframes, entry and exits) and its
// stand pose; false with *why as crawl6d would word its refusal.
bool fits_calibration(const GeneratedSet& set, const CalibrationCheck& check, std::string* why);

}  // namespace crawl6::tools::tablegen
