// Servo output mapping: calibration checks, angle <-> pulse line, pulse -> clamped PCA9685 counts.
#include "firmware/servo_map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "hal/pca9685.h"

namespace crawl6::firmware {

namespace {
// Hobby servos take 500..2500 us; anything wider is a typo that could drive a horn into
// its stop, so calibration outside it is refused rather than trusted.
constexpr double kAbsMinPulseUs = 400.0;
constexpr double kAbsMaxPulseUs = 2600.0;
constexpr double kMaxAbsAngleRad = 3.2;

// Formats "servo N: <field message>"; values are passed as doubles so one format fits all.
template <typename... Args>
bool fail(std::string* why, int servo, const char* f, Args... values) {
  if (why) {
    char rest[200];
    std::snprintf(rest, sizeof rest, f, static_cast<double>(values)...);
    *why = "servo " + std::to_string(servo) + ": " + rest;
  }
  return false;
}
}  // namespace

bool validate(const ServoCalibration& c, std::string* why) {
  if (c.servo < 1 || c.servo > 6) return fail(why, c.servo, "servo index %g is outside [1, 6]", c.servo);
  if (c.channel >= hal::pca9685::kChannels) return fail(why, c.servo, "channel %g is outside [0, 15]", c.channel);
  if (c.direction != 1 && c.direction != -1) return fail(why, c.servo, "direction %g must be +1 or -1", c.direction);
  if (!std::isfinite(c.min_pulse_us) || c.min_pulse_us < kAbsMinPulseUs)
    return fail(why, c.servo, "min_pulse_us %g is below %g", c.min_pulse_us, kAbsMinPulseUs);
  if (!std::isfinite(c.max_pulse_us) || c.max_pulse_us > kAbsMaxPulseUs)
    return fail(why, c.servo, "max_pulse_us %g is above %g", c.max_pulse_us, kAbsMaxPulseUs);
  if (!(c.min_pulse_us < c.max_pulse_us))
    return fail(why, c.servo, "min_pulse_us (%g) must be < max_pulse_us (%g)", c.min_pulse_us, c.max_pulse_us);
  if (!(c.zero_pulse_us >= c.min_pulse_us && c.zero_pulse_us <= c.max_pulse_us))
    return fail(why, c.servo, "zero_pulse_us %g is outside [min_pulse_us, max_pulse_us] = [%g, %g]",
                c.zero_pulse_us, c.min_pulse_us, c.max_pulse_us);
  if (!std::isfinite(c.us_per_rad) || c.us_per_rad < 100.0 || c.us_per_rad > 2000.0)
    return fail(why, c.servo, "us_per_rad %g is outside [100, 2000]", c.us_per_rad);
  if (!std::isfinite(c.min_angle_rad) || !std::isfinite(c.max_angle_rad) || c.min_angle_rad < -kMaxAbsAngleRad ||
      c.max_angle_rad > kMaxAbsAngleRad || !(c.min_angle_rad < c.max_angle_rad))
    return fail(why, c.servo, "joint limits [%g, %g] rad must be ordered and within +-3.2", c.min_angle_rad,
                c.max_angle_rad);
  return true;
}

double angle_to_pulse_us(const ServoCalibration& c, double angle_rad) {
  if (!(angle_rad == angle_rad)) angle_rad = 0.0;  // NaN never reaches a servo
  if (angle_rad < c.min_angle_rad) angle_rad = c.min_angle_rad;
  if (angle_rad > c.max_angle_rad) angle_rad = c.max_angle_rad;
  double p = c.zero_pulse_us + c.direction * c.us_per_rad * angle_rad;
  if (p < c.min_pulse_us) p = c.min_pulse_us;
  if (p > c.max_pulse_us) p = c.max_pulse_us;
  return p;
}

double pulse_us_to_angle_rad(const ServoCalibration& c, double pulse_us) {
  return (pulse_us - c.zero_pulse_us) / (c.direction * c.us_per_rad);
}

std::uint16_t pulse_us_to_counts(const ServoCalibration& c, double pulse_us, double period_us) {
  const double per_count_us = period_us / hal::pca9685::kCountsPerPeriod;
  // Counts whose pulse still lies inside the calibrated limits.
  long lo = static_cast<long>(std::ceil(c.min_pulse_us / per_count_us - 1e-9));
  long hi = static_cast<long>(std::floor(c.max_pulse_us / per_count_us + 1e-9));
  if (lo < 1) lo = 1;  // count 0 would mean "no pulse" to the driver
  if (hi > hal::pca9685::kMaxCount) hi = hal::pca9685::kMaxCount;
  long n = (pulse_us == pulse_us) ? std::lround(pulse_us / per_count_us) : lo;
  if (n < lo) n = lo;
  if (n > hi) n = hi;
  return static_cast<std::uint16_t>(n);
}

double counts_to_pulse_us(std::uint16_t counts, double period_us) {
  return counts * period_us / hal::pca9685::kCountsPerPeriod;
}

namespace {
// Pulses the calibration allows: joint-limit pulses intersected with the pulse limits.
void pulse_window(const ServoCalibration& c, double* pmin_us, double* pmax_us) {
  const double pa = angle_to_pulse_us(c, c.min_angle_rad);
  const double pb = angle_to_pulse_us(c, c.max_angle_rad);
  *pmin_us = std::max(std::min(pa, pb), c.min_pulse_us);
  *pmax_us = std::min(std::max(pa, pb), c.max_pulse_us);
}
}  // namespace

void count_window(const ServoCalibration& c, double period_us, long* lo, long* hi) {
  const double per_count_us = period_us / hal::pca9685::kCountsPerPeriod;
  double pmin = 0, pmax = 0;
  pulse_window(c, &pmin, &pmax);
  // Inward rounding: every count in [lo, hi] is a pulse inside both windows.
  *lo = std::max(1L, static_cast<long>(std::ceil(pmin / per_count_us - 1e-9)));
  *hi = std::min(static_cast<long>(hal::pca9685::kMaxCount), static_cast<long>(std::floor(pmax / per_count_us + 1e-9)));
}

bool check_count_window(const ServoCalibration& c, double period_us, char* err, std::size_t err_size) {
  long lo = 0, hi = 0;
  count_window(c, period_us, &lo, &hi);
  if (hi - lo >= 1) return true;
  double pmin = 0, pmax = 0;
  pulse_window(c, &pmin, &pmax);
  const double per_count_us = period_us / hal::pca9685::kCountsPerPeriod;
  const char* what = lo > hi ? "no whole PCA9685 count lies" : "only one whole PCA9685 count lies";
  // What is wrong comes first: a CoreReply (kErrorChars) may cut the advice at the end.
  std::snprintf(err, err_size,
                "servo %d: %s in its pulse window [%.2f, %.2f] us (pulse and joint limits together); one count is "
                "%.2f us at %.2f Hz, it needs two: widen min_pulse_us..max_pulse_us or min_angle_rad..max_angle_rad",
                c.servo, what, pmin, pmax, per_count_us, 1e6 / period_us);
  return false;
}

ServoCalibration effective_calibration(const ServoCalibration& c, double period_us) {
  long lo = 0, hi = 0;
  count_window(c, period_us, &lo, &hi);
  const double a = pulse_us_to_angle_rad(c, counts_to_pulse_us(static_cast<std::uint16_t>(lo), period_us));
  const double b = pulse_us_to_angle_rad(c, counts_to_pulse_us(static_cast<std::uint16_t>(hi), period_us));
  ServoCalibration e = c;
  // Inside the joint limits also when a limit's pulse falls exactly on a count (rounding).
  e.min_angle_rad = std::max(std::min(a, b), c.min_angle_rad);
  e.max_angle_rad = std::min(std::max(a, b), c.max_angle_rad);
  return e;
}

}  // namespace crawl6::firmware
