// Keyframe fitting: the fewest keyframes of a dense IK trajectory that keep the daemon's own
// interpolation (tables/interpolate.h) within the error budget, for gait cycles and sequences.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "gait/kinematics.h"

namespace crawl6::tools::tablegen {

using Pose6 = std::array<double, 6>;

Pose6 to_pose(const gait::MotorAngles& q);
double max_abs_diff(const Pose6& a, const Pose6& b);

struct KeyframeChoice {
  std::size_t keyframes = 0;
  double max_error_deg = 0.0;   // daemon interpolation vs the dense IK trajectory
  std::size_t dense_samples = 0;
};

// An entry/exit sequence: planned by play_route (dense), then keyframed by finish_sequence.
struct GeneratedSequence {
  std::string name;
  std::vector<Pose6> poses;
  double segment_s = 0.0;
  KeyframeChoice keys;
  std::vector<int> foot_order;  // 1-based feet in the order they move
  double min_margin_m = 0.0;
};

// Fewest keyframes of the cycle `dense` (uniform phases, the last sample before the wrap), a
// multiple of 4 so the transition points are keyframes, whose periodic interpolation stays within
// max_err_deg of `verify`: an independent IK trajectory at uniform phases j / verify.size().
// Throws when no spacing does.
KeyframeChoice choose_periodic(const std::vector<Pose6>& dense, const std::vector<Pose6>& verify, double max_err_deg,
                               std::vector<Pose6>* keys);

// Fewest poses of the sequence `dense` (uniform spacing dt_s, both ends kept) whose sequence
// interpolation (at rest at both ends) stays within max_err_deg of every dense pose. Throws when
// no spacing does.
KeyframeChoice choose_sequence(const std::vector<Pose6>& dense, double dt_s, double max_err_deg,
                               std::vector<Pose6>* keys, double* segment_s);

}  // namespace crawl6::tools::tablegen
