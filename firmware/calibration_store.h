// Servo calibration file (/var/lib/crawl6/calibration.toml): validating load, power-cut-safe save.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "firmware/config.h"
#include "firmware/servo_map.h"

namespace crawl6::firmware {

constexpr int kCalibratedServos = 6;

// Largest |heading_trim_deg_per_cycle|: the drift measured under calibration errors and pulse
// jitter reached 20 deg per cycle; past 30 the robot wants recalibrating, not trimming.
constexpr double kMaxHeadingTrimDegPerCycle = 30.0;

// All six servos, indexed servo-1 (servos[0].servo == 1), plus the robot's heading trim.
struct CalibrationSet {
  std::array<ServoCalibration, kCalibratedServos> servos;
  // Rotation per cycle (deg, anticlockwise seen from above positive) that a straight drive
  // should add to cancel this robot's measured drift: drive then prefers the gait turning by
  // about this much (firmware/drive.h). 0 = drive straight.
  double heading_trim_deg_per_cycle = 0.0;
};

// A finite trim within +-kMaxHeadingTrimDegPerCycle; else false and *why names the key,
// the value and the range.
bool validate_heading_trim(double deg_per_cycle, std::string* why);

// Uncalibrated start: servo i on channel i-1, 1500 us centre, 636.62 us/rad, 900..2100 us,
// reference robot joint limits. Same values as firmware/etc/calibration.toml (tested); what
// crawl6d uses when the calibration file does not exist yet.
CalibrationSet default_calibration();

// File format: one [[servo]] table per servo, every ServoCalibration field required:
//   [[servo]]
//   servo = 1
//   channel = 0
//   direction = 1          # +1 or -1
//   zero_pulse_us = 1500.0
//   us_per_rad = 636.62
//   min_pulse_us = 500.0
//   max_pulse_us = 2500.0
//   min_angle_rad = -0.5236
//   max_angle_rad = 0.5236
// and, before the first [[servo]], optionally heading_trim_deg_per_cycle = 0.0 (absent: 0).
// Each servo 1..6 exactly once, channels distinct. Errors (ConfigError) name file, the
// servo table (servo[2].zero_pulse_us) and the allowed range; unknown keys are errors.
CalibrationSet parse_calibration(const std::string& text, const std::string& file);
CalibrationSet load_calibration(const std::string& path);

// TOML text parse_calibration reads back to identical doubles.
std::string format_calibration(const CalibrationSet& cal);

// {"servos":[{"servo":1,"channel":0,...}, ...]} on one line, for `calib show`.
std::string calibration_json(const CalibrationSet& cal);

// Atomic replace: write `<dir>/.<name>.tmp-<pid>`, fsync it, rename over `path`, fsync the
// directory. On any failure the temp file is removed, the old file is left as it was, false is
// returned and *why names the step and errno text. Validates `cal` first (nothing written if bad).
// Stale temp files are removed first (remove_stale_temp_files).
bool save_calibration(const std::string& path, const CalibrationSet& cal, std::string* why);

// Temp files `<dir>/.<name>.tmp-<pid>` that a save killed half-way (kill -9, power cut) left
// beside `path`: removed, except this process's own and those of a process still running.
// Returns the paths removed; *why (may be null) gets the first failure (directory unreadable,
// unlink refused), which leaves the rest as they were. crawl6d calls it at start and in saves.
std::vector<std::string> remove_stale_temp_files(const std::string& path, std::string* why);

}  // namespace crawl6::firmware
