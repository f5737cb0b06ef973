// Shared helpers of the gait tests: the reference description and a deterministic sampler.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "tests/support/source_tree.h"

namespace crawl6::gait::test {

inline std::string reference_path() { return crawl6::test::source_dir() + "/gait/robots/reference.json"; }

inline const RobotDescription& reference() {
  static const RobotDescription d = load_robot_description(reference_path());
  return d;
}

// splitmix64: same sequence on every platform (std:: distributions are not specified bit-exactly).
// Thesis eqs. (3.9) and (3.10): foot contact points (x, y) on the floor, foot 1 at (0.11, 0.11).
inline std::array<Eigen::Vector2d, kLegCount> thesis_stance_xy_m(int equation) {
  using V = Eigen::Vector2d;
  if (equation == 9) return {V(0.11, 0.11), V(-0.095, 0.065), V(-0.095, -0.065), V(0.17, -0.05)};
  return {V(0.11, 0.11), V(-0.065, 0.11), V(-0.11, -0.08), V(0.11, -0.095)};
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed) {}
  double uniform(double lo, double hi) {
    uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return lo + (hi - lo) * (static_cast<double>(z >> 11) * 0x1.0p-53);
  }
  // Uniform in the description's joint-limit box.
  MotorAngles in_limits(const RobotDescription& d) {
    MotorAngles q;
    for (int i = 0; i < kServoCount; ++i)
      q[i] = uniform(d.servos[i].min_angle_rad, d.servos[i].max_angle_rad);
    return q;
  }

 private:
  uint64_t s_;
};

}  // namespace crawl6::gait::test
