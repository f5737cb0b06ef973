// Keyframe fitting against the daemon's interpolation (tables/interpolate.h): every candidate
// spacing is played with the same code crawl6d runs and measured against the IK.
#include "tools/tablegen/keyframes.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tables/interpolate.h"
#include "tools/tablegen/gait_spec.h"

namespace crawl6::tools::tablegen {
namespace {

constexpr double kRadToDeg = 180.0 / kPi;

std::vector<tables::Pose> as_table_poses(const std::vector<Pose6>& v) {
  std::vector<tables::Pose> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int j = 0; j < 6; ++j) out[i].angle_rad[j] = v[i][j];
  return out;
}

std::vector<Pose6> every(const std::vector<Pose6>& dense, std::size_t stride) {
  std::vector<Pose6> keys;
  for (std::size_t i = 0; i < dense.size(); i += stride) keys.push_back(dense[i]);
  return keys;
}

// Largest error (deg) of the daemon's periodic interpolation through every stride-th dense pose,
// measured against `verify`: an independent IK trajectory at uniform phases j / verify.size().
double periodic_error_deg(const std::vector<Pose6>& dense, std::size_t stride, const std::vector<Pose6>& verify) {
  const std::vector<tables::Pose> k = as_table_poses(every(dense, stride));
  double worst = 0.0;
  for (std::size_t i = 0; i < verify.size(); ++i) {
    tables::JointSample s;
    tables::sample_periodic(k.data(), k.size(), static_cast<double>(i) / verify.size(), &s);
    for (int j = 0; j < 6; ++j) worst = std::max(worst, std::fabs(s.angle_rad[j] - verify[i][j]));
  }
  return worst * kRadToDeg;
}

double sequence_error_deg(const std::vector<Pose6>& dense, double dense_dt_s, std::size_t stride) {
  const std::vector<tables::Pose> k = as_table_poses(every(dense, stride));
  const tables::PoseSequence seq{"check", k.data(), k.size(), dense_dt_s * stride};
  double worst = 0.0;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    tables::JointSample s;
    tables::sample_sequence(seq, i * dense_dt_s, &s);
    for (int j = 0; j < 6; ++j) worst = std::max(worst, std::fabs(s.angle_rad[j] - dense[i][j]));
  }
  return worst * kRadToDeg;
}

}  // namespace

Pose6 to_pose(const gait::MotorAngles& q) {
  Pose6 p{};
  for (int j = 0; j < 6; ++j) p[j] = q[j];
  return p;
}

double max_abs_diff(const Pose6& a, const Pose6& b) {
  double m = 0.0;
  for (int j = 0; j < 6; ++j) m = std::max(m, std::fabs(a[j] - b[j]));
  return m;
}

KeyframeChoice choose_periodic(const std::vector<Pose6>& dense, const std::vector<Pose6>& verify, double max_err_deg,
                               std::vector<Pose6>* keys) {
  const std::size_t d = dense.size();
  for (std::size_t n = 4; n <= d; n += 4) {
    if (d % n != 0) continue;
    const std::size_t stride = d / n;
    const double err = periodic_error_deg(dense, stride, verify);
    if (err <= max_err_deg) {
      *keys = every(dense, stride);
      return {n, err, verify.size()};
    }
  }
  throw std::runtime_error("no keyframe spacing keeps the interpolation within " + std::to_string(max_err_deg) +
                           " deg of the dense trajectory; raise dense_samples_per_part");
}

KeyframeChoice choose_sequence(const std::vector<Pose6>& dense, double dt_s, double max_err_deg,
                               std::vector<Pose6>* keys, double* segment_s) {
  const std::size_t segments = dense.size() - 1;
  for (std::size_t n = 1; n <= segments; ++n) {
    if (segments % n != 0) continue;
    const std::size_t stride = segments / n;
    const double err = sequence_error_deg(dense, dt_s, stride);
    if (err <= max_err_deg) {
      *keys = every(dense, stride);
      *segment_s = dt_s * stride;
      return {n + 1, err, dense.size()};
    }
  }
  throw std::runtime_error("sequence: no keyframe spacing within the interpolation budget");
}

}  // namespace crawl6::tools::tablegen
