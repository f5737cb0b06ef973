// crawl6-sim --script: timed drive commands (a file of protocol lines with times or durations),
// run through the daemon's own parser and drive mapping into the real-time core, and what the
// robot did for each line: the path, per-line progress and turn vs commanded, the closure error.
//
// Script format (one command per line, '#' starts a comment, blank lines ignored):
//   [at T] COMMAND [for N cycles | for S s]
//   repeat N  ...  end                         (the lines between, N times; may nest)
// COMMAND is a control-socket request (firmware/control_protocol.h) among drive, walk, stop,
// stand and period, checked by the daemon's parser. `at T` waits until T s after the script's
// start (the robot standing still); `for N cycles` holds the command until the gait it walks has
// completed N cycles (counted by the daemon); `for S s` holds it S simulated seconds; without
// either the next line follows at once. A drive in force is re-sent every 0.4 x drive.deadman_s,
// as crawl6ctl drive does. Errors name file:line and what is wrong.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/control_protocol.h"
#include "host_sim/simulation.h"

namespace crawl6::host_sim {

struct ScriptStep {
  int line = 0;              // 1-based line in the file
  std::string command;       // the protocol line as written
  firmware::control::Command parsed;
  double at_s = -1.0;        // >= 0: not before this script time
  double for_s = 0.0;        // > 0: hold this long
  std::int64_t for_cycles = 0;  // > 0: hold until the gait completed this many cycles
};

struct DriveScript {
  std::string file;
  std::vector<ScriptStep> steps;  // repeats expanded
};

// Throws std::invalid_argument "FILE:LINE: what is wrong" (also for a command the parser refuses,
// with its message). limits: firmware::table_limits of the tables the simulation plays.
DriveScript parse_drive_script(const std::string& text, const std::string& file,
                               const firmware::control::ProtocolLimits& limits);
DriveScript load_drive_script(const std::string& path, const firmware::control::ProtocolLimits& limits);

// What one step did, between the robot's stand poses around it where there are any (a gait's
// entry starts at the stand pose, where base and stance are aligned), else between the ticks
// its command and the next one were posted.
struct StepResult {
  int line = 0;
  std::string command;
  std::string reply;        // the daemon-side reply text (drive: gait chosen, step, turn)
  std::string gait;         // the gait it walked ("" for stop/stand)
  std::int64_t cycles = 0;  // cycles of that gait completed in the step
  double commanded_dx_m = 0.0;    // cycles x the table's step_m[0] / rotation
  double commanded_yaw_rad = 0.0;
  double dx_m = 0.0, dy_m = 0.0;  // CoM displacement in the base heading at the step's start
  double dyaw_rad = 0.0;          // base yaw change
  double start_t_s = 0.0, end_t_s = 0.0;
};

struct ScriptResult {
  std::string file;
  bool completed = false;       // every line ran, the robot ended standing, no fault
  std::vector<std::string> problems;  // "FILE:LINE: ..." refusals and timeouts
  std::vector<StepResult> steps;
  double start_com_m[2] = {0, 0}, end_com_m[2] = {0, 0};  // W, standing before and after
  double closure_m = 0.0;       // |end - start| of the CoM
  double heading_change_rad = 0.0;
  double mean_side_m = 0.0;     // mean |displacement| of the steps that walked a straight gait (no rotation)
  int falls = 0;                // episodes of is_falling (scenario.h)
  // Heading trim that would cancel the drift of the straight steps: minus their mean turn per
  // cycle (NaN when no straight gait walked).
  double straight_trim_deg_per_cycle = 0.0;
  double script_start_t_s = 0.0;
};

// Stands the robot, then runs the steps. heading_trim_deg_per_cycle as the calibration's.
ScriptResult run_drive_script(Simulation& sim, const DriveScript& script, double heading_trim_deg_per_cycle = 0.0);

std::string format_script_result(const ScriptResult& r);

// script_steps.csv (one row per step: boundaries, figures) and script_path.png (CoM path with the
// steps' start points numbered by line, feet tracks; from sim.csv, which must be written first).
// Returns the PNG path, or "" and *why when gnuplot failed.
std::string write_script_plot(const ScriptResult& r, const std::string& dir, std::string* why);

// crawl6-sim --script: runs it, writes sim.csv, script_summary.txt and (plots) the PNGs in
// out_dir, prints the result. 0 when it completed without a fall, else 1.
int run_script_and_report(Simulation& sim, const DriveScript& script, double heading_trim_deg_per_cycle,
                          const std::string& out_dir, bool plots);

}  // namespace crawl6::host_sim
