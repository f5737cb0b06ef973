// Cubic Hermite interpolation of gait tables; allocation-free, safe for the 50 Hz tick.
#include "tables/interpolate.h"

#include <algorithm>
#include <cmath>

namespace crawl6::tables {
namespace {

// Hermite basis on u in [0,1] for values p0,p1 and tangents m0,m1 (per unit u).
inline void hermite(double p0, double p1, double m0, double m1, double u, double* value, double* deriv) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  *value = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
  *deriv = (6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * p1 + (3 * u2 - 2 * u) * m1;
}

}  // namespace

double wrap_phase(double phase) {
  double w = phase - std::floor(phase);
  // floor of a tiny negative number can leave exactly 1.0 after the subtraction.
  if (w >= 1.0) w = 0.0;
  return w;
}

void sample_periodic(const Pose* keyframes, std::size_t n, double phase, JointSample* out) {
  const double x = wrap_phase(phase) * static_cast<double>(n);
  std::size_t k = static_cast<std::size_t>(x);
  if (k >= n) k = n - 1;
  const double u = x - static_cast<double>(k);
  const Pose& pm = keyframes[(k + n - 1) % n];
  const Pose& p0 = keyframes[k];
  const Pose& p1 = keyframes[(k + 1) % n];
  const Pose& p2 = keyframes[(k + 2) % n];
  const double dn = static_cast<double>(n);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const double m0 = 0.5 * (p1.angle_rad[j] - pm.angle_rad[j]);
    const double m1 = 0.5 * (p2.angle_rad[j] - p0.angle_rad[j]);
    double v, d;
    hermite(p0.angle_rad[j], p1.angle_rad[j], m0, m1, u, &v, &d);
    out->angle_rad[j] = v;
    out->rate_rad_per_arg[j] = d * dn;  // d/du -> d/dphase
  }
}

void sample_sequence(const PoseSequence& s, double t_s, JointSample* out, const double* start_rate,
                     const double* end_rate) {
  const std::size_t last = s.pose_count - 1;
  const double x = std::clamp(t_s / s.segment_s, 0.0, static_cast<double>(last));
  std::size_t k = static_cast<std::size_t>(x);
  if (k >= last) k = last - 1;
  const double u = x - static_cast<double>(k);
  // The same k and u as for a stored copy, only the poses looked up in playing order: a reversed
  // sequence samples bit for bit like its reversed copy.
  const Pose& p0 = sequence_pose(s, k);
  const Pose& p1 = sequence_pose(s, k + 1);
  const Pose* pm = (k == 0) ? nullptr : &sequence_pose(s, k - 1);
  const Pose* p2 = (k + 1 == last) ? nullptr : &sequence_pose(s, k + 2);
  for (std::size_t j = 0; j < kJoints; ++j) {
    // Tangents per unit u: interior central differences, ends from the given rates.
    const double m0 = (k == 0) ? (start_rate ? start_rate[j] * s.segment_s : 0.0)
                               : 0.5 * (p1.angle_rad[j] - pm->angle_rad[j]);
    const double m1 = (k + 1 == last) ? (end_rate ? end_rate[j] * s.segment_s : 0.0)
                                      : 0.5 * (p2->angle_rad[j] - p0.angle_rad[j]);
    double v, d;
    hermite(p0.angle_rad[j], p1.angle_rad[j], m0, m1, u, &v, &d);
    out->angle_rad[j] = v;
    out->rate_rad_per_arg[j] = d / s.segment_s;
  }
}

void gait_rate_at_keyframe(const GaitTable& g, std::size_t k, double* rate_rad_s) {
  JointSample js;
  sample_gait(g, static_cast<double>(k) / static_cast<double>(g.keyframe_count), &js);
  for (std::size_t j = 0; j < kJoints; ++j) rate_rad_s[j] = js.rate_rad_per_arg[j] / g.default_period_s;
}

double max_rate_per_cycle(const GaitTable& g) {
  constexpr int kSamplesPerSegment = 8;
  const std::size_t samples = g.keyframe_count * kSamplesPerSegment;
  double worst = 0.0;
  JointSample js;
  for (std::size_t i = 0; i < samples; ++i) {
    sample_gait(g, static_cast<double>(i) / static_cast<double>(samples), &js);
    for (double r : js.rate_rad_per_arg) worst = std::max(worst, std::fabs(r));
  }
  return worst;
}

bool slew_toward(double* current, const double* target, double max_step, std::size_t n) {
  bool arrived = true;
  for (std::size_t j = 0; j < n; ++j) {
    const double d = target[j] - current[j];
    if (d > max_step) {
      current[j] += max_step;
      arrived = false;
    } else if (d < -max_step) {
      current[j] -= max_step;
      arrived = false;
    } else {
      current[j] = target[j];
    }
  }
  return arrived;
}

}  // namespace crawl6::tables
