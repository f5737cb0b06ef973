// One candidate geometry judged on the thesis's combined workspace (chapter 6.3): configuration
// evaluation on a grid, sample evaluation over all six sequences, spins both ways, singularity
// distance; the work split over the ranks of a Collective so the result is the same for any rank
// count (each piece is computed whole by one rank and combined by exact sums / bitwise ors).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/design/settings.h"

namespace crawl6::tools::design {

// The ranks that share an evaluation. A plain process: rank 0 of 1, both reductions no-ops.
struct Collective {
  int rank = 0;
  int size = 1;
  std::function<void(void* bytes, size_t n)> or_bytes;     // in place, over all ranks
  std::function<void(double* values, size_t n)> sum;       // in place, over all ranks
};

inline constexpr int kSequenceCount = 6;

struct Metrics {
  int status = 0;                 // 0 = evaluated; 1 = invalid description; 2 = fails a standing check
  std::string problem;            // why, when status != 0
  double objective = 0.0;         // maximised
  int n = 0;                      // grid points per dimension
  uint64_t feasible_configs = 0;
  uint64_t grid_configs = 0;
  uint64_t feasible_samples = 0;  // over all sequences and non-zero steps
  double transition_margin_m = 0.0;  // best over sequences and non-zero steps (0 when none)
  int best_sequence = -1;         // index into all_gait_sequences(), -1 none
  int best_mx = 0, best_my = 0;
  double step_spacing_m = 0.0;
  std::array<double, kSequenceCount> sequence_margin_m{};  // best per sequence (-inf none -> 0 with count 0)
  std::array<uint64_t, kSequenceCount> sequence_feasible{};
  bool spin_found[2] = {false, false};  // anticlockwise [1,2,3,4], clockwise [1,4,3,2]
  double spin_margin_m[2] = {0.0, 0.0};  // worst lift-off margin at the four transitions
  double type1_standing = 0.0, type2_standing = 0.0;
  double type1_p90_feasible = 0.0;  // 90th percentile over sampled feasible grid configurations
  double type2_max_feasible = 0.0;
};

// Evaluates the description `d` (already built from a parameter vector) on an n^6 grid.
// `threads` per rank. All ranks must call it with the same arguments.
Metrics evaluate_description(const nlohmann::json& d, const Settings& s, int n, const Collective& c, int threads);

// The weighted objective from the metrics (status != 0 -> a large penalty).
double objective_value(const Metrics& m, const Weights& w, const SpinSettings& spin);

// Exact text round trip of every field (hex floats) for the journal.
std::string metrics_to_text(const Metrics& m);
bool metrics_from_text(const std::string& text, Metrics* m);

}  // namespace crawl6::tools::design
