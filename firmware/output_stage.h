// Output stage: joint angles -> deadband shaping -> hard limits -> counts -> one PCA9685 burst.
//
// PWM frequency trade-off (pwm.freq_hz, default 50 Hz): one count is period/4096, 4.88 us at
// 50 Hz = 0.44 deg at ~637 us/rad, nearly the servo's 0.5 deg dead zone, so the smallest step
// a servo takes is 2 counts (0.88 deg). At 300 Hz a count is 0.81 us (0.07 deg) and the step
// is the dead zone itself, so tracking is tighter (bench_daemon prints both, with independent
// deadband steps, the default, and synchronous ones; figures in docs/measurements.md). Only
// digital servos accept 200-333 Hz frames; an analogue servo driven that fast overheats or
// jitters, so raise it only for servos rated for it.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/deadband.h"
#include "firmware/servo_map.h"
#include "hal/pca9685.h"
#include "tables/gait_table.h"

namespace crawl6::firmware {

constexpr std::size_t kServos = tables::kJoints;

// Calibrations of servos 1..6 at index 0..5: each validate()s, servo == index + 1, channels
// distinct. On failure *why names the servo and field.
bool validate_calibrations(const ServoCalibration* cal, std::string* why);

class OutputStage {
 public:
  // Construct after driver.init() succeeded (the count windows use the driver's real PWM
  // period). cal: six calibrations that pass validate_calibrations and, at that period,
  // check_count_window.
  OutputStage(hal::pca9685::Driver& driver, const ServoCalibration* cal, const DeadbandConfig& deadband);
  OutputStage(const OutputStage&) = delete;
  OutputStage& operator=(const OutputStage&) = delete;

  // One tick: angles (rad) and their rates (rad/s) of servos 1..6 over dt_s. Order of the
  // stages: joint-limit clamp -> pulse line -> deadband shaping in counts (all six servos
  // together when DeadbandConfig::steps is synchronous) -> final clamp into
  // the count window (joint limits AND calibrated pulse limits, rounded inward) ->
  // servo_map's pulse_us_to_counts clamp -> one burst over the channel span (channels in the
  // span that no servo uses are held full-off). A non-finite angle repeats the servo's last
  // count, or keeps it full-off if it never had one. relaxed (may be null): those servos'
  // channels full-off this tick and their setpoints forgotten. No allocation.
  hal::Status write(const double* angle_rad, const double* rate_rad_s, double dt_s, const bool* relaxed = nullptr);
  // Every output off (ALL_LED full-off) and servo setpoints forgotten.
  hal::Status all_off();
  // All-off and read back: ok with *confirmed set when the chip reports every channel full off.
  hal::Status all_off_confirmed(bool* confirmed);
  // Servo setpoints unknown (someone else turned the outputs off): next command unshaped.
  void forget_setpoints() {
    for (auto& s : shaper_) s.reset();
    for (bool& s : sent_) s = false;
  }

  // Live calibration change, in two steps so a refusal changes nothing. accepts(): false (err
  // names servo and reason) when a servo's new count window holds fewer than two counts
  // (check_count_window), or when `cal` would move a servo that is being driven -- its channel
  // changes, or the count it holds now lies outside the new window -- so applying it cannot
  // make the output jump or leave the new limits. `live` = outputs are on; relaxed servos
  // (may be null) are not driven. recalibrate(): takes `cal` (which passes
  // validate_calibrations), keeping what the deadband shapers know of servos on unchanged
  // channels. Neither allocates.
  bool accepts(const ServoCalibration* cal, bool live, const bool* relaxed, char* err, std::size_t err_size) const;
  void recalibrate(const ServoCalibration* cal);
  const ServoCalibration& calibration(std::size_t i) const { return cal_[i]; }

  // Count window [lo, hi] of servo index i (0..5) and what was last sent.
  std::uint16_t min_counts(std::size_t i) const { return lo_[i]; }
  std::uint16_t max_counts(std::size_t i) const { return hi_[i]; }
  std::uint16_t last_counts(std::size_t i) const { return last_[i]; }
  // What the chip holds on servo i's channel after the last burst it acknowledged (0 = full
  // off): a failed burst leaves the chip driving the previous counts, not last_counts(). (A
  // burst NACKed half-way may have changed some channels; nothing on the bus tells which.)
  std::uint16_t acked_counts(std::size_t i) const { return acked_[i]; }
  double period_us() const { return period_us_; }
  const DeadbandShaper& shaper(std::size_t i) const { return shaper_[i]; }

 private:
  hal::pca9685::Driver& driver_;
  ServoCalibration cal_[kServos];
  double period_us_;
  double us_per_count_;
  unsigned first_channel_ = 0;
  unsigned channel_count_ = 0;
  std::uint16_t lo_[kServos] = {};
  std::uint16_t hi_[kServos] = {};
  std::uint16_t last_[kServos] = {};
  bool sent_[kServos] = {};  // a count was ever emitted (a NaN before that keeps the channel off)
  std::uint16_t acked_[kServos] = {};
  // Count window of a calibration (joint limits and pulse limits, rounded inward).
  void window(const ServoCalibration& c, std::uint16_t* lo, std::uint16_t* hi) const;
  void configure(const ServoCalibration* cal);

  DeadbandConfig deadband_;
  DeadbandShaper shaper_[kServos];
  hal::pca9685::ChannelCommand burst_[hal::pca9685::kChannels];
};

}  // namespace crawl6::firmware
