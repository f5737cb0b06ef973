// Whole-robot stance IK per grid configuration, warm-started along the snake.
#include "gait/search/stance_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "gait/statics.h"

namespace crawl6::gait::search {

namespace {

std::array<Eigen::Vector3d, kLegCount> targets_of(const FeetXY& feet, double foot_radius_m) {
  std::array<Eigen::Vector2d, kLegCount> xy;
  for (int i = 0; i < kLegCount; ++i) xy[i] = Eigen::Vector2d(feet[i].x, feet[i].y);
  return feet_on_floor(xy, foot_radius_m);
}

// Which of its two solutions each link's servo angle is on (bit 5 leg + link: the sign of
// d g / d q = -d . dP/dq, d the link vector, dP/dq = axis x (P - axis point)).
uint32_t sheet_of(const Kinematics& kin, const IkResult& r) {
  const RobotDescription& d = kin.description();
  uint32_t bits = 0;
  int b = 0;
  for (int leg = 0; leg < kLegCount; ++leg)
    for (int k = 0; k < kLinksPerLeg; ++k, ++b) {
      const ServoDescription& s = d.servos[d.legs[leg].links[k].servo_idx];
      const Eigen::Vector3d P = r.legs[leg].servo_point_m[k];
      const Eigen::Vector3d dv = r.legs[leg].rod_point_m[k] - P;
      if (dv.dot(s.axis.cross(P - s.axis_point_m)) > 0) bits |= 1u << b;
    }
  return bits;
}

}  // namespace

StanceSolver::StanceSolver(const Kinematics& kin, const StanceSolverOptions& opt)
    : kin_(kin), opt_(opt), home_sheet_(sheet_of(kin, kin.home())) {}

ConfigRecord StanceSolver::solve_cold(const FeetXY& feet) {
  prev_ok_ = false;
  have_base_ = false;
  return solve(feet, nullptr);
}

ConfigRecord StanceSolver::solve_warm(const FeetXY& feet) {
  // Only the neighbour's own solution, and only one inside the limits, is a good start: after an
  // unsolvable configuration the last good one can be many grid steps back, and a failed warm
  // attempt costs a full iteration budget before the solver falls back to its cold start anyway.
  // (That the start never comes from outside the limits is what lets the prefilter skip such
  // configurations without changing any later record.)
  return solve(feet, prev_ok_ ? &last_good_ : nullptr);
}

double StanceSolver::predicted_excess_rad(const FeetXY& feet) {
  double distance_m = 0.0;  // L1 over the eight foot coordinates
  for (int i = 0; i < kFeet; ++i)
    distance_m += std::fabs(feet[i].x - base_feet_[i].x) + std::fabs(feet[i].y - base_feet_[i].y);
  if (!have_base_ || distance_m > opt_.prefilter_max_step_m ||
      chain_m_ + distance_m > opt_.prefilter_max_distance_m ||
      base_margin_rad_ >= opt_.prefilter_max_step_rad - opt_.prefilter_margin_rad)
    return std::numeric_limits<double>::quiet_NaN();
  prediction_ = kin_.predict_stance(targets_of(feet, kin_.description().rod.foot_radius_m), base_);
  prediction_m_ = distance_m;
  const MotorAngles& q = prediction_.q_rad;
  // A long step is a poor prediction (near a singularity, or toward another branch): no verdict.
  double step_rad = 0.0;
  for (int j = 0; j < kServoCount; ++j) step_rad = std::max(step_rad, std::fabs(q[j] - base_.q_rad[j]));
  if (!(step_rad <= opt_.prefilter_max_step_rad)) return std::numeric_limits<double>::quiet_NaN();
  double excess = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < kServoCount; ++j) {
    const ServoDescription& s = kin_.description().servos[j];
    excess = std::max({excess, s.min_angle_rad - q[j], q[j] - s.max_angle_rad});
  }
  return excess;
}

bool StanceSolver::rejects(const FeetXY& feet) {
  const double e = predicted_excess_rad(feet);
  if (!(e > opt_.prefilter_margin_rad)) return false;  // NaN (nothing to predict from) solves
  // Skipped: for the next warm start the state is what solving a configuration outside the
  // limits leaves. The prediction becomes the prefilter's base, so a run of configurations beyond
  // the limits is screened step by step, up to prefilter_max_distance_m from a solved one.
  prev_ok_ = false;
  base_ = prediction_;
  base_feet_ = feet;
  chain_m_ += prediction_m_;
  base_margin_rad_ = -e;
  return true;
}

