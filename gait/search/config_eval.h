// Configuration evaluation driver (thesis 3.3.1, Alg. 1): walks the grid in snake order, chunk by
// chunk on a thread pool, asking a per-thread solver for each configuration's record.
//
// Determinism: every chunk starts with a cold solve and then warm-starts only from its own
// previous configuration, and chunk boundaries depend only on n; so the records are the same bytes
// for any thread count, and a resumed run (which redoes unfinished chunks whole) matches an
// uninterrupted one.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

#include "gait/search/config_table.h"
#include "gait/search/grid.h"

namespace crawl6::gait::search {

// Floor-frame foot targets of one configuration (foot 1 first, z = 0).
using FeetXY = std::array<Vec2, kFeet>;

// One per thread; not shared. Implementations fill every field of the record except kEvaluated
// and kFeasible, which the driver derives.
class ConfigSolver {
 public:
  virtual ~ConfigSolver() = default;
  // First configuration of a chunk: solve without relying on any earlier state.
  virtual ConfigRecord solve_cold(const FeetXY& feet) = 0;
  // Next configuration along the snake: may start from this object's previous solution.
  virtual ConfigRecord solve_warm(const FeetXY& feet) = 0;
  // Prefilter, asked (when EvalOptions::prefilter) before solve_warm for every configuration but
  // a chunk's first: true = proven infeasible without solving it, and the driver stores a
  // kRejected record instead. Contract: it never rejects a configuration that solve_warm would
  // find feasible, and a rejection must not change what later solves return -- the solver's next
  // solve starts as it would after any configuration outside the limits. The default rejects
  // nothing.
  virtual bool rejects(const FeetXY& feet) {
    (void)feet;
    return false;
  }
  // Told once, before the first solve, whether EvalOptions::prefilter is on. With it on, a solve
  // may also give up on a configuration it finds hopeless and return a record flagged kRejected,
  // under the same contract as `rejects`. The default ignores it.
  virtual void set_prefilter(bool on) { (void)on; }
};
using SolverFactory = std::function<std::unique_ptr<ConfigSolver>()>;

struct EvalOptions {
  int threads = 2;
  // Ask ConfigSolver::rejects before each warm solve, and let solves give up early on hopeless
  // configurations (ConfigSolver::set_prefilter). Same feasibility flags and the same bytes of
  // every record not rejected either way (tested); off solves every configuration to the end,
  // which the infeasible records' diagnostics (why, by how much) need.
  bool prefilter = true;
  // Set (e.g. from a SIGINT handler) to stop: running chunks are abandoned and left undone.
  const std::atomic<bool>* stop = nullptr;
  // Called on the calling thread about every 50 ms (every 1024 configurations when threads == 1,
  // which runs on the calling thread without starting any) with (done, total to do).
  std::function<void(uint64_t, uint64_t)> progress;
};

struct EvalStats {
  uint64_t evaluated = 0;  // configurations evaluated by this call
  uint64_t to_do = 0;      // configurations in the chunks that were not done at the start
  uint64_t rejected = 0;   // of `evaluated`, rejected by the prefilter or given up (kRejected)
  double wall_s = 0.0;
  bool interrupted = false;
};

// Evaluates every chunk of `t` not yet marked done. Records of abandoned chunks are reset to
// "not evaluated" so a partial table holds finished chunks only.
EvalStats evaluate_configs(ConfigTable* t, const SolverFactory& make_solver, const EvalOptions& opt);

}  // namespace crawl6::gait::search
