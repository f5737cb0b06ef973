// Output stage: per-tick angle -> count pipeline with limits enforced last, one bus burst.
#include "firmware/output_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace crawl6::firmware {

bool validate_calibrations(const ServoCalibration* cal, std::string* why) {
  for (std::size_t i = 0; i < kServos; ++i) {
    if (!validate(cal[i], why)) return false;
    if (cal[i].servo != static_cast<int>(i + 1)) {
      if (why) *why = "calibration slot " + std::to_string(i + 1) + " holds servo " + std::to_string(cal[i].servo);
      return false;
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (cal[k].channel == cal[i].channel) {
        if (why) {
          *why = "servo " + std::to_string(i + 1) + ": channel " + std::to_string(cal[i].channel) +
                 " is already used by servo " + std::to_string(k + 1);
        }
        return false;
      }
    }
  }
  return true;
}

OutputStage::OutputStage(hal::pca9685::Driver& driver, const ServoCalibration* cal, const DeadbandConfig& deadband)
    : driver_(driver),
      period_us_(driver.period_us()),
      us_per_count_(driver.period_us() / hal::pca9685::kCountsPerPeriod),
      deadband_(deadband) {
  configure(cal);
  for (std::size_t i = 0; i < kServos; ++i) last_[i] = lo_[i];
  for (auto& b : burst_) b = hal::pca9685::ChannelCommand{};
}

void OutputStage::window(const ServoCalibration& c, std::uint16_t* lo, std::uint16_t* hi) const {
  long l = 0, h = 0;
  count_window(c, period_us_, &l, &h);
  *lo = static_cast<std::uint16_t>(l);
  *hi = static_cast<std::uint16_t>(h);
}

void OutputStage::configure(const ServoCalibration* cal) {
  unsigned lo_ch = hal::pca9685::kChannels, hi_ch = 0;
  for (std::size_t i = 0; i < kServos; ++i) {
    cal_[i] = cal[i];
    lo_ch = std::min(lo_ch, cal[i].channel);
    hi_ch = std::max(hi_ch, cal[i].channel);
    window(cal[i], &lo_[i], &hi_[i]);
    const double db_counts = deadband_.deadband_rad * cal[i].us_per_rad / us_per_count_;
    const double margin_counts = deadband_.margin_rad * cal[i].us_per_rad / us_per_count_;
    shaper_[i].configure(db_counts, margin_counts, deadband_.shaping);
  }
  first_channel_ = lo_ch;
  channel_count_ = hi_ch - lo_ch + 1;
}

bool OutputStage::accepts(const ServoCalibration* cal, bool live, const bool* relaxed, char* err,
                          std::size_t err_size) const {
  for (std::size_t i = 0; i < kServos; ++i) {
    if (!check_count_window(cal[i], period_us_, err, err_size)) return false;
  }
  if (!live) return true;  // nothing is driven: any calibration with a count window applies
  for (std::size_t i = 0; i < kServos; ++i) {
    if (!sent_[i] || (relaxed && relaxed[i])) continue;
    if (cal[i].channel != cal_[i].channel) {
      std::snprintf(err, err_size, "servo %zu: channel %u -> %u cannot change while the outputs are on (send off first)",
                    i + 1, cal_[i].channel, cal[i].channel);
      return false;
    }
    std::uint16_t lo = 0, hi = 0;
    window(cal[i], &lo, &hi);
    if (last_[i] < lo || last_[i] > hi) {
      std::snprintf(err, err_size,
                    "servo %zu: its present pulse %.1f us is outside the new limits [%.1f, %.1f] us; move it inside "
                    "first (set/jog) or send off",
                    i + 1, counts_to_pulse_us(last_[i], period_us_), counts_to_pulse_us(lo, period_us_),
                    counts_to_pulse_us(hi, period_us_));
      return false;
    }
  }
  return true;
}

