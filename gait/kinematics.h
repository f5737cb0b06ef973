// Closed-chain kinematics of the crawl6 robot: forward kinematics (motor angles -> rod poses) and
// whole-robot inverse kinematics (foot positions -> motor angles + base pose), both by Newton's
// method on the loop-closure equations with analytic Jacobians (no parallelogram closed form, so a
// CAD description that is not exactly parallel still solves).
//
// Frames: B = base frame (see robot_description.h); W = world frame, floor z = 0, z up.
// Per leg the unknowns are the foot-sphere centre f and the unit rod direction u (foot -> top);
// the rod's spin about u moves no joint and no foot, so it is not a variable. A point on the rod
// is f + s u. Each passive link k is the constraint |f + s_k u - P_k(q)| = L_k.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gait/robot_description.h"

namespace crawl6::gait {

using MotorAngles = std::array<double, kServoCount>;  // rad; index i = servo i+1
using Matrix12x6 = Eigen::Matrix<double, 12, 6>;

struct SolveOptions {
  double tolerance_m = 1e-12;   // converged when every link length error is below this
  int max_iterations = 50;
  // After a warm start that fails or ends on another assembly mode, solve again from the standing
  // pose (FK per leg, IK as a whole). Off: return the wrong-branch result as it is (flagged).
  bool retry_cold_on_wrong_branch = true;
  // Whole-robot IK only. > 0: give up (report.stalled) at the first Newton step after this many
  // whose full step the line search rejects. Far from any solution Newton halves its steps; near
  // one it takes them whole, so a screening caller (the grid search) can stop a hopeless solve
  // early. 0 (default): always run to max_iterations.
  int stall_after_iterations = 0;
  // Whole-robot IK only. > 0: also give up once every link is within stall_residual_m of its
  // length while a motor angle lies beyond its limit by more than this: so close to a solution
  // Newton moves the angles far less than that, so the solution is beyond the limits too.
  double stall_beyond_limits_rad = 0.0;
  double stall_residual_m = 1e-3;
};

struct SolveReport {
  int iterations = 0;           // Newton updates applied (0 = the start already solved it)
  double residual_m = 0.0;      // max over links of | |link vector| - length | at the result
  bool converged = false;
  // Stopped by SolveOptions::stall_after_iterations or stall_beyond_limits_rad: not converged,
  // and the assembly is not checked (assembly_ok false).
  bool stalled = false;
};

// Pose of one leg in B: enough to draw every bar and to place every mass.
struct LegPose {
  Eigen::Vector3d foot_centre_m{0, 0, 0};  // B
  Eigen::Vector3d rod_direction{0, 0, 1};  // B, unit, foot -> top
  std::array<Eigen::Vector3d, kLinksPerLeg> servo_point_m;  // B, link end on the servo link
  std::array<Eigen::Vector3d, kLinksPerLeg> rod_point_m;    // B, link end on the rod
  Eigen::Vector3d rod_top_m(double rod_length_m) const {
    return foot_centre_m + rod_length_m * rod_direction;
  }
};

// Thesis 3.4.2: each leg has several assembly modes; only the reference one is acceptable.
struct AssemblyCheck {
  bool rod_up = false;          // u_z > 0 in B
  int closure_det_sign = 0;     // sign of det of the leg's 6x6 closure Jacobian d(g)/d(f,u)
  // Sign of (d_a_upper x d_b_upper) . d_top (d = link vector servo -> rod): which of the two
  // three-sphere intersections the foot is on (the Delta-robot "elbow"). The closure determinant
  // alone does not see this flip when the link pairs are parallelograms.
  int triple_sign = 0;
  bool ok = false;              // rod_up && both signs equal those at the standing pose
};

struct FkResult {
  std::array<LegPose, kLegCount> legs;
  std::array<SolveReport, kLegCount> leg_reports;
  std::array<AssemblyCheck, kLegCount> assembly;
  SolveReport report;           // worst leg: max iterations, max residual, all converged
  bool assembly_ok = false;     // every leg on the reference branch
};

// Thesis 3.4.1. Condition numbers are of dimensionless (row- and column-scaled) Jacobians.
struct SingularityReport {
  // Type 2: a leg's closure Jacobian d(g)/d(f,u) is singular (the rod could move with the motors
  // locked). Per leg; infinity when exactly singular.
  std::array<double, kLegCount> type2_condition{};
  double type2_condition_max = 0.0;
  // Type 1: the motor -> foot-shape Jacobian (foot Jacobian with the six rigid-body motions of the
  // four feet projected out) loses rank: the motors can move without changing the stance shape
  // (e.g. the twist about z of rotationally symmetric stances).
  double type1_condition = 0.0;
  Eigen::Matrix<double, 6, 1> type1_singular_values = Eigen::Matrix<double, 6, 1>::Zero();
};

// Base pose: x_W = position_m + rotation * x_B.
struct BasePose {
  Eigen::Vector3d position_m{0, 0, 0};
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
};

struct LimitViolation {
  int servo_number = 0;         // 1..6
  double angle_rad = 0.0;
  double limit_rad = 0.0;       // the bound that is crossed
  double excess_rad = 0.0;      // > 0: how far beyond it
};

struct IkResult {
  MotorAngles q_rad{};
  BasePose base;                // W <- B
  std::array<LegPose, kLegCount> legs;       // B
  SolveReport report;           // residual over all 20 links
  std::array<AssemblyCheck, kLegCount> assembly;
  bool assembly_ok = false;
  std::vector<LimitViolation> limit_violations;  // reported, never clamped
  bool within_limits() const { return limit_violations.empty(); }
  // Solved, on the reference branch and within the joint limits.
  bool feasible() const { return report.converged && assembly_ok && within_limits(); }
  // Empty when feasible; otherwise why not, e.g. "servo 5 below its limit -0.785398 by 0.0312 rad".
  std::string problem() const;
  // Foot-sphere centre of leg `leg` (0-based) in W.
  Eigen::Vector3d foot_centre_world_m(int leg) const {
    return base.position_m + base.rotation * legs[leg].foot_centre_m;
  }
};

class Kinematics {
 public:
  // Precomputes the standing-pose solution (warm start and assembly reference). Throws
  // std::runtime_error if the description's standing pose does not assemble.
  explicit Kinematics(const RobotDescription& description);

