// Planned support plane and tilt from the commanded foot positions.
#include "host_sim/planned_support.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace crawl6::host_sim {
namespace {

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 of |a x b| and a . b: accurate for small angles, where acos of the dot product is not.
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

PlannedSupport planned_support(const std::array<Eigen::Vector3d, gait::kLegCount>& feet_b,
                               const std::array<Eigen::Vector3d, gait::kLegCount>* feet_prev_b, double lift_gap_m,
                               int previous_lifted) {
  PlannedSupport out;
  std::array<Eigen::Vector3d, gait::kLegCount> up{};
  std::array<double, gait::kLegCount> height_m{};
  int highest = 0;
  for (int f = 0; f < gait::kLegCount; ++f) {
    const Eigen::Vector3d& a = feet_b[(f + 1) % 4];
    const Eigen::Vector3d& b = feet_b[(f + 2) % 4];
    const Eigen::Vector3d& c = feet_b[(f + 3) % 4];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() > 0) n.normalize();
    if (n.z() < 0) n = -n;  // the body is above its feet
    up[f] = n;
    height_m[f] = n.dot(feet_b[f] - a);
    if (height_m[f] > height_m[highest]) highest = f;
  }
  out.down.fill(true);
  // Both "bottom" triangles of a stance with one foot up have the foot opposite them above their
  // plane (the lifted foot and its diagonal): the shape alone cannot tell them apart.
  if (height_m[highest] > lift_gap_m) {
    if (previous_lifted >= 0 && previous_lifted < gait::kLegCount) {
      out.lifted = previous_lifted;
    } else if (feet_prev_b) {
      double most_m = -1.0;
      for (int f = 0; f < gait::kLegCount; ++f) {
        double moved_m = 0.0;
        for (int j = 0; j < gait::kLegCount; ++j) {
          if (j != f) moved_m += std::abs((feet_b[f] - feet_b[j]).norm() - ((*feet_prev_b)[f] - (*feet_prev_b)[j]).norm());
        }
        if (moved_m > most_m) most_m = moved_m, out.lifted = f;
      }
    } else {
      out.lifted = highest;
    }
  }
  if (out.lifted >= 0) {
    out.down[out.lifted] = false;
    out.up_b = up[out.lifted];
  } else {
    out.up_b = (up[0] + up[1] + up[2] + up[3]).normalized();
  }
  out.tilt_rad = angle_between(out.up_b, Eigen::Vector3d::UnitZ());
  return out;
}

double tilt_excess_rad(const PlannedSupport& plan, const Eigen::Vector3d& world_up_b) {
  return angle_between(plan.up_b, world_up_b.normalized());
}

}  // namespace crawl6::host_sim
