// Statics of a solved crawl6 configuration: centre of mass from the description's mass table,
// support triangles and the closest-edge stability margin (thesis 3.1, Table 2.2), and capsule-based
// self-collision clearance between the legs' parts.
#pragma once

#include <array>

#include <Eigen/Core>

#include "gait/kinematics.h"
#include "gait/robot_description.h"

namespace crawl6::gait {

// Centre of mass in B: base, six servo links (turned by q), four rods (CoM at com_rod_s_m on the
// rod) and twenty passive links (CoM at their midpoints).
Eigen::Vector3d centre_of_mass_base_m(const RobotDescription& d, const MotorAngles& q_rad,
                                      const std::array<LegPose, kLegCount>& legs);
// Same, in W, for a solved stance.
Eigen::Vector3d centre_of_mass_world_m(const RobotDescription& d, const IkResult& stance);

// SP_f (thesis Fig. 3.1): the triangle of the three feet other than f.
struct SupportTriangle {
  int lifted_leg = 0;                             // f, 0-based (SP_{f+1} in the thesis)
  // The three stance legs, 0-based, in the order f+1, f+2, f+3 (mod 4): neighbour, opposite
  // neighbour -- so the edge legs[0]-legs[2] is the long diagonal shared with SP of the opposite foot.
  std::array<int, 3> legs{};
  std::array<Eigen::Vector2d, 3> vertices_xy_m;   // W floor projections of their foot centres
  double margin_m = 0.0;   // CoM projection to the closest edge; negative outside (= -distance)
  bool contains_com = false;
};

struct StabilityReport {
  Eigen::Vector3d com_world_m{0, 0, 0};
  Eigen::Vector2d com_xy_m{0, 0};                 // floor projection of the CoM
  std::array<SupportTriangle, kLegCount> sp;      // sp[f] = SP_{f+1}
};

// Signed closest-edge margin of point p for triangle t: inside, the distance to the nearest edge;
// outside, minus the distance to the triangle. Degenerate (collinear) triangles count as outside.
double closest_edge_margin_m(const Eigen::Vector2d& p, const std::array<Eigen::Vector2d, 3>& t);

// Signed closest-edge margin of p for the convex hull of `count` (3 or 4) floor points: inside, the
// distance to the nearest hull edge; outside, minus the distance to the hull. Collinear points
// (no area) count as outside. With three points it equals closest_edge_margin_m; with four it is
// the margin when all four feet are down (the host simulation's contacts).
double support_margin_m(const Eigen::Vector2d& p, const Eigen::Vector2d* points, int count);

// Support triangles from CoM and foot floor projections (both W).
StabilityReport stability(const Eigen::Vector3d& com_world_m,
                          const std::array<Eigen::Vector2d, kLegCount>& feet_xy_m);
// Support triangles of a solved stance (feet = its foot-centre projections).
StabilityReport stability(const RobotDescription& d, const IkResult& stance);

// Parts that carry a collision capsule: the five passive links (LinkRole 0..4) and the rod.
inline constexpr int kRodPart = kLinksPerLeg;
inline constexpr int kPartsPerLeg = kLinksPerLeg + 1;
const char* part_name(int part);  // link_role_name(part) or "rod"

struct ClearanceReport {
  double min_clearance_m = 0.0;  // smallest capsule surface distance between parts of different legs
  int leg_a = 0, part_a = 0;     // the closest pair (0-based legs, parts as above)
  int leg_b = 0, part_b = 0;
  bool ok = false;               // min_clearance_m >= the description's min_clearance_m
};

// Self-collision clearance of a configuration (legs in any one frame, e.g. B). Parts of one leg are
// not checked against each other: they meet at the rod by design.
ClearanceReport self_clearance(const RobotDescription& d,
                               const std::array<LegPose, kLegCount>& legs);

// Smallest distance between segments [p0, p1] and [q0, q1].
double segment_distance_m(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                          const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

}  // namespace crawl6::gait
