// crawl6-design's bounds/weights file (TOML): which parameters are free and within what bounds,
// the objective's weights, the grids, the spin search and the acceptance checks.
#pragma once

#include <string>
#include <vector>

namespace crawl6::tools::design {

struct Weights {
  double transition_margin_per_mm = 1.0;  // best transition-point margin of the best straight gait
  double feasible_per_percent = 0.2;      // feasible share of the grid, in percent
  double spin_margin_per_mm = 0.5;        // worse of the two spins' lift-off margins
  double type1_per_decade = 2.0;          // - log10 of the Type-1 condition (standing / feasible set)
  double type2_per_decade = 0.5;          // - log10 of the worst Type-2 condition over the feasible set
};

struct SpinSettings {
  double beta_deg = 11.25;       // rotation per step, both directions
  int starts = 4;                // refine_spin starts per direction
  int samples_per_part = 5;
  double missing_margin_mm = -20.0;  // counted when no feasible spin is found
};

struct Checks {
  double max_type1_condition = 30.0;  // at the standing pose (90 deg / mirror symmetry -> infinite)
  double max_type2_condition = 1e4;   // at the standing pose
};

struct FreeParam {
  int index = 0;    // into param_specs()
  double min = 0.0, max = 0.0;
};

struct Settings {
  std::string source;                 // file name, for messages
  std::string text;                   // the file as read (hashed into the journal's identity)
  int screen_n = 5;
  int full_n = 9;
  Weights weights;
  SpinSettings spin;
  Checks checks;
  std::vector<FreeParam> free;        // in param_specs() order
  std::vector<std::pair<int, double>> fixed;  // overrides of template values
};

// Parses and checks the file; throws std::runtime_error "<file>: <key>: <what>, allowed <range>".
// `reference` is the template's parameter vector: every free parameter's bounds must contain it
// (the reference is the optimisation's start and a candidate itself).
Settings parse_settings(const std::string& toml_text, const std::string& source, const std::vector<double>& reference);
Settings load_settings(const std::string& path, const std::vector<double>& reference);

// Full parameter vector from the free values (fixed ones from the template or the file).
std::vector<double> full_params(const Settings& s, const std::vector<double>& reference, const std::vector<double>& free_values);

}  // namespace crawl6::tools::design