  const RobotDescription& description() const { return d_; }

  // FK at q. Starts from `warm` (a previous solution, e.g. a neighbouring configuration) or,
  // when null, from the standing-pose solution; a leg that a warm start lands on another assembly
  // mode is solved again from the standing pose. Not clamped to the joint limits.
  FkResult forward(const MotorAngles& q_rad, const FkResult* warm = nullptr,
                   const SolveOptions& options = {}) const;

  // d(foot centres in B)/dq at a solved configuration, rows 3*leg + {x,y,z}.
  Matrix12x6 foot_jacobian(const MotorAngles& q_rad, const FkResult& fk) const;

  SingularityReport singularities(const MotorAngles& q_rad, const FkResult& fk) const;

  // Whole-robot IK: the four foot-sphere centres in W (a transition point has all four on the
  // floor: z = foot radius, see feet_on_floor) -> 6 motor angles and the base pose, solved together
  // (24 unknowns: q, base pose, four rod directions; 20 link + 4 unit-length equations; the feet
  // fix the base pose completely). Starts from `warm` (a neighbouring solution) or, when null,
  // from the standing pose moved and yawed to best fit the targets; if a warm start ends on another
  // assembly mode or fails, it is solved again from that cold start.
  IkResult solve_stance(const std::array<Eigen::Vector3d, kLegCount>& foot_centres_world_m,
                        const IkResult* warm = nullptr, const SolveOptions& options = {}) const;

  // Stepping phase: the three stance feet stay where `stance` put them, leg `swing_leg`
  // (0-based) goes to `swing_foot_centre_world_m`. Same solver as solve_stance.
  IkResult solve_step(const IkResult& stance, int swing_leg,
                      const Eigen::Vector3d& swing_foot_centre_world_m,
                      const IkResult* warm = nullptr, const SolveOptions& options = {}) const;

  // One full Newton step of solve_stance from `from` toward the targets (no line search, no
  // checks): a first-order prediction of a neighbouring stance's solution, for screening. Only
  // q_rad, base and legs[].rod_direction are filled, so it can be predicted from again. Costs
  // about one IK iteration.
  IkResult predict_stance(const std::array<Eigen::Vector3d, kLegCount>& foot_centres_world_m,
                          const IkResult& from) const;

  // The standing pose q_d as a solved stance: base level at standing_base_height_m above the
  // floor, base origin above the world origin.
  const IkResult& home() const { return home_; }
  const FkResult& home_fk() const { return home_fk_; }

  // Link-end positions on the servo links at q, in B.
  Eigen::Vector3d servo_point_m(int leg, int link, const MotorAngles& q_rad) const;

  // Joint-limit check against the description (empty when all inside).
  std::vector<LimitViolation> limit_violations(const MotorAngles& q_rad) const;

 private:
  struct Pin {            // a link end on a servo link, Rodrigues-ready: P = c + v cos + w sin + h (1 - cos)
    int servo_idx;
    Eigen::Vector3d c, v, w, h, axis;
    double rod_s_m, length_m;
  };
  void pins_at(int leg, const double* cos_q, const double* sin_q, Eigen::Vector3d* p,
               Eigen::Vector3d* dp_dq) const;
  AssemblyCheck check_assembly(int leg, const LegPose& pose) const;
  SolveReport solve_leg(int leg, const Eigen::Vector3d* p, const SolveOptions& opt,
                        Eigen::Vector3d* f, Eigen::Vector3d* u) const;
  double stance_equations(const std::array<Eigen::Vector3d, kLegCount>& target, const MotorAngles& q,
                          const Eigen::Vector3d& base_p, const Eigen::Matrix3d& base_r,
                          const std::array<Eigen::Vector3d, kLegCount>& rod_u, double* g_out,
                          double* j_out) const;
  IkResult solve_stance_from(const std::array<Eigen::Vector3d, kLegCount>& target,
                             const IkResult* warm, const SolveOptions& opt) const;
  void fill_leg_pose(int leg, const double* cos_q, const double* sin_q, const Eigen::Vector3d& f,
                     const Eigen::Vector3d& u, LegPose* pose) const;

  RobotDescription d_;
  std::array<std::array<Pin, kLinksPerLeg>, kLegCount> pins_;
  std::array<int, kLegCount> reference_det_sign_{};
  std::array<int, kLegCount> reference_triple_sign_{};
  FkResult home_fk_;
  IkResult home_;
};

// Foot-sphere centres for contact points (x, y) on the floor z = 0.
std::array<Eigen::Vector3d, kLegCount> feet_on_floor(
    const std::array<Eigen::Vector2d, kLegCount>& contact_xy_m, double foot_radius_m);

}  // namespace crawl6::gait
