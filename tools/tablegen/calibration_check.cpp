// A generated set viewed as tables::TableSet, checked by firmware::check_calibration_limits.
#include "tools/tablegen/calibration_check.h"

#include <memory>
#include <stdexcept>
#include <vector>

#include "firmware/calibration_limits.h"
#include "firmware/calibration_store.h"
#include "firmware/config.h"
#include "firmware/output_stage.h"
#include "tables/gait_table.h"

namespace crawl6::tools::tablegen {

namespace {

tables::Pose pose_of(const Pose6& p) {
  tables::Pose out{};
  for (std::size_t j = 0; j < tables::kJoints; ++j) out.angle_rad[j] = p[j];
  return out;
}

// Owns the poses the views point into (each pose list's own buffer, which stays put when the outer
// vector grows).
struct TableView {
  std::vector<std::vector<tables::Pose>> poses;  // keyframes, entry, exits per gait
  std::vector<std::unique_ptr<tables::PoseSequence>> sequences;
  std::vector<tables::GaitTable> gaits;
  std::vector<const tables::GaitTable*> gait_ptrs;
  tables::TableSet set{};

  const tables::Pose* keep(const std::vector<Pose6>& src) {
    poses.emplace_back();
    for (const Pose6& p : src) poses.back().push_back(pose_of(p));
    return poses.back().data();
  }
  const tables::PoseSequence* sequence(const GeneratedSequence& s) {
    if (s.poses.empty()) return nullptr;
    auto seq = std::make_unique<tables::PoseSequence>();
    seq->name = s.name.c_str();
    seq->poses = keep(s.poses);
    seq->pose_count = s.poses.size();
    seq->segment_s = s.segment_s;
    sequences.push_back(std::move(seq));
    return sequences.back().get();
  }

  explicit TableView(const GeneratedSet& g) {
    gaits.reserve(g.gaits.size());
    for (const GeneratedGait& gg : g.gaits) {
      tables::GaitTable t{};
      t.name = gg.spec.name.c_str();
      t.description = gg.spec.description.c_str();
      t.keyframes = keep(gg.keyframes);
      t.keyframe_count = gg.keyframes.size();
      for (std::size_t k = 0; k < tables::kTransitionPoints; ++k) t.transition_keyframe[k] = gg.transition_keyframe[k];
      t.entry = sequence(gg.entry);
      for (std::size_t k = 0; k < tables::kTransitionPoints; ++k) t.exit[k] = sequence(gg.exit[k]);
      t.robot_hash = g.robot_hash.c_str();
      t.search_hash = g.search_hash.c_str();
      gaits.push_back(t);
    }
    for (const tables::GaitTable& t : gaits) gait_ptrs.push_back(&t);
    set.robot_hash = g.robot_hash.c_str();
    set.stand = pose_of(g.stand);
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      set.limits.min_angle_rad[j] = g.min_angle_rad[j];
      set.limits.max_angle_rad[j] = g.max_angle_rad[j];
    }
    set.gaits = gait_ptrs.data();
    set.gait_count = gait_ptrs.size();
  }
};

double default_period_us() {
  const firmware::DaemonConfig c;
  std::string why;
  const double p = firmware::driver_period_us(c.pwm.oscillator_hz, c.pwm.freq_hz, &why);
  if (p <= 0) throw std::runtime_error("default pwm settings: " + why);
  return p;
}

}  // namespace

CalibrationCheck shipped_calibration_check() {
  CalibrationCheck c;
  const firmware::CalibrationSet cal = firmware::default_calibration();
  for (std::size_t i = 0; i < c.servos.size(); ++i) c.servos[i] = cal.servos[i];
  c.period_us = default_period_us();
  c.source = "the shipped default calibration";
  return c;
}

CalibrationCheck calibration_check_from_file(const std::string& path) {
  CalibrationCheck c;
  const firmware::CalibrationSet cal = firmware::load_calibration(path);
  std::string why;
  if (!firmware::validate_calibrations(cal.servos.data(), &why)) throw std::runtime_error(path + ": " + why);
  for (std::size_t i = 0; i < c.servos.size(); ++i) c.servos[i] = cal.servos[i];
  c.period_us = default_period_us();
  c.source = path;
  return c;
}

bool fits_calibration(const GeneratedSet& set, const CalibrationCheck& check, std::string* why) {
  const TableView view(set);
  return firmware::check_calibration_limits(view.set, check.servos.data(), check.period_us, why);
}

}  // namespace crawl6::tools::tablegen
