// crawl6d.toml -> CoreConfig, the one place the daemon's keys meet the core's fields.
#include "firmware/core_config.h"

#include "units/units.h"

namespace crawl6::firmware {

namespace {
using crawl6::units::kPi;
double rad(double deg) { return deg * kPi / 180.0; }
}  // namespace

CoreConfig core_config(const DaemonConfig& c) {
  CoreConfig core;
  core.controller.max_slew_rad_per_s = rad(c.motion.slew_limit_deg_per_tick) * c.loop.rate_hz;
  core.deadband.deadband_rad = rad(c.motion.deadband_deg);
  core.deadband.steps = c.motion.deadband_steps;
  core.safety.i2c_retry_budget = static_cast<int>(c.i2c.retry_budget);
  core.safety.missed_deadline_limit = static_cast<int>(c.loop.overrun_streak_limit);
  core.safety.overrun_window_limit = static_cast<int>(c.loop.overrun_window_limit);
  core.safety.overrun_window_s = c.loop.overrun_window_s;
  core.safety.terminate_timeout_s = c.motion.stop_timeout_s;
  core.controller.drive_deadman_s = c.drive.deadman_s;
  return core;
}

}  // namespace crawl6::firmware
