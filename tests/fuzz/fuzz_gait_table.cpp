// libFuzzer harness: tables::validate on small table sets built from the fuzz bytes; a set it
// accepts samples to finite angles and plays back through the Controller (stand, walk each
// gait, stop) with finite angles that never move faster than the slew limit.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "firmware/controller.h"
#include "tables/gait_table.h"
#include "tables/interpolate.h"
#include "tests/fuzz/fuzz_check.h"

using namespace crawl6;
using tables::kJoints;
using tables::kTransitionPoints;
using tables::Pose;
using tables::PoseSequence;

namespace {

constexpr std::size_t kMaxGaits = 3;
constexpr std::size_t kMaxKeyframes = 12;
constexpr std::size_t kMaxSeqPoses = 5;
constexpr std::size_t kSequences = 1 + kTransitionPoints;  // entry, then the exits
const char* const kHash = "0123456789abcdef";
const char* const kNames[] = {"crawl_forward", "spin", "crawl_forward", "", nullptr};
const char* const kBadHashes[] = {"0123456789ABCDEF", "0123", nullptr, "fedcba9876543210"};

// Mostly small angles on a 0.01 rad grid, sometimes non-finite or any double at all.
double angle(FuzzedDataProvider& in) {
  const std::uint8_t b = in.ConsumeIntegral<std::uint8_t>();
  switch (b) {
    case 0xFF: return std::numeric_limits<double>::quiet_NaN();
    case 0xFE: return std::numeric_limits<double>::infinity();
    case 0xFD: return -std::numeric_limits<double>::infinity();
    case 0xFC: return in.ConsumeFloatingPoint<double>();
    default: return (b - 126) * 0.01;
  }
}

// Mostly 0.05..12.6 (s), sometimes zero, negative, non-finite or any double.
double duration(FuzzedDataProvider& in) {
  const std::uint8_t b = in.ConsumeIntegral<std::uint8_t>();
  switch (b) {
    case 0xFF: return std::numeric_limits<double>::quiet_NaN();
    case 0xFE: return std::numeric_limits<double>::infinity();
    case 0xFD: return 0.0;
    case 0xFC: return -1.0;
    case 0xFB: return in.ConsumeFloatingPoint<double>();
    default: return 0.05 * (b + 1);
  }
}

void read_pose(FuzzedDataProvider& in, Pose* p) {
  for (double& a : p->angle_rad) a = angle(in);
}

struct GaitStore {
  Pose keyframes[kMaxKeyframes];
  Pose seq_poses[kSequences][kMaxSeqPoses];
  PoseSequence seqs[kSequences];
  tables::GaitTable table;
};

struct SetStore {
  GaitStore gaits[kMaxGaits];
  const tables::GaitTable* pointers[kMaxGaits];
  tables::TableSet set;
};

// A sequence from `from` to `to` (each null when unknown): its end poses are those exactly
// when the input asks, so that the join checks pass as often as they fail.
const PoseSequence* read_sequence(FuzzedDataProvider& in, GaitStore& g, std::size_t which, const Pose* from,
                                  const Pose* to) {
  const std::uint8_t shape = in.ConsumeIntegral<std::uint8_t>();
  if (shape % 4 == 0) return nullptr;
  PoseSequence& s = g.seqs[which];
  s.name = "seq";
  s.poses = g.seq_poses[which];
  s.pose_count = in.ConsumeIntegralInRange<std::size_t>(0, kMaxSeqPoses);
  s.segment_s = duration(in);
  for (std::size_t k = 0; k < s.pose_count; ++k) read_pose(in, &g.seq_poses[which][k]);
  if (s.pose_count > 0 && from && (shape & 0x10) == 0) g.seq_poses[which][0] = *from;
  if (s.pose_count > 0 && to && (shape & 0x20) == 0) g.seq_poses[which][s.pose_count - 1] = *to;
  return &s;
}

void read_gait(FuzzedDataProvider& in, GaitStore& g, const Pose& stand) {
  tables::GaitTable& t = g.table;
  t = tables::GaitTable{};
  t.name = kNames[in.ConsumeIntegralInRange<std::size_t>(0, 4)];
  t.description = in.ConsumeBool() ? "fuzz" : nullptr;
  if (in.ConsumeBool()) {
    t.default_period_s = duration(in);
    t.min_period_s = 0.5 * t.default_period_s;
    t.max_period_s = 2 * t.default_period_s;
  } else {
    t.min_period_s = duration(in);
    t.default_period_s = duration(in);
    t.max_period_s = duration(in);
  }
  t.keyframe_count = in.ConsumeIntegralInRange<std::size_t>(0, kMaxKeyframes);
  t.keyframes = in.ConsumeIntegralInRange(0, 15) == 0 ? nullptr : g.keyframes;
  for (std::size_t k = 0; k < t.keyframe_count; ++k) read_pose(in, &g.keyframes[k]);
  const bool spread = in.ConsumeBool();
  for (std::size_t i = 0; i < kTransitionPoints; ++i) {
    t.transition_keyframe[i] = spread ? i * t.keyframe_count / kTransitionPoints
                                      : in.ConsumeIntegralInRange<std::size_t>(0, kMaxKeyframes + 1);
  }
  t.step_m[0] = angle(in);
  t.step_m[1] = angle(in);
  t.rotation_rad = angle(in);
  const std::uint8_t hash = in.ConsumeIntegral<std::uint8_t>();
  t.robot_hash = hash < 4 ? kBadHashes[hash] : kHash;
  t.search_hash = hash == 4 ? "x" : kHash;
  auto keyframe = [&](std::size_t i) -> const Pose* {
    const std::size_t k = t.transition_keyframe[i];
    return t.keyframes && k < t.keyframe_count ? &t.keyframes[k] : nullptr;
  };
  t.entry = read_sequence(in, g, 0, &stand, keyframe(0));
  for (std::size_t i = 0; i < kTransitionPoints; ++i) t.exit[i] = read_sequence(in, g, 1 + i, keyframe(i), &stand);
}

void check_finite(const double* a, const std::string& what) {
  for (std::size_t j = 0; j < kJoints; ++j) FUZZ_CHECK(std::isfinite(a[j]), what + ": joint " + std::to_string(j));
}

void check_sampling(const tables::GaitTable& g) {
  tables::JointSample s;
  for (double phase : {0.0, 0.125, 0.25, 0.5, 0.999999, 1.0, -0.3, 7.75}) {
    tables::sample_gait(g, phase, &s);
    check_finite(s.angle_rad, std::string("sample_gait ") + g.name);
  }
  const PoseSequence* seqs[kSequences] = {g.entry, g.exit[0], g.exit[1], g.exit[2], g.exit[3]};
  for (const PoseSequence* q : seqs) {
    if (!q) continue;
    const double d = tables::sequence_duration_s(*q);
    for (double t : {0.0, 0.37 * d, d, d + 1}) {
      tables::sample_sequence(*q, t, &s);
      check_finite(s.angle_rad, std::string("sample_sequence of ") + g.name);
    }
  }
}

class Playback {
 public:
  explicit Playback(const tables::TableSet& set) : ctl_(set, config()) {}

