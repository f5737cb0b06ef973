// crawl6-gait subcommands beyond the table and sample stages: path evaluation, spinning gaits and
// plots (tools/gait/path_commands.cpp), plus helpers shared with crawl6_gait.cpp.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gait/search/config_table.h"
#include "gait/search/grid.h"

namespace crawl6::tools::gait {

struct PathsArgs {
  std::string configs, robot, gait = "1342", step = "4,0", out_dir = ".";
  int k = 50;
  int threads = 2;
  int samples_per_part = 20;
  double lift_height_m = 0.03;
  int trajectories = 1;  // write the joint trajectory of this many best paths
  std::string ranking = "robust";  // search::PathRanking: robust or nominal
};

struct SpinArgs {
  std::string configs, robot, out_dir = ".";
  std::vector<double> beta_deg{5.625, 11.25, 22.5};
  int centre_steps = 0;  // rotation centres on the grid lattice within +-this many steps of the origin
  int k = 20;
  int threads = 2;
  int samples_per_part = 20;
  double lift_height_m = 0.03;
  int refine_starts = 0;  // > 0: also refine off the grid from this many starts per angle (refine_spin)
  std::string objective = "cycle";  // refine_spin objective: cycle, liftoff, lift or transitions
  bool centre_on_body = false;        // refine: rotate about the base at TP0 (turn on the spot)
  std::string ranking = "robust";     // search::PathRanking of the layouts and of the refined starts
};

// Arcs (turning crawls): one sequence and step, every turn in turn_deg to the left and right.
struct ArcArgs {
  std::string configs, robot, gait = "1342", step = "4,0", out_dir = ".";
  std::vector<double> turn_deg{5.0, 10.0};
  int k = 20;              // grid layouts simulated per turn
  int refine_starts = 40;  // refinement starts per turn (0: grid only)
  std::string objective = "liftoff";  // refine_spin objective
  int threads = 2;
  int samples_per_part = 20;
  double lift_height_m = 0.03;
  std::string ranking = "robust";
};

// The robustness report of a selection file's gaits (tools/tablegen/robustness_report.h).
struct RobustnessArgs {
  std::string robot = "gait/robots/reference.json", selection = "tables/selection.json";
  double servo_error_deg = 1.0;
  double edge_threshold_mm = 0.0;
};

struct PlotArgs {
  std::string configs, samples_csv, trajectory_csv, out_dir = ".", gait = "1342";
  int foot = 3;  // feasibility map of this foot (others at their grid centres)
  int64_t sample = -1;  // Fig. 3.18: transition maps of this initial configuration (with --gait, --step)
  std::string step = "4,0";
};

void add_path_options(CLI::App* cmd, PathsArgs* a);
void add_spin_options(CLI::App* cmd, SpinArgs* a);
void add_plot_options(CLI::App* cmd, PlotArgs* a);
void add_robustness_options(CLI::App* cmd, RobustnessArgs* a);
void add_arc_options(CLI::App* cmd, ArcArgs* a);
int run_paths(const PathsArgs& a);
int run_spin(const SpinArgs& a);
int run_plot(const PlotArgs& a);
int run_robustness(const RobustnessArgs& a);
int run_arc(const ArcArgs& a);

// Shared helpers (crawl6_gait.cpp).
crawl6::gait::search::ConfigTable load_checked(const std::string& path, const std::string& robot_path);
crawl6::gait::search::StepVector parse_step(const std::string& text);
std::string feet_text(const crawl6::gait::search::GridDefinition& g, uint32_t index);

}  // namespace crawl6::tools::gait
