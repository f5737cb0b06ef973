// Servo output mapping: joint angle (rad) -> pulse (us) -> PCA9685 counts, clamped last.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace crawl6::firmware {

// One servo's calibration: which channel, which way round, and its pulse/angle line.
struct ServoCalibration {
  int servo = 0;                 // 1..6, the robot description's servo index
  unsigned channel = 0;          // PCA9685 output 0..15
  int direction = 1;             // +1: larger pulse turns the joint counter-clockwise seen from above
  double zero_pulse_us = 1500;   // pulse at joint angle 0
  double us_per_rad = 636.62;    // pulse change per radian (~ 1000 us per 90 deg)
  double min_pulse_us = 500;     // pulse limits the horn can take without hitting a stop
  double max_pulse_us = 2500;
  double min_angle_rad = -0.5236;  // hard joint limits (robot description)
  double max_angle_rad = 0.5236;
};

// Checks ranges and consistency; on failure *why names servo and field, e.g.
// "servo 3: min_pulse_us (2600) must be < max_pulse_us (2500)".
bool validate(const ServoCalibration& cal, std::string* why);

// Joint angle -> pulse, joint limits applied first, pulse limits after.
double angle_to_pulse_us(const ServoCalibration& cal, double angle_rad);
// Inverse of the calibration line (no clamping): what angle a pulse means.
double pulse_us_to_angle_rad(const ServoCalibration& cal, double pulse_us);

// Pulse -> 12-bit OFF count for a PWM period, rounded to nearest (unbiased for a uniformly
// distributed fraction), then clamped into [ceil(min), floor(max)] of the calibrated pulse
// limits so the emitted pulse never leaves them -- this is the last stage before the bus.
std::uint16_t pulse_us_to_counts(const ServoCalibration& cal, double pulse_us, double period_us);
double counts_to_pulse_us(std::uint16_t counts, double period_us);

// Count window of a calibration: the whole counts [*lo, *hi] whose pulse lies inside both the
// joint-limit pulses (direction may reverse them) and the pulse limits, rounded inward, within
// 1..kMaxCount. Empty (*lo > *hi) when the two windows together are narrower than one count.
void count_window(const ServoCalibration& cal, double period_us, long* lo, long* hi);
// The count window holds at least two counts: with none every count leaves the calibration,
// with one the servo cannot move. On failure err (snprintf, no allocation) names the servo,
// the pulse window in us and the size of one count, e.g. "servo 1: no whole PCA9685 count
// lies in its pulse window [1500.00, 1501.00] us ...", and the keys to widen.
bool check_count_window(const ServoCalibration& cal, double period_us, char* err, std::size_t err_size);
// `cal` with its joint limits narrowed to the angles of its count window's two ends: the
// angles the chip really drives. Commanding inside them, the count means the commanded angle
// (to within rounding); beyond them the output clamps. Precondition: check_count_window.
ServoCalibration effective_calibration(const ServoCalibration& cal, double period_us);

}  // namespace crawl6::firmware
