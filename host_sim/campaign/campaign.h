// Monte-Carlo campaign engine (no MPI here): one run = crawl6-sim's scenario (stand, walk N cycles,
// exit) for one gait under one perturbation draw; its metrics as one CSV row; the checkpoint file;
// the per-gait summary and histograms. crawl6-campaign (campaign_main.cpp) distributes the runs.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "gait/robot_description.h"
#include "host_sim/campaign/perturbation.h"
#include "tables/gait_table.h"

namespace crawl6::host_sim::campaign {

struct CampaignParams {
  std::uint64_t seed = 1;
  std::vector<std::string> gaits;
  std::int64_t runs = 10;    // per gait
  std::int64_t cycles = 2;
  double period_s = 0.0;     // 0 = each gait's default period
  double timestep_s = 1e-4;
  PerturbationSpec perturbation;
  // Everything that decides the results, one "key=value" per field joined by ';' (the checkpoint's
  // first line): seed, runs, cycles, period, timestep, gaits, robot and tables hashes, perturbation.
  std::string canonical(const gait::RobotDescription& robot, const tables::TableSet& tables) const;
};

// One run to do: gait (index into CampaignParams::gaits) and run index.
struct Task {
  int gait = 0;
  std::int64_t index = 0;
};
// Every task in output order (gait, then index).
std::vector<Task> all_tasks(const CampaignParams& p);

// Success thresholds (progress per cycle in % of the commanded step or turn; heading drift of
// straight gaits in deg per cycle).
inline constexpr double kMinProgressPct = 80.0;
inline constexpr double kMaxProgressPct = 120.0;
inline constexpr double kMaxHeadingDriftDegPerCycle = 2.0;

// runs.csv's header (the columns of run_row).
std::string csv_header();
// Runs task `t` (its own simulation; needs no MujocoErrorScope, makes one) and returns its CSV row
// (no newline). Failures of the simulation itself (a MuJoCo error) give a row that says so.
std::string run_row(const CampaignParams& p, const Task& t, const gait::RobotDescription& robot,
                    const tables::TableSet& tables);

// (gait name, run index) of a row; false when the row does not parse.
bool row_key(const std::string& row, std::string* gait, std::int64_t* index);

// Checkpoint: first line "# crawl6-campaign checkpoint; <canonical>", then one row per finished
// run, each appended with one write() and fsync'd, so a killed campaign loses at most the run in
// flight. A last line without its newline (killed mid-write) is ignored and cut off on resume.
class Checkpoint {
 public:
  // Opens (creates) path. An existing file must carry the same canonical parameters: else
  // std::runtime_error naming each parameter that differs. Rows already there are loaded.
  Checkpoint(const std::string& path, const std::string& canonical);
  ~Checkpoint();
  Checkpoint(const Checkpoint&) = delete;
  Checkpoint& operator=(const Checkpoint&) = delete;
  void append(const std::string& row);
  // Finished rows keyed by (gait, index).
  const std::map<std::pair<std::string, std::int64_t>, std::string>& rows() const { return rows_; }
  bool resumed() const { return resumed_; }

 private:
  std::string path_;
  int fd_ = -1;
  bool resumed_ = false;
  std::map<std::pair<std::string, std::int64_t>, std::string> rows_;
};

// True when path exists (the campaign resumes from it).
bool file_exists(const std::string& path);

// "runs 12/60  20.0%  3.1 runs/min  ETA 15:29" (pure, for tests); no ETA before the first run.
std::string format_progress(std::uint64_t done, std::uint64_t total, double elapsed_s);

// runs.csv (header + rows in task order), summary.txt (per gait: success rate and the median,
// 10th/90th percentile and worst of each metric) and, unless no_plots, plots.gp + hist_<gait>.png
// (gnuplot). Rows must cover every task. Returns the summary text; *plots_why says why plots are
// missing ("" when written or not asked for).
std::string write_outputs(const std::string& dir, const CampaignParams& p, const std::vector<std::string>& rows,
                          bool no_plots, std::string* plots_why);

}  // namespace crawl6::host_sim::campaign