void OutputStage::recalibrate(const ServoCalibration* cal) {
  // The servo holds the same pulse whatever the calibration says it means: keep the shapers'
  // model of that setpoint (configure() forgets it) for servos whose channel stays.
  bool known[kServos];
  std::uint16_t setpoint[kServos];
  for (std::size_t i = 0; i < kServos; ++i) {
    known[i] = shaper_[i].known() && cal[i].channel == cal_[i].channel;
    setpoint[i] = shaper_[i].setpoint_counts();
    if (cal[i].channel != cal_[i].channel) sent_[i] = false;
  }
  configure(cal);
  for (std::size_t i = 0; i < kServos; ++i) {
    if (known[i]) shaper_[i].commit(setpoint[i]);
  }
}

hal::Status OutputStage::write(const double* angle_rad, const double* rate_rad_s, double dt_s, const bool* relaxed) {
  for (auto& b : burst_) b = hal::pca9685::ChannelCommand{};  // full_off by default
  // Targets and velocities in counts of every servo with a usable angle, shaped together.
  double target_counts[kServos] = {};
  double velocity_counts[kServos] = {};
  bool shaped[kServos] = {};
  std::uint16_t proposed[kServos] = {};
  for (std::size_t i = 0; i < kServos; ++i) {
    if ((relaxed && relaxed[i]) || !std::isfinite(angle_rad[i])) continue;
    const ServoCalibration& c = cal_[i];
    const double a = std::clamp(angle_rad[i], c.min_angle_rad, c.max_angle_rad);
    target_counts[i] = angle_to_pulse_us(c, a) / us_per_count_;
    const double rate = std::isfinite(rate_rad_s[i]) ? rate_rad_s[i] : 0.0;
    // Signed counts per tick: a reversed servo's pulse falls as its angle rises.
    velocity_counts[i] = c.direction * rate * dt_s * c.us_per_rad / us_per_count_;
    shaped[i] = true;
  }
  if (deadband_.steps == DeadbandSteps::synchronous) {
    shape_group(shaper_, target_counts, velocity_counts, shaped, kServos, proposed);
  } else {
    for (std::size_t i = 0; i < kServos; ++i) {
      if (shaped[i]) proposed[i] = shaper_[i].shape(target_counts[i], std::fabs(velocity_counts[i]));
    }
  }
  for (std::size_t i = 0; i < kServos; ++i) {
    const ServoCalibration& c = cal_[i];
    if (relaxed && relaxed[i]) {
      // Limp: whatever moves it now, its setpoint is unknown when it is driven again.
      shaper_[i].reset();
      sent_[i] = false;
      continue;
    }
    std::uint16_t n = last_[i];  // a non-finite angle holds the last count...
    if (!shaped[i] && !sent_[i]) continue;  // ...or stays off if there is none
    if (shaped[i]) n = proposed[i];
    // Hard limits after every other stage: joint window, then servo_map's pulse clamp.
    n = std::clamp(n, lo_[i], hi_[i]);
    n = pulse_us_to_counts(c, counts_to_pulse_us(n, period_us_), period_us_);
    last_[i] = n;
    sent_[i] = true;
    hal::pca9685::ChannelCommand& cmd = burst_[c.channel - first_channel_];
    cmd.full_off = false;
    cmd.off_count = n;
  }
  const hal::Status st = driver_.write_channels(first_channel_, burst_, channel_count_);
  if (hal::ok(st)) {
    for (std::size_t i = 0; i < kServos; ++i) acked_[i] = sent_[i] ? last_[i] : 0;
  }
  for (std::size_t i = 0; i < kServos; ++i) {
    // A failed burst may have reached some channels: the servo setpoints are unknown then.
    if (!sent_[i]) continue;
    if (hal::ok(st)) {
      shaper_[i].commit(last_[i]);
    } else {
      shaper_[i].reset();
    }
  }
  return st;
}

hal::Status OutputStage::all_off() {
  forget_setpoints();
  return driver_.all_off();
}

hal::Status OutputStage::all_off_confirmed(bool* confirmed) {
  *confirmed = false;
  const hal::Status st = all_off();
  if (!hal::ok(st)) return st;
  return driver_.read_all_off(confirmed);
}

}  // namespace crawl6::firmware
