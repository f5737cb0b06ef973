// Table interpolation: periodic Catmull-Rom cubic Hermite (C1, exact at keyframes) and sequences.
//
// Pure functions over tables/gait_table.h data, no HAL: crawl6d plays its tables with them, and the
// table generator in tools/ uses the same code to choose a keyframe spacing that stays within
// 0.01 deg of the dense IK trajectory.
#pragma once

#include <cstddef>

#include "tables/gait_table.h"

namespace crawl6::tables {

// Joint angles and their rates at one instant.
struct JointSample {
  double angle_rad[kJoints];
  // d angle / d (the sampled argument): rad per cycle from sample_periodic (phase), rad/s
  // from sample_sequence (time).
  double rate_rad_per_arg[kJoints];
};

// Wraps any phase into [0, 1).
double wrap_phase(double phase);

// Periodic cubic Hermite through the keyframes (keyframe k at phase k/n), tangents by
// Catmull-Rom (central differences), so the curve and its first derivative are continuous
// everywhere including the wrap. rate = d angle / d phase (rad per cycle).
void sample_periodic(const Pose* keyframes, std::size_t n, double phase, JointSample* out);
inline void sample_gait(const GaitTable& g, double phase, JointSample* out) {
  sample_periodic(g.keyframes, g.keyframe_count, phase, out);
}

// Duration of a sequence at time scale 1.
inline double sequence_duration_s(const PoseSequence& s) {
  return s.segment_s * static_cast<double>(s.pose_count - 1);
}

// Non-periodic cubic Hermite through the poses, Catmull-Rom tangents inside. End tangents are
// the given rates (rad/s at time scale 1; nullptr = at rest), so a sequence that joins a gait
// cycle can match the cycle's velocity there and the join is C1 too. t_s is clamped into
// [0, duration]. rate = d angle / dt (rad/s at time scale 1). A reversed sequence plays its poses
// last to first (sequence_pose), bit for bit as a stored reversed copy would.
void sample_sequence(const PoseSequence& s, double t_s, JointSample* out, const double* start_rate = nullptr,
                     const double* end_rate = nullptr);

// Rate (rad/s at time scale 1) of the gait at keyframe k: what a sequence joining it there
// uses as its end tangent. Time scale 1 means the cycle lasts default_period_s.
void gait_rate_at_keyframe(const GaitTable& g, std::size_t k, double* rate_rad_s);

// Largest |d angle / d phase| of any joint over the cycle (rad per cycle), sampled 8 times
// per segment; a walk command uses it to refuse a period the slew limit cannot follow.
double max_rate_per_cycle(const GaitTable& g);

// Moves *current toward target by at most max_step per joint; returns true when it arrived.
bool slew_toward(double* current, const double* target, double max_step, std::size_t n);

}  // namespace crawl6::tables
