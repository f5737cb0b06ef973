// The support the gait plans at one instant: from the forward kinematics of the commanded angles
// (foot centres in B), which feet the plan has down and the base attitude it implies standing on
// them. The fall test compares the simulated attitude with this, so a gait that tilts the base by
// design (the crabs lean ~22 deg) is not counted as falling.
#pragma once

#include <array>

#include <Eigen/Core>

#include "gait/robot_description.h"

namespace crawl6::host_sim {

struct PlannedSupport {
  std::array<bool, gait::kLegCount> down{};
  int lifted = -1;  // the foot planned up (0-based), -1 = all four down
  // Unit normal of the planned support plane in B, pointing from the floor to the body (the floor's
  // "up" as the base would see it standing on the planned feet).
  Eigen::Vector3d up_b{0, 0, 1};
  double tilt_rad = 0.0;  // angle between up_b and B's z axis: the planned base tilt
};

// The four feet are planned down while none is more than lift_gap_m above the plane of the other
// three. Otherwise one foot is up, but which one the shape of one instant cannot tell: with one foot
// lifted, its diagonal foot also stands above the plane of ITS three others (often higher). The
// plan tells it by motion: the stance feet keep their distances (the plan does not slide them) and
// the swing foot moves against them. So when the stance leaves the plane, the lifted foot is the one
// whose distances to the others changed most since the previous instant (feet_prev_b; the highest
// foot without it), and it stays the lifted one until the four are planar again
// (`previous_lifted`: the previous instant's PlannedSupport::lifted, -1 at the start or after the
// forward kinematics failed). Foot centres in B.
PlannedSupport planned_support(const std::array<Eigen::Vector3d, gait::kLegCount>& feet_b,
                               const std::array<Eigen::Vector3d, gait::kLegCount>* feet_prev_b, double lift_gap_m,
                               int previous_lifted);

// Angle between the planned up direction and the floor's actual up direction, both in B
// (world_up_b = R_WB^T * (0, 0, 1)).
double tilt_excess_rad(const PlannedSupport& plan, const Eigen::Vector3d& world_up_b);

}  // namespace crawl6::host_sim
