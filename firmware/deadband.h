// Deadband-aware command shaping for hobby servos that ignore small setpoint changes (thesis 4.2).
//
// Works in PWM counts (the grid the servo really sees). The servo keeps its setpoint s until a
// command c arrives with |c - s| > deadband; so the smallest step it ever takes is S counts,
// the least integer above deadband + margin. The shaper tracks s and:
//  (a) at rest sends s again unless a count it would accept is closer to the target (by a
//      hysteresis); each such move shrinks the error, so a resting servo never hunts;
//  (b) in motion holds s while |target - s| < S/2, then jumps to round(target + lead) with
//      lead = max(S, motion per tick)/2 in the direction of the error, so the staircase is
//      centred on the trajectory instead of lagging it by ~S/2. Using the error's sign rather
//      than the velocity's keeps reversals right: past a peak the setpoint overshoots by at
//      most S/2 and the next jump comes S/2 below it;
//  (c) rounds to the nearest count and only then enforces the S step, so quantisation adds no
//      one-sided bias (jumps land on s +- S exactly in the slow regime).
//
// Synchronous steps (DeadbandSteps::synchronous, shape_group): the rules above applied to
// each servo alone give every servo its own staircase, so the six servos step in different
// ticks. With four feet down the stance has no free degree of freedom: each single-servo step
// strains the closed chains until the feet slide. shape_group lets the servos step together.
// The pacer is the moving servo that needs its next S step soonest; tau = half the ticks
// between its steps. A tick is a step tick when any moving servo's own rule (b) steps along
// its motion; then every other moving servo takes the reachable count (its setpoint, or one
// >= S away) nearest to its target tau ticks ahead, so a step tick commands the trajectory
// near one instant, the foot shape the IK made consistent, instead of a mix of instants.
// Such a step is kept only while it leaves at most 3/4 S of error. Servos other than the
// pacer wait up to tau (at most S/4) beyond rule (b)'s S/2 before stepping on their own: they
// become eligible tau before their centred instant, so waiting as long after it keeps their
// staircase centred and lets most of their steps fall on step ticks. Resting servos keep rule
// (a); the rounding is to the nearest reachable count in either direction, so (c) holds.
// Trade-off: synchronous steps track a little less tightly than independent ones (mean and max
// error; bench_daemon --deadband-only prints both against the naive baseline, figures in
// docs/measurements.md), which is why independent is the default.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "units/units.h"

namespace crawl6::firmware {

// How the servos' staircases relate: each servo on its own, or stepping in the same ticks.
enum class DeadbandSteps { independent, synchronous };
// The config file's words for them (firmware/config.cpp).
inline const char* to_string(DeadbandSteps steps) {
  return steps == DeadbandSteps::synchronous ? "synchronous" : "independent";
}

struct DeadbandConfig {
  double deadband_rad = units::rad_from_deg(0.5);   // servo dead zone, 0..5 deg
  double margin_rad = units::rad_from_deg(0.05);  // extra so a step is surely taken
  bool shaping = true;  // false: send round(target) every tick (the naive baseline)
  DeadbandSteps steps = DeadbandSteps::independent;
};
bool validate(const DeadbandConfig& config, std::string* why);

// Per-servo shaper state. No allocation; one call per tick.
class DeadbandShaper {
 public:
  // deadband/margin in counts for this servo's calibration and PWM period.
  void configure(double deadband_counts, double margin_counts, bool shaping);
  // Outputs were off: the servo's setpoint is unknown, the next command is sent unshaped.
  void reset() { known_ = false; }

  // Proposed count for a continuous target (counts) moving motion_counts (>= 0) per tick.
  // wait_counts (>= 0) holds a moving servo that much beyond rule (b)'s S/2 (shape_group).
  std::uint16_t shape(double target_counts, double motion_counts, double wait_counts = 0.0) const;
  // What was really sent after the final clamps; updates the model of the servo setpoint.
  void commit(std::uint16_t sent_counts);
  // The count nearest x_counts that the servo would take or already holds: its setpoint or a
  // count >= S away from it (ties keep the setpoint). Needs known().
  std::uint16_t nearest_reachable(double x_counts) const;
  // Shaping applies (on, setpoint known) and motion_counts per tick is not rest.
  bool moving(double motion_counts) const;

  int min_step_counts() const { return step_; }
  bool known() const { return known_; }
  std::uint16_t setpoint_counts() const { return setpoint_; }

 private:
  double deadband_counts_ = 0.0;
  int step_ = 1;
  bool shaping_ = true;
  bool known_ = false;
  std::uint16_t setpoint_ = 0;
};

// One tick of synchronous shaping for n servos (see the top of this file). target_counts and
// velocity_counts (signed, counts per tick) per servo; use[i] false (or use null = all used)
// leaves out[i] untouched and servo i out of the step decision. Returns true when this was a
// step tick. No allocation.
bool shape_group(const DeadbandShaper* shapers, const double* target_counts, const double* velocity_counts,
                 const bool* use, std::size_t n, std::uint16_t* out);

// Reference model of a deadband servo for tests and the benchmark: takes a command only when
// it differs from the present setpoint by more than deadband (strictly), else ignores it.
class DeadbandServoModel {
 public:
  explicit DeadbandServoModel(double deadband_counts) : deadband_counts_(deadband_counts) {}
  // Returns true when the servo accepted the command (moved its setpoint).
  bool command(double counts);
  bool powered() const { return powered_; }
  double setpoint_counts() const { return setpoint_; }
  unsigned accepted() const { return accepted_; }

 private:
  double deadband_counts_;
  bool powered_ = false;
  double setpoint_ = 0.0;
  unsigned accepted_ = 0;
};

}  // namespace crawl6::firmware
