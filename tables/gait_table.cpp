// Start-up validation of compiled-in gait tables (allocation allowed: runs before the loop).
#include "tables/gait_table.h"

#include <cmath>
#include <cstring>
#include <sstream>

namespace crawl6::tables {
namespace {

constexpr double kJoinTolRad = 1e-9;

bool is_hash(const char* s) {
  if (s == nullptr || std::strlen(s) != kHashChars) return false;
  for (std::size_t i = 0; i < kHashChars; ++i) {
    const char c = s[i];
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

// Finite and within one turn either way: larger finite angles overflow the interpolation.
constexpr double kMaxAbsAngleRad = 2 * 3.14159265358979323846;
constexpr const char* kBadAngle = " has a non-finite angle or one beyond +-2 pi rad";

bool finite_pose(const Pose& p) {
  for (double a : p.angle_rad) {
    if (!std::isfinite(a) || std::fabs(a) > kMaxAbsAngleRad) return false;
  }
  return true;
}

bool same_pose(const Pose& a, const Pose& b) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (std::fabs(a.angle_rad[j] - b.angle_rad[j]) > kJoinTolRad) return false;
  }
  return true;
}

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

// First joint of p outside the limits, or -1.
int joint_outside(const JointLimits& l, const Pose& p) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!(p.angle_rad[j] >= l.min_angle_rad[j] && p.angle_rad[j] <= l.max_angle_rad[j])) return static_cast<int>(j);
  }
  return -1;
}

bool check_inside(const JointLimits& l, const Pose& p, const std::string& what, std::string* why) {
  const int j = joint_outside(l, p);
  if (j < 0) return true;
  std::ostringstream os;
  os.precision(9);
  os << what << ": servo " << j + 1 << " angle " << p.angle_rad[j] << " rad is outside the robot's joint limits ["
     << l.min_angle_rad[j] << ", " << l.max_angle_rad[j] << "] rad";
  return fail(why, os.str());
}

// Checks one entry/exit sequence and that it runs from `from` to `to`.
bool check_sequence(const std::string& where, const PoseSequence* seq, const Pose& from,
                    const Pose& to, const JointLimits& limits, std::string* why) {
  if (seq == nullptr) return fail(why, where + ": sequence is missing");
  if (seq->pose_count < 2 || seq->poses == nullptr) {
    return fail(why, where + ": pose_count (" + std::to_string(seq->pose_count) + ") must be >= 2");
  }
  if (!(seq->segment_s > 0) || !std::isfinite(seq->segment_s)) {
    std::ostringstream os;
    os << where << ": segment_s (" << seq->segment_s << ") must be > 0";
    return fail(why, os.str());
  }
  // Players compute t = duration * fraction: an infinite duration makes that NaN.
  if (!std::isfinite(seq->segment_s * static_cast<double>(seq->pose_count - 1))) {
    return fail(why, where + ": duration (segment_s x " + std::to_string(seq->pose_count - 1) + ") overflows");
  }
  for (std::size_t i = 0; i < seq->pose_count; ++i) {
    if (!finite_pose(seq->poses[i])) {
      return fail(why, where + ": pose " + std::to_string(i) + kBadAngle);
    }
    if (!check_inside(limits, seq->poses[i], where + ": pose " + std::to_string(i), why)) return false;
  }
  const std::string order = seq->reversed ? " (reversed: stored pose " + std::to_string(seq->pose_count - 1) + ")" : "";
  if (!same_pose(sequence_pose(*seq, 0), from)) {
    return fail(why, where + ": first pose" + order + " does not match the pose it starts from");
  }
  const std::string last = seq->reversed ? " (reversed: stored pose 0)" : "";
  if (!same_pose(sequence_pose(*seq, seq->pose_count - 1), to)) {
    return fail(why, where + ": last pose" + last + " does not match the pose it ends at");
  }
  return true;
}

