// `generate`: rebuilds every gait of a selection from the robot description alone (dense IK cycle,
// keyframes, entry/exit sequences), so that the committed tables regenerate bit for bit.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "tools/tablegen/gait_spec.h"
#include "tools/tablegen/keyframes.h"

namespace crawl6::tools::tablegen {

struct GeneratedGait {
  GaitSpec spec;
  std::vector<Pose6> keyframes;
  KeyframeChoice keys;
  std::array<std::size_t, 4> transition_keyframe{};
  double closure_error_rad = 0.0;
  double avg_margin_m = 0.0, min_margin_m = 0.0;
  // Body displacement per cycle (the table's step_m): crawling = spec.step_m (W); spinning = how
  // far the base moves when the stance turns by beta (one cycle) about the spin centre, in the base
  // frame at TP0 (zero when the centre is under the base).
  search::Vec2 cycle_step_m{};
  GeneratedSequence entry;  // home stance -> transition point entry_transition
  std::size_t entry_transition = 0;
  std::array<GeneratedSequence, 4> exit;
  // exit[k] is the entry played backwards pose for pose (exactly, same segment_s): the tables store
  // the entry's poses once and mark the exit reversed.
  std::array<bool, 4> exit_reverses_entry{};
};

struct GeneratedSwitch {
  std::size_t from_gait = 0, from_tp = 0, to_gait = 0, to_tp = 0;  // indices into GeneratedSet::gaits
  GeneratedSequence sequence;  // no poses: the stances coincide
};

struct GeneratedSet {
  std::string robot_hash, search_hash, robot_source, selection_source;
  Pose6 stand{};
  Pose6 min_angle_rad{}, max_angle_rad{};  // the description's joint limits
  std::vector<GeneratedGait> gaits;
  std::vector<GeneratedSwitch> switches;
};

// Builds every gait of the selection. Throws std::runtime_error naming the gait and what failed
// (path no longer feasible, no stable entry order, keyframe budget exceeded, ...).
GeneratedSet generate(const gait::Kinematics& kin, const Selection& sel, const GenerateOptions& opt,
                      const std::string& robot_source, const std::string& selection_source,
                      const std::string& selection_text);

// True when b is a played backwards pose for pose, exactly, at the same spacing.
bool is_reverse_of(const GeneratedSequence& a, const GeneratedSequence& b);

}  // namespace crawl6::tools::tablegen
