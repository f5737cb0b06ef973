// The real ConfigSolver: whole-robot IK with all four feet on the floor (gait/kinematics.h), then
// limits, self-collision clearance, CoM and the four support-triangle margins (gait/statics.h).
#pragma once

#include "gait/kinematics.h"
#include "gait/search/config_eval.h"

namespace crawl6::gait::search {

struct StanceSolverOptions {
  // Check each solution by forward kinematics from the solved motor angles and store the largest
  // foot-position error against the targets as ConfigRecord::ik_residual_m (otherwise the
  // solver's own loop-closure residual is stored).
  bool verify_with_fk = true;
  SolveOptions ik = default_ik_options();
  // Measured on the reference grid (9^6): every solvable configuration converges to 1e-12 m in
  // <= 10 Newton steps from the neighbour or from the standing pose (median 4); an unsolvable one
  // only burns the budget, so a larger one buys nothing.
  // Prefilter (ConfigSolver::rejects): one Newton step from the chunk's last solved configuration
  // on the standing pose's solution sheet (at most prefilter_max_distance_m away, L1 over the
  // eight foot coordinates) predicts the motor angles. A prediction that moves no servo by more
  // than prefilter_max_step_rad and lies beyond a servo limit by more than prefilter_margin_rad
  // rejects the configuration unsolved. The margin is about six times the worst prediction
  // error measured for in-limit configurations: see gait/search/README.md.
  double prefilter_margin_rad = 0.1;
  double prefilter_max_step_rad = 0.15;
  double prefilter_max_step_m = 0.031;      // base -> configuration, L1 over the foot coordinates
  double prefilter_max_distance_m = 0.061;  // solved base -> configuration through rejected ones
  // With the prefilter on, an IK attempt whose line search halves a step after this many Newton
  // steps gives up (SolveOptions::stall_after_iterations), and a configuration left without an
  // in-limit solution by it is stored kRejected. Measured on the 9^6 grid: no in-limit solution
  // ever halves a step after the first, while 97 % of the unsolvable stances halve one by the fifth:
  // see gait/search/README.md. 0: off.
  int prefilter_stall_after_iterations = 2;
  // With the prefilter on, an IK attempt also gives up once its link residual is below
  // prefilter_stall_residual_m with a motor angle beyond a limit by more than
  // prefilter_stall_beyond_limits_rad (SolveOptions::stall_beyond_limits_rad). Measured on the 9^6
  // grid: an attempt that ends inside the limits is never more than 0.013 rad beyond one once its
  // residual is below 1 mm. 0: off.
  double prefilter_stall_beyond_limits_rad = 0.1;
  double prefilter_stall_residual_m = 1e-3;
  static SolveOptions default_ik_options() {
    SolveOptions o;
    o.max_iterations = 10;
    return o;
  }
};

class StanceSolver : public ConfigSolver {
 public:
  // `kin` is shared read-only between threads and must outlive the solver.
  StanceSolver(const Kinematics& kin, const StanceSolverOptions& opt = {});
  ConfigRecord solve_cold(const FeetXY& feet) override;
  ConfigRecord solve_warm(const FeetXY& feet) override;
  bool rejects(const FeetXY& feet) override;
  void set_prefilter(bool on) override { prefilter_ = on; }
  // Largest limit excess (rad, < 0 inside) of the prediction `rejects` judges by; NaN when it
  // gives no verdict (no base close enough, a base that cannot lead beyond the margin, a step
  // longer than the cap). For tests and tuning; changes no state that a solve reads.
  double predicted_excess_rad(const FeetXY& feet);
  // The last full IK result (for tools that need more than the record).
  const IkResult& last() const { return last_; }

 private:
  ConfigRecord solve(const FeetXY& feet, const IkResult* warm);

  const Kinematics& kin_;
  StanceSolverOptions opt_;
  bool prefilter_ = false;
  IkResult last_;
  IkResult last_good_;
  // Warm starts come only from the previous configuration, and only when it was solved inside
  // the limits: so a configuration the prefilter skips (never inside the limits) changes nothing
  // for the next one, and feasible records are the same bytes with and without the prefilter.
  bool prev_ok_ = false;
  // The prefilter's base: the chunk's last solution (in or outside the limits) on the standing
  // pose's sheet, and its feet. Only those: a solution on another sheet of the loop closures
  // predicts that sheet, not the in-limit solution a cold start finds (measured: predictions
  // from any solution miss in-limit configurations by up to 0.5 rad).
  uint32_t home_sheet_ = 0;
  IkResult base_;
  FeetXY base_feet_{};
  double base_margin_rad_ = 0.0;  // smallest distance of its motor angles to a limit, < 0 outside
  double chain_m_ = 0.0;          // how far the base is from the last solved one (0: it is solved)
  IkResult prediction_;           // the last prediction, the next base if it rejects
  double prediction_m_ = 0.0;
  bool have_base_ = false;
};

SolverFactory stance_solver_factory(const Kinematics& kin, const StanceSolverOptions& opt = {});

}  // namespace crawl6::gait::search