  bool apply(const firmware::CoreCommand& c) { return ctl_.apply(c, err_, sizeof err_); }
  // Steps up to `ticks` ticks (until standing when `until_standing`), checking every one.
  void run(int ticks, bool until_standing) {
    for (int k = 0; k < ticks; ++k) {
      double before[kJoints];
      for (std::size_t j = 0; j < kJoints; ++j) before[j] = ctl_.angle_rad()[j];
      ctl_.step(kDt);
      check_finite(ctl_.angle_rad(), "controller angle");
      for (std::size_t j = 0; j < kJoints; ++j) {
        const double moved = std::fabs(ctl_.angle_rad()[j] - before[j]);
        FUZZ_CHECK(!(moved > kSlew * kDt * (1 + 1e-9) + 1e-12),
                   "joint " + std::to_string(j) + " moved " + std::to_string(moved) + " rad in one tick");
      }
      if (until_standing && ctl_.state() == firmware::State::standing && ctl_.stage() == firmware::Stage::hold) return;
    }
  }
  const char* error() const { return err_; }

 private:
  static constexpr double kDt = 0.02;
  static constexpr double kSlew = 2.0;
  static firmware::ControllerConfig config() {
    firmware::ControllerConfig c;
    c.max_slew_rad_per_s = kSlew;
    for (std::size_t j = 0; j < kJoints; ++j) {
      c.min_angle_rad[j] = -3.2;
      c.max_angle_rad[j] = 3.2;
    }
    return c;
  }
  firmware::Controller ctl_;
  char err_[firmware::kErrorChars] = {};
};

void check_playback(const tables::TableSet& set) {
  Playback p(set);
  FUZZ_CHECK(p.apply(firmware::CoreCommand::simple(firmware::CommandKind::stand)), p.error());
  p.run(400, true);
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    const tables::GaitTable& g = *set.gaits[i];
    if (!p.apply(firmware::CoreCommand::walk(g.name, 0.0, 1)) && !p.apply(firmware::CoreCommand::walk(g.name, g.max_period_s, 1))) {
      continue;  // too fast for the slew limit at any period: refused, nothing to play
    }
    p.run(300, false);
    (void)p.apply(firmware::CoreCommand::simple(firmware::CommandKind::stop));
    p.run(300, true);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  static SetStore store;  // static: the Pose arrays are too big for a fresh frame per input
  store = SetStore{};
  tables::TableSet& set = store.set;
  const std::uint8_t head = in.ConsumeIntegral<std::uint8_t>();
  set.robot_hash = head == 0 ? "0123" : kHash;
  read_pose(in, &set.stand);
  // The description's joint limits: wide (every decoded angle inside) unless the input asks
  // for its own, so most inputs get past them to the sequences and playback.
  if (head == 3) {
    Pose lo{}, hi{};
    read_pose(in, &lo);
    read_pose(in, &hi);
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      set.limits.min_angle_rad[j] = lo.angle_rad[j];
      set.limits.max_angle_rad[j] = hi.angle_rad[j];
    }
  } else {
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      set.limits.min_angle_rad[j] = -7.0;
      set.limits.max_angle_rad[j] = 7.0;
    }
  }
  set.gait_count = in.ConsumeIntegralInRange<std::size_t>(0, kMaxGaits);
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    read_gait(in, store.gaits[i], set.stand);
    store.pointers[i] = head == 1 && i == 1 ? nullptr : &store.gaits[i].table;
  }
  set.gaits = head == 2 ? nullptr : store.pointers;

  std::string why;
  if (!tables::validate(set, &why)) {
    FUZZ_CHECK(!why.empty(), "validate refused without saying why");
    return 0;
  }
  for (std::size_t i = 0; i < set.gait_count; ++i) check_sampling(*set.gaits[i]);
  check_playback(set);
  return 0;
}
