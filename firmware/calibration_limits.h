// What a calibration may ask of the robot: checked against the compiled tables' joint limits
// and poses, and narrowed to the angles the chip can really be driven to.
#pragma once

#include <string>

#include "firmware/servo_map.h"
#include "tables/gait_table.h"

namespace crawl6::firmware {

// Start-up and control-thread check (allocates) of six calibrations, servo 1..6 at index
// 0..5, that pass validate_calibrations, for the tables they will play and the PWM period the
// driver runs at. False, with *why naming the servo and, where it applies, the gait, the pose
// and the angle, when a servo's
//  - count window holds fewer than two counts (check_count_window);
//  - joint limits reach beyond the robot description's (tables.limits);
//  - calibrated range (effective_calibration's joint limits: the joint limits within the pulse
//    window, in whole counts) excludes its angle in the stand pose, a keyframe, or an entry or
//    exit pose of a compiled gait: that gait would run pinned at the limit.
bool check_calibration_limits(const tables::TableSet& tables, const ServoCalibration* cal, double period_us,
                              std::string* why);

// The PWM period (us) a PCA9685 runs at for this oscillator and requested frequency (the
// prescale rounds the frequency; count windows and reachable angles depend on the period). 0,
// with *why, when no prescale gives that frequency.
double driver_period_us(double oscillator_hz, double freq_hz, std::string* why);

// effective_calibration of each of the six (cal passes check_calibration_limits): what the
// core is given, so its joint limits (the commanded angle in status, the refusal of set/jog)
// are the angles the chip really drives.
void effective_calibrations(const ServoCalibration* cal, double period_us, ServoCalibration* out);

}  // namespace crawl6::firmware
