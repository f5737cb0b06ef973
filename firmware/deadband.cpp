// Deadband shaping: see deadband.h for the rules and why each one exists.
#include "firmware/deadband.h"

#include <cmath>
#include <sstream>

#include "units/units.h"

namespace crawl6::firmware {
namespace {

constexpr double kMaxDeadbandRad = units::rad_from_deg(5.0);
// Below this motion per tick (counts) the target counts as resting.
constexpr double kRestCountsPerTick = 1e-3;
constexpr double kRestHysteresisCounts = 0.1;
// Largest error (in steps S) a step taken for a step tick may leave against the target.
constexpr double kSyncErrorSteps = 0.75;
// Longest a servo other than the pacer waits for a step tick beyond rule (b)'s S/2 (in S).
constexpr double kSyncWaitSteps = 0.25;

std::uint16_t to_count(double c) {
  if (c < 0) return 0;
  if (c > 65535) return 65535;
  return static_cast<std::uint16_t>(std::lround(c));
}

}  // namespace

bool validate(const DeadbandConfig& config, std::string* why) {
  std::ostringstream os;
  if (!(config.deadband_rad >= 0 && config.deadband_rad <= kMaxDeadbandRad)) {
    os << "deadband_rad (" << config.deadband_rad << ") must be within [0, " << kMaxDeadbandRad << "]";
  } else if (!(config.margin_rad >= 0 && config.margin_rad <= kMaxDeadbandRad)) {
    os << "deadband margin_rad (" << config.margin_rad << ") must be within [0, " << kMaxDeadbandRad << "]";
  } else {
    return true;
  }
  if (why) *why = os.str();
  return false;
}

void DeadbandShaper::configure(double deadband_counts, double margin_counts, bool shaping) {
  deadband_counts_ = deadband_counts;
  // Least integer strictly above deadband + margin.
  step_ = static_cast<int>(std::floor(deadband_counts + margin_counts)) + 1;
  shaping_ = shaping;
  known_ = false;
}

std::uint16_t DeadbandShaper::shape(double target_counts, double motion_counts, double wait_counts) const {
  if (!shaping_ || !known_) return to_count(target_counts);
  const double s = setpoint_;
  const double e = target_counts - s;
  const double step = step_;
  if (motion_counts < kRestCountsPerTick) {
    // Rest: the servo can reach s itself or any count >= S away. Move only when that
    // strictly shrinks the error (by more than a hysteresis), so for a constant target the
    // error decreases with every move and the servo settles after at most a few: no hunting.
    const long ci = std::lround(target_counts);
    const long si = setpoint_;
    const long c = (std::labs(ci - si) >= step_) ? ci : si + (e > 0 ? step_ : -step_);
    if (c >= 0 && std::fabs(static_cast<double>(c) - target_counts) + kRestHysteresisCounts < std::fabs(e)) {
      return static_cast<std::uint16_t>(c);
    }
    return setpoint_;
  }
  if (std::fabs(e) < 0.5 * step + wait_counts) return setpoint_;
  const double dir = (e > 0) ? 1.0 : -1.0;
  const double lead = 0.5 * std::fmax(step, motion_counts);
  double c = std::round(target_counts + dir * lead);
  if (dir * (c - s) < step) c = s + dir * step;
  return to_count(c);
}

bool DeadbandShaper::moving(double motion_counts) const {
  return shaping_ && known_ && motion_counts >= kRestCountsPerTick;
}

std::uint16_t DeadbandShaper::nearest_reachable(double x_counts) const {
  const long si = setpoint_;
  const double d = x_counts - si;
  const long ci = std::lround(x_counts);
  if (std::labs(ci - si) >= step_) return to_count(static_cast<double>(ci));
  // Between the setpoint and one step away: the step only if it lands strictly closer.
  const long c = si + (d > 0 ? step_ : -step_);
  if (c >= 0 && c <= 65535 && std::fabs(static_cast<double>(c) - x_counts) < std::fabs(d)) {
    return static_cast<std::uint16_t>(c);
  }
  return setpoint_;
}

bool shape_group(const DeadbandShaper* shapers, const double* target_counts, const double* velocity_counts,
                 const bool* use, std::size_t n, std::uint16_t* out) {
  // The pacer is the moving servo that needs its next S-count step soonest; tau is half the
  // ticks between its steps, the common lead of a step tick.
  std::size_t pacer = n;
  double ticks_to_step = 1e300;
  for (std::size_t i = 0; i < n; ++i) {
    if (use && !use[i]) continue;
    const double speed = std::fabs(velocity_counts[i]);
    if (!shapers[i].moving(speed)) continue;
    const double ticks = shapers[i].min_step_counts() / speed;
    if (ticks < ticks_to_step) {
      ticks_to_step = ticks;
      pacer = i;
    }
  }
  const double tau_ticks = 0.5 * std::fmax(1.0, ticks_to_step);
  // A servo is due when its own staircase steps along its motion now. The others' own steps
  // wait up to tau (at most S/4) beyond rule (b)'s S/2: they become eligible at step ticks
  // tau before the centred instant, so waiting as long after it keeps them centred and lets
  // nearly every step fall on a step tick. A step of its own against the motion would undo a
  // step tick's lead (ping-pong), so it is never due; the step tick's bound covers it.
  auto own = [&](std::size_t i, bool* due) {
    const DeadbandShaper& sh = shapers[i];
    const double speed = std::fabs(velocity_counts[i]);
    const bool moving = sh.moving(speed);
    const double wait = (i == pacer || !moving) ? 0.0 : std::fmin(speed * tau_ticks, kSyncWaitSteps * sh.min_step_counts());
    const std::uint16_t c = sh.shape(target_counts[i], speed, wait);
    *due = moving && (static_cast<double>(c) - sh.setpoint_counts()) * velocity_counts[i] > 0;
    return c;
  };
  bool step_tick = false;
  for (std::size_t i = 0; i < n && !step_tick; ++i) {
    if (!use || use[i]) own(i, &step_tick);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (use && !use[i]) continue;
    const DeadbandShaper& sh = shapers[i];
    bool due = false;
    const std::uint16_t c_own = own(i, &due);
    if (!sh.moving(std::fabs(velocity_counts[i])) || due) {
      out[i] = c_own;  // unshaped, unknown or resting (rules (a), (c)), or its own step
    } else if (step_tick) {
      // The common lead may put the nearest reachable count up to S from the target; keep
      // the step only while it stays within 3/4 S, so the tracking bound stays near S/2.
      const std::uint16_t c = sh.nearest_reachable(target_counts[i] + velocity_counts[i] * tau_ticks);
      const bool near = std::fabs(c - target_counts[i]) <= kSyncErrorSteps * sh.min_step_counts();
      out[i] = near ? c : sh.setpoint_counts();
    } else {
      out[i] = sh.setpoint_counts();
    }
  }
  return step_tick;
}

void DeadbandShaper::commit(std::uint16_t sent_counts) {
  // Same acceptance rule as the servo, so the model follows what the servo really holds.
  if (!known_ || std::fabs(static_cast<double>(sent_counts) - setpoint_) > deadband_counts_) {
    setpoint_ = sent_counts;
    known_ = true;
  }
}

bool DeadbandServoModel::command(double counts) {
  if (!powered_ || std::fabs(counts - setpoint_) > deadband_counts_) {
    setpoint_ = counts;
    powered_ = true;
    ++accepted_;
    return true;
  }
  return false;
}

}  // namespace crawl6::firmware