bool check_gait(const TableSet& set, const GaitTable& g, std::string* why) {
  const std::string where = std::string("gait '") + (g.name ? g.name : "?") + "'";
  std::ostringstream os;
  if (g.name == nullptr || g.name[0] == '\0') return fail(why, "gait with empty name");
  if (g.description == nullptr) return fail(why, where + ": description is missing");
  if (!(g.min_period_s > 0) || !std::isfinite(g.max_period_s)) {
    os << where << ": min_period_s (" << g.min_period_s << ") must be > 0 and max_period_s finite";
    return fail(why, os.str());
  }
  if (!(g.min_period_s <= g.default_period_s)) {
    os << where << ": min_period_s (" << g.min_period_s << ") must be <= default_period_s ("
       << g.default_period_s << ")";
    return fail(why, os.str());
  }
  if (!(g.default_period_s <= g.max_period_s)) {
    os << where << ": default_period_s (" << g.default_period_s << ") must be <= max_period_s ("
       << g.max_period_s << ")";
    return fail(why, os.str());
  }
  if (g.keyframes == nullptr || g.keyframe_count < 4) {
    return fail(why, where + ": keyframe_count (" + std::to_string(g.keyframe_count) + ") must be >= 4");
  }
  for (std::size_t k = 0; k < g.keyframe_count; ++k) {
    if (!finite_pose(g.keyframes[k])) {
      return fail(why, where + ": keyframe " + std::to_string(k) + kBadAngle);
    }
    if (!check_inside(set.limits, g.keyframes[k], where + ": keyframe " + std::to_string(k), why)) return false;
  }
  for (std::size_t t = 0; t < kTransitionPoints; ++t) {
    const std::size_t k = g.transition_keyframe[t];
    if (k >= g.keyframe_count || (t > 0 && k <= g.transition_keyframe[t - 1])) {
      return fail(why, where + ": transition_keyframe[" + std::to_string(t) + "] (" + std::to_string(k) +
                           ") must be ascending and < keyframe_count (" + std::to_string(g.keyframe_count) + ")");
    }
  }
  if (!std::isfinite(g.step_m[0]) || !std::isfinite(g.step_m[1]) || !std::isfinite(g.rotation_rad)) {
    return fail(why, where + ": step_m / rotation_rad must be finite");
  }
  if (!is_hash(g.robot_hash)) return fail(why, where + ": robot_hash must be 16 lowercase hex digits");
  if (!is_hash(g.search_hash)) return fail(why, where + ": search_hash must be 16 lowercase hex digits");
  if (std::strcmp(g.robot_hash, set.robot_hash) != 0) {
    return fail(why, where + ": robot_hash " + g.robot_hash + " differs from the table set's " + set.robot_hash);
  }
  if (g.entry_transition >= kTransitionPoints) {
    return fail(why, where + ": entry_transition (" + std::to_string(g.entry_transition) + ") must be < 4");
  }
  const Pose& first = g.keyframes[g.transition_keyframe[g.entry_transition]];
  if (!check_sequence(where + " entry", g.entry, set.stand, first, set.limits, why)) return false;
  bool any_exit = false;
  for (std::size_t t = 0; t < kTransitionPoints; ++t) {
    if (g.exit[t] == nullptr) continue;
    any_exit = true;
    const Pose& from = g.keyframes[g.transition_keyframe[t]];
    if (!check_sequence(where + " exit[" + std::to_string(t) + "]", g.exit[t], from, set.stand, set.limits, why)) {
      return false;
    }
  }
  if (!any_exit) return fail(why, where + ": needs an exit sequence from at least one transition point");
  return true;
}

bool check_switch(const TableSet& set, std::size_t i, std::string* why) {
  const GaitSwitch& s = set.switches[i];
  std::string where = "switch " + std::to_string(i);
  if (s.from_gait >= set.gait_count || s.to_gait >= set.gait_count || s.from_gait == s.to_gait) {
    return fail(why, where + ": gaits " + std::to_string(s.from_gait) + " -> " + std::to_string(s.to_gait) +
                         " must be two different gaits of the " + std::to_string(set.gait_count));
  }
  const GaitTable& a = *set.gaits[s.from_gait];
  const GaitTable& b = *set.gaits[s.to_gait];
  where += std::string(" (") + a.name + " TP" + std::to_string(s.from_tp) + " -> " + b.name + " TP" +
           std::to_string(s.to_tp) + ")";
  if (s.from_tp >= kTransitionPoints || s.to_tp >= kTransitionPoints) {
    return fail(why, where + ": transition points must be < 4");
  }
  for (std::size_t j = 0; j < i; ++j) {
    const GaitSwitch& o = set.switches[j];
    if (o.from_gait == s.from_gait && o.from_tp == s.from_tp && o.to_gait == s.to_gait) {
      return fail(why, where + ": duplicates switch " + std::to_string(j));
    }
  }
  const Pose& from = a.keyframes[a.transition_keyframe[s.from_tp]];
  const Pose& to = b.keyframes[b.transition_keyframe[s.to_tp]];
  if (s.sequence == nullptr) {
    if (!same_pose(from, to)) return fail(why, where + ": has no sequence but the two transition poses differ");
    return true;
  }
  return check_sequence(where, s.sequence, from, to, set.limits, why);
}

}  // namespace

bool validate(const TableSet& set, std::string* why) {
  if (!is_hash(set.robot_hash)) return fail(why, "table set: robot_hash must be 16 lowercase hex digits");
  if (!finite_pose(set.stand)) return fail(why, std::string("table set: stand pose") + kBadAngle);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const double lo = set.limits.min_angle_rad[j], hi = set.limits.max_angle_rad[j];
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
      std::ostringstream os;
      os << "table set: servo " << j + 1 << " joint limits [" << lo << ", " << hi << "] rad must be finite and ordered";
      return fail(why, os.str());
    }
  }
  if (!check_inside(set.limits, set.stand, "table set: stand pose", why)) return false;
  if (set.gait_count > 0 && set.gaits == nullptr) return fail(why, "table set: gaits is null");
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    if (set.gaits[i] == nullptr) return fail(why, "table set: gait " + std::to_string(i) + " is null");
    if (!check_gait(set, *set.gaits[i], why)) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (std::strcmp(set.gaits[i]->name, set.gaits[j]->name) == 0) {
        return fail(why, std::string("table set: gait name '") + set.gaits[i]->name + "' appears twice");
      }
    }
  }
  if (set.switch_count > 0 && set.switches == nullptr) return fail(why, "table set: switches is null");
  for (std::size_t i = 0; i < set.switch_count; ++i) {
    if (!check_switch(set, i, why)) return false;
  }
  return true;
}

const GaitSwitch* find_switch(const TableSet& set, std::size_t from, std::size_t tp, std::size_t to) {
  for (std::size_t i = 0; i < set.switch_count; ++i) {
    const GaitSwitch& s = set.switches[i];
    if (s.from_gait == from && s.from_tp == tp && s.to_gait == to) return &s;
  }
  return nullptr;
}

int find_gait(const TableSet& set, const char* name) {
  if (name == nullptr) return -1;
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    if (std::strcmp(set.gaits[i]->name, name) == 0) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace crawl6::tables
