// Scenarios of the host simulation (stand, walk a gait N cycles, fault injection) and the summary
// figures of a run: distance per cycle vs the commanded step, drift, heading, slip, stability
// margin, falls, tracking and foot-space error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host_sim/simulation.h"

namespace crawl6::host_sim {

struct ScenarioConfig {
  // Gait to walk; "" = stand only. default_gait_name() picks the default crawl.
  std::string gait;
  std::int64_t cycles = 3;
  double period_s = 0.0;     // 0 = the gait's default_period_s
  double settle_s = 1.0;     // standing still after the stand ramp, before walking
  double hold_after_s = 1.0; // standing after the exit sequence
  double stand_s = 5.0;      // stand-only scenario: how long to hold after the ramp
  // Fault injection at these simulated times (< 0: never).
  double estop_at_s = -1.0;      // the e-stop input goes active
  double i2c_fault_at_s = -1.0;  // every I2C transfer NACKs from then on
  double stop_at_s = -1.0;       // a `stop` command is posted
  double run_after_fault_s = 1.0;  // keep simulating this long after a fault (robot limp)
};

// "crawl" or "crawl_forward" if compiled in, else the first "crawl*" gait with a forward step, else
// any "crawl*" gait; "" when none.
std::string default_gait_name(const tables::TableSet& tables);

// Between the same phase (the first transition point) of consecutive cycles, from the four feet:
// at both ends the mechanism has the same shape, so the feet moved as one rigid body; its planar
// fit (least squares) gives the turn and the displacement of the feet's centroid. Not the base:
// at a transition point the base is turned against the feet by the stance's twist (about -12 deg
// for crawl_forward), so its x axis is not the walking direction.
struct CycleFigures {
  double start_t_s = 0.0;
  // Displacement in the walking frame: the base heading standing at home before the walk (where
  // base and stance are aligned), turned by the feet's rotation in the cycles before this one.
  double dx_m = 0.0;
  double dy_m = 0.0;
  double dyaw_rad = 0.0;    // rotation of the feet, anticlockwise seen from above positive
};

struct Summary {
  std::string scenario;      // one line: what was run
  bool completed = false;    // the scenario ran to its end without a fault it did not ask for
  std::string end_state;     // daemon state/stage at the end
  std::string fault_reason;  // safety reason latched, "" when none
  std::vector<std::string> problems;  // refused commands, timeouts

  double commanded_step_m[2] = {0, 0};  // per cycle, from the table
  double commanded_rotation_rad = 0.0;
  std::vector<CycleFigures> cycles;
  // First sample -> last (standing before and after), in the heading frame of the first.
  double total_dx_m = 0.0, total_dy_m = 0.0;
  double heading_change_rad = 0.0;
  double max_foot_slip_m = 0.0;   // largest horizontal travel of a foot centre while it stayed down
  // Largest distance a foot's contact point slid on the floor over the run (Sample::foot_slid_m:
  // sliding only; the centre travel above also counts the sphere rolling).
  double max_foot_slid_m = 0.0;
  double max_sink_m = 0.0;        // deepest foot penetration below its radius
  double min_margin_m = 0.0, avg_margin_m = 0.0;  // over samples with >= 3 feet down while live
  std::int64_t samples_under_3_feet = 0;          // live samples with fewer than three feet down
  // The fall test, over every sample (also after a fault, when the robot is limp): episodes with
  // the base more than SimulationConfig::fall_tilt_excess_rad away from the attitude the gait plans
  // (Sample::tilt_excess_rad) or the body within body_contact_clearance_m of the floor.
  int falls = 0;
  std::int64_t body_contact_samples = 0;  // samples with the body that close to the floor
  double min_body_clearance_m = 0.0;      // lowest non-foot point of the body over the run
  double max_tilt_excess_rad = 0.0;       // largest deviation from the planned attitude
  double fall_tilt_excess_rad = 0.0;      // the threshold used (copied from the config)
  double max_tilt_rad = 0.0;              // largest base tilt from the vertical (planned or not)
  // Tipping while walking (live samples in the walking or stopping state): the CoM outside the
  // polygon of the feet that are down (Sample::margin_m < 0, or fewer than three feet down).
  double walk_s = 0.0;
  double tipping_s = 0.0;
  double tipping_depth_m = 0.0;  // deepest: the CoM's largest distance outside (0 = never outside)
  // Feet the plan has down but that are more than kUnplannedLiftM above the floor while walking:
  // episodes (rising edges, per foot) and the highest such lift.
  int unplanned_lifts = 0;
  double max_unplanned_lift_m = 0.0;
  double max_tracking_error_rad = 0.0;  // |commanded - actual| over live, non-limp samples
  int max_tracking_servo = 0;           // 1..6
  double max_foot_space_error_m = 0.0;  // while walking (stage cycle); NaN when not walking
  // Start and stop times (simulated s; < 0 when the run has none): the walk command (the last
  // sample before the daemon walks), the first sample of the periodic cycle (the first step),
  // the first sample of the exit after it (the stop's transition point) and standing still after
  // that exit.
  double command_t_s = -1.0, first_step_t_s = -1.0, exit_t_s = -1.0, standing_t_s = -1.0;
  bool ended_all_feet_down = false;
  int end_feet_touching = 0;       // carrying load at the end (the rest hover within the gap)
  double end_max_hover_m = 0.0;    // highest foot-sphere bottom above the floor at the end
  double sim_s = 0.0;
  double wall_s = 0.0;  // not deterministic: printed, never written to result files
  double cpu_s = 0.0;   // CPU time of the simulation loop's thread; not deterministic either
  double timestep_s = 0.0;  // physics time step (the speed goal, >= 4x on one core, is at 1e-4 s)
};

// A foot the plan has down counts as lifted when its sphere is this far above the floor (a planned
// step lifts 10..30 mm; a resting stance hovers up to ~3 mm, see SimulationConfig::foot_down_gap_m).
inline constexpr double kUnplannedLiftM = 0.005;

// Speed goal: the full simulation at a 1e-4 s time step at least this many times real time
// on one core (thread CPU time).
inline constexpr double kRealTimeGoal = 4.0;

// The fall test, one sample: body-floor contact or base tilt from the planned attitude beyond
// SimulationConfig::fall_tilt_excess_rad. crawl6-sim, --script and crawl6-campaign all count
// episodes of this.
bool is_falling(const Sample& s, const SimulationConfig& config);

// Runs the scenario on a fresh simulation (post stand, wait for the hold, walk, wait for the exit,
// hold). Never throws for daemon refusals: they land in Summary::problems.
Summary run_scenario(Simulation& sim, const ScenarioConfig& scenario);

// Summary figures of an already-run simulation (what run_scenario computes at its end).
Summary summarize(const Simulation& sim, const ScenarioConfig& scenario);

// Human-readable summary. with_timing adds wall and CPU time and the real-time factors
// (non-deterministic).
std::string format_summary(const Summary& s, bool with_timing);

}  // namespace crawl6::host_sim
