// crawl6-design's optimisation driver (rank 0): NLopt global stage on the screen grid, survivors
// re-evaluated on the full grid, NLopt local stage on the full grid, then the best full-grid
// candidate written as a robot description plus a comparison report. MPI-free: evaluations go
// through a callback (crawl6_design.cpp broadcasts them to the ranks).
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/design/evaluate.h"
#include "tools/design/settings.h"

namespace crawl6::tools::design {

struct RunOptions {
  std::string template_name;      // for the report and the output's note
  std::string journal_path;
  bool resume = false;
  std::string global_algorithm = "GN_CRS2_LM";
  std::string local_algorithm = "LN_COBYLA";
  int global_evals = 200;
  int local_evals = 60;
  int local_n = 0;                // grid of the local stage (0: the full grid); its best is then
                                  // evaluated on the full grid
  int survivors = 4;
  int population = 0;             // 0: NLopt's default
  double local_step = 0.05;       // initial step of the local method, fraction of each range
  unsigned long seed = 1;
  int stop_after = 0;             // > 0: stop after this many new evaluations (exit code 3)
  const std::atomic<bool>* stop = nullptr;
  bool progress = true;
  std::string out_json;           // best description ("" none)
  std::string report;             // markdown comparison ("" none)
  std::string name = "crawl6 reference design v2";
};

using Evaluator = std::function<Metrics(const std::vector<double>& full_params, int n)>;

struct RunResult {
  int exit_code = 0;              // 0 done, 3 stopped by stop_after, 130 by the stop flag
  Metrics reference_full, best_full;
  std::vector<double> best_params;
  int new_evaluations = 0, replayed = 0;
};

// Identity of a run for the journal: the settings file, template and everything that steers the
// search (not the budgets: a longer budget replays the shorter run's prefix).
std::string run_identity(const Settings& s, const nlohmann::json& tmpl, const RunOptions& o);

RunResult run_design(const Settings& s, const nlohmann::json& tmpl, const RunOptions& o, const Evaluator& eval);

// Names of the algorithms accepted for each stage.
std::vector<std::string> global_algorithms();
std::vector<std::string> local_algorithms();

}  // namespace crawl6::tools::design
