// Calibration against the compiled tables: description limits, count window, every pose.
#include "firmware/calibration_limits.h"

#include <cmath>
#include <cstdio>

#include "firmware/output_stage.h"
#include "units/units.h"

namespace crawl6::firmware {

namespace {

using crawl6::units::kDegPerRad;

std::string rad_deg(double a_rad) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g rad (%.2f deg)", a_rad, a_rad * kDegPerRad);
  return b;
}

std::string range(double lo_rad, double hi_rad) {
  char b[96];
  std::snprintf(b, sizeof b, "[%.6g, %.6g] rad ([%.2f, %.2f] deg)", lo_rad, hi_rad, lo_rad * kDegPerRad,
                hi_rad * kDegPerRad);
  return b;
}

// What the chip makes of one joint angle of servo index i.
struct Reach {
  const ServoCalibration& cal;  // as calibrated
  ServoCalibration effective;   // joint limits narrowed to the count window's ends
  double period_us;
  long lo = 0, hi = 0;          // count window
};

// The angle servo index i needs in pose p is driven: inside the joint limits and its nearest
// count inside the count window (so within half a count of the effective range, where the
// output holds the same count as at its end); else *why names servo, pose, angle and range.
bool pose_inside(const Reach& r, std::size_t i, const tables::Pose& p, const std::string& what, std::string* why) {
  const double a = p.angle_rad[i];
  const ServoCalibration& c = r.cal;
  const double per_count_us = r.period_us / hal::pca9685::kCountsPerPeriod;
  const long n = std::lround((c.zero_pulse_us + c.direction * c.us_per_rad * a) / per_count_us);
  if (a >= c.min_angle_rad && a <= c.max_angle_rad && n >= r.lo && n <= r.hi) return true;
  if (why) {
    char tail[256];
    std::snprintf(tail, sizeof tail, ", min_angle_rad..max_angle_rad [%.6g, %.6g] rad within min_pulse_us..max_pulse_us [%g, %g] us in whole counts of %.2f us",
                  c.min_angle_rad, c.max_angle_rad, c.min_pulse_us, c.max_pulse_us, per_count_us);
    *why = "servo " + std::to_string(c.servo) + ": " + what + " needs " + rad_deg(a) +
           ", outside what its calibration drives: " + range(r.effective.min_angle_rad, r.effective.max_angle_rad) +
           tail + "; fix the calibration or the tables";
  }
  return false;
}

bool sequence_inside(const Reach& e, std::size_t i, const tables::PoseSequence* seq, const std::string& what,
                     std::string* why) {
  if (seq == nullptr) return true;
  for (std::size_t k = 0; k < seq->pose_count; ++k) {
    if (!pose_inside(e, i, seq->poses[k], what + " pose " + std::to_string(k), why)) return false;
  }
  return true;
}

}  // namespace

bool check_calibration_limits(const tables::TableSet& tables, const ServoCalibration* cal, double period_us,
                              std::string* why) {
  for (std::size_t i = 0; i < kServos; ++i) {
    const ServoCalibration& c = cal[i];
    char err[400];
    if (!check_count_window(c, period_us, err, sizeof err)) {
      if (why) *why = err;
      return false;
    }
    const double lo = tables.limits.min_angle_rad[i], hi = tables.limits.max_angle_rad[i];
    if (c.min_angle_rad < lo || c.max_angle_rad > hi) {
      if (why) {
        *why = "servo " + std::to_string(c.servo) + ": joint limits min_angle_rad..max_angle_rad " +
               range(c.min_angle_rad, c.max_angle_rad) +
               " reach beyond the robot description's " + range(lo, hi) + " (robot " + tables.robot_hash + ")";
      }
      return false;
    }
    Reach e{c, effective_calibration(c, period_us), period_us};
    count_window(c, period_us, &e.lo, &e.hi);
    if (!pose_inside(e, i, tables.stand, "the stand pose", why)) return false;
    for (std::size_t g = 0; g < tables.gait_count; ++g) {
      const tables::GaitTable& gt = *tables.gaits[g];
      const std::string name = std::string("gait '") + gt.name + "'";
      for (std::size_t k = 0; k < gt.keyframe_count; ++k) {
        if (!pose_inside(e, i, gt.keyframes[k], name + " keyframe " + std::to_string(k), why)) return false;
      }
      if (!sequence_inside(e, i, gt.entry, name + " entry", why)) return false;
      for (std::size_t t = 0; t < tables::kTransitionPoints; ++t) {
        if (!sequence_inside(e, i, gt.exit[t], name + " exit[" + std::to_string(t) + "]", why)) return false;
      }
    }
  }
  return true;
}

double driver_period_us(double oscillator_hz, double freq_hz, std::string* why) {
  std::uint8_t prescale = 0;
  if (!hal::pca9685::prescale_for(oscillator_hz, freq_hz, &prescale, why)) return 0.0;
  return 1e6 / hal::pca9685::actual_freq_hz(oscillator_hz, prescale);
}

void effective_calibrations(const ServoCalibration* cal, double period_us, ServoCalibration* out) {
  for (std::size_t i = 0; i < kServos; ++i) out[i] = effective_calibration(cal[i], period_us);
}

}  // namespace crawl6::firmware
