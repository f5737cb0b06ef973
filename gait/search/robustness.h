// Robustness of a gait cycle's stability margin to servo-angle errors: with the motors off by
// delta the 0-DoF stance is overdetermined, the robot rests on three feet, and the CoM's margin in
// that triangle (placed on the floor) moves. Per sample: the margin's sensitivity to each servo
// (chain rule: analytic foot Jacobian, CoM Jacobian by differences of forward kinematics, margin
// geometry by differences), a linearised worst case over a box of errors, and a cycle summary
// (worst margins, share of the cycle tipping, lift-off margins) used to rank candidate paths.
//
// Frames: B = base frame (forward kinematics); the triangle's plane is placed on the floor, so a
// margin is measured in that plane, along its normal (gravity once the robot rests on it).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "gait/kinematics.h"
#include "gait/search/grid.h"

namespace crawl6::gait::search {

struct PathResult;

// Margin geometry of one support triangle from positions in B (no kinematics): the plane through
// the three stance feet is placed on the floor (its normal oriented along +z of B), the CoM and the
// feet are projected onto it along the normal.
struct PlacedMargin {
  double margin_m = 0.0;                // closest-edge signed margin (gait::closest_edge_margin_m)
  std::array<double, 3> edge_m{};       // signed distance to each edge's line, > 0 inside; edge e
                                        // joins stance feet e and e+1 (mod 3)
};
PlacedMargin placed_margin(const std::array<Eigen::Vector3d, 3>& stance_feet_b_m,
                           const Eigen::Vector3d& com_b_m);

struct RobustnessOptions {
  double servo_error_rad = 0.017453292519943295;  // half-width of the error box on every servo (1 deg)
  double com_step_rad = 1e-6;                      // central differences of the CoM Jacobian
  double geometry_step_m = 1e-7;                   // central differences of the margin geometry
  // A foot lifts "on an edge" when its lift-off margin under the error box is below this.
  double edge_lift_threshold_m = 0.0;
};

// Robustness of one path sample (the support triangle of PathSample::margin_m: the three feet
// other than the swing foot).
struct SampleRobustness {
  double margin_m = 0.0;                       // nominal, from forward kinematics of q
  std::array<double, kServoCount> dmargin_dq_m_per_rad{};  // sensitivity of margin_m
  // Linearised lower bound over |delta_k| <= servo_error_rad: the smaller of margin - sum |dm/dq|
  // delta and, per edge line, distance - sum |d(distance)/dq| delta (the closest edge can change
  // inside the box; the smallest edge bound covers it).
  double worst_margin_m = 0.0;
  bool four_down = false;                      // swing foot on the floor (transition, slide)
  double support_margin_m = 0.0;               // nominal margin of the loaded support: the
                                               // triangle in the swing, the four feet's hull else
};

// Margin (PathSample::margin_m semantics, but from the motors alone) at motor angles q, the swing
// foot `swing_leg` (0-based) off the support: full re-evaluation by forward kinematics and
// placement. `warm` may be null. Returns NaN when forward kinematics fails.
PlacedMargin margin_at(const Kinematics& kin, const MotorAngles& q_rad, int swing_leg,
                       const FkResult* warm = nullptr);

SampleRobustness sample_robustness(const Kinematics& kin, const MotorAngles& q_rad, int swing_leg,
                                   bool four_down, const RobustnessOptions& opt);

// Cycle summary. Lift-off of a step = its last sample with the swing foot on the floor before it
// rises (s = 0, or the end of a lift-off slide).
struct CycleRobustness {
  bool evaluated = false;
  double nominal_worst_margin_m = 0.0;   // smallest sample margin (PathResult::min_margin_m)
  double robust_worst_margin_m = 0.0;    // smallest worst_margin_m over the cycle
  double tipping_fraction = 0.0;         // samples with the CoM outside the loaded support
  double robust_tipping_fraction = 0.0;  // swing samples whose worst margin is < 0 (may tip)
  std::array<double, kFeet> liftoff_margin_m{};         // per step k (foot gait[k]), nominal
  std::array<double, kFeet> robust_liftoff_margin_m{};  // ... under the error box
  double min_liftoff_margin_m = 0.0, robust_min_liftoff_margin_m = 0.0;
  int edge_lifts = 0;                    // steps whose robust lift-off margin < the threshold
  double edge_lift_threshold_m = 0.0;    // RobustnessOptions::edge_lift_threshold_m used
  int worst_servo = 0;                   // 1..6: largest |dm/dq| at the robust worst sample
  double worst_phase = 0.0;              // cycle phase of the robust worst sample
};

// Evaluates every sample of a feasible path (path.samples). `per_sample` (optional) receives one
// entry per sample, in order.
CycleRobustness evaluate_robustness(const Kinematics& kin, const PathResult& path, const RobustnessOptions& opt,
                                    std::vector<SampleRobustness>* per_sample = nullptr);

// How candidate paths are ordered (evaluate_paths, search_spin, tablegen select).
enum class PathRanking {
  nominal,  // the thesis: average signed margin over the cycle
  robust,   // the worst lift-off margin under the error box (capped at the edge-lift threshold, so
            // every candidate clear of it ties), then the worst margin of the whole cycle under the
            // box, then the nominal worst margin, then the nominal ranking
};
const char* ranking_name(PathRanking r);
// "nominal" / "robust"; false for anything else.
bool parse_ranking(const char* text, PathRanking* out);

// True when x ranks before y (feasible first; ties: the lower grid index). Robust ranking needs
// robustness evaluated on both (else they compare nominally).
bool ranks_before(const PathResult& x, const PathResult& y, PathRanking ranking);

}  // namespace crawl6::gait::search