ConfigRecord StanceSolver::solve(const FeetXY& feet, const IkResult* warm) {
  const RobotDescription& d = kin_.description();
  const std::array<Eigen::Vector3d, kLegCount> target = targets_of(feet, d.rod.foot_radius_m);
  // The warm attempt without solve_stance's own cold retry, which is done here: a cold retry that
  // ends outside the limits would otherwise be solved a second time below, to the same result.
  SolveOptions ik = opt_.ik;
  if (prefilter_) {
    ik.stall_after_iterations = opt_.prefilter_stall_after_iterations;
    ik.stall_beyond_limits_rad = opt_.prefilter_stall_beyond_limits_rad;
    ik.stall_residual_m = opt_.prefilter_stall_residual_m;
  }
  SolveOptions warm_only = ik;
  warm_only.retry_cold_on_wrong_branch = false;
  last_ = kin_.solve_stance(target, warm, warm ? warm_only : ik);
  bool stalled = last_.report.stalled;
  if (warm && ik.retry_cold_on_wrong_branch && !(last_.report.converged && last_.assembly_ok)) {
    const int spent = last_.report.iterations;
    last_ = kin_.solve_stance(target, nullptr, ik);
    last_.report.iterations += spent;
    stalled = stalled || last_.report.stalled;
  } else if (warm && last_.report.converged && last_.assembly_ok && !last_.within_limits()) {
    // The loop closures have more than one motor-angle solution per stance (each servo pin
    // circle meets its link sphere twice). A warm start can slide onto an out-of-limit one while
    // the in-limit one exists; the cold start from the standing pose (mid-range) finds the latter.
    IkResult cold = kin_.solve_stance(target, nullptr, ik);
    stalled = stalled || cold.report.stalled;
    if (cold.feasible()) last_ = cold;
  }
  const IkResult& r = last_;

  ConfigRecord rec;
  if (stalled && !(r.report.converged && r.assembly_ok && r.within_limits())) {
    // Given up without an in-limit solution: what the full solve would have stored is unknown,
    // so it is a rejection, and like one it leaves no warm start and no prefilter base.
    prev_ok_ = false;
    rec.flags = kRejected;
    return rec;
  }
  for (int i = 0; i < kLegCount; ++i) {
    if (!r.assembly[i].ok) rec.branch |= static_cast<uint8_t>(1u << i);
  }
  for (const LimitViolation& v : r.limit_violations) rec.limit_mask |= static_cast<uint8_t>(1u << (v.servo_number - 1));
  for (int j = 0; j < kServoCount; ++j) rec.motor_rad[j] = static_cast<float>(r.q_rad[j]);
  rec.ik_residual_m = static_cast<float>(r.report.residual_m);
  const bool solved = r.report.converged && r.assembly_ok;
  prev_ok_ = solved && r.within_limits();
  if (solved && sheet_of(kin_, r) == home_sheet_) {
    // Inside the limits by this much, a step the prefilter trusts cannot end beyond them by its
    // margin: predicting from this base could never reject, so it is not tried.
    base_margin_rad_ = std::numeric_limits<double>::infinity();
    for (int j = 0; j < kServoCount; ++j) {
      const ServoDescription& sv = d.servos[j];
      base_margin_rad_ = std::min({base_margin_rad_, r.q_rad[j] - sv.min_angle_rad, sv.max_angle_rad - r.q_rad[j]});
    }
    base_ = r;
    base_feet_ = feet;
    have_base_ = true;
    chain_m_ = 0.0;
  }
  if (!solved) return rec;
  rec.flags |= kIkOk;
  if (r.within_limits()) {
    // Clearance only inside the limits: outside them the record is infeasible already, and no
    // consumer reads its clearance (stored 0, kClearanceOk clear: "not checked").
    rec.flags |= kWithinLimits;
    const ClearanceReport cl = self_clearance(d, r.legs);
    rec.clearance_m = static_cast<float>(cl.min_clearance_m);
    if (cl.ok) rec.flags |= kClearanceOk;
  }
  const StabilityReport st = stability(d, r);
  rec.com_xy_m[0] = static_cast<float>(st.com_xy_m.x());
  rec.com_xy_m[1] = static_cast<float>(st.com_xy_m.y());
  for (int f = 0; f < kLegCount; ++f) {
    rec.margin_m[f] = static_cast<float>(st.sp[f].margin_m);
    if (st.sp[f].contains_com) rec.in_sp |= static_cast<uint8_t>(1u << f);
  }
  if (opt_.verify_with_fk && r.within_limits()) {
    // Independent check: the motors alone must put the feet on the targets. Only inside the
    // limits: far outside them FK from the standing pose may settle on another assembly.
    const FkResult fk = kin_.forward(r.q_rad, nullptr, opt_.ik);
    double err = fk.report.converged ? 0.0 : 1.0;
    for (int i = 0; i < kLegCount; ++i) {
      const Eigen::Vector3d w = r.base.position_m + r.base.rotation * fk.legs[i].foot_centre_m;
      err = std::max(err, (w - target[i]).norm());
    }
    rec.ik_residual_m = static_cast<float>(std::max(err, r.report.residual_m));
  }
  last_good_ = r;
  return rec;
}

SolverFactory stance_solver_factory(const Kinematics& kin, const StanceSolverOptions& opt) {
  return [&kin, opt] { return std::make_unique<StanceSolver>(kin, opt); };
}

}  // namespace crawl6::gait::search
