// Daemon state machine: off -> standing -> walking -> stopping -> standing, jog, fault.
// A walk while walking another gait switches through the stand pose (stop at the transition
// point with an exit that stands soonest, exit, enter the new gait at its entry's transition point). A drive (a gait chosen by the
// socket thread from a speed and turn request, see firmware/drive.h) walks like walk but must be
// re-sent within the deadman time, else the robot stops at its next transition point. A switch or stop
// commanded mid-step may instead rewind the cycle to the transition point just passed when its route
// starts sooner from there (stage rewind), or hurry on to one ahead at the same pace (stage hurry). Every stop -- stop, the end of
// `cycles`, a switch, SIGTERM's park -- ends on a transition point that has an exit, so the
// robot never comes to rest in a pose it has no table route out of.
//
// Single-threaded and allocation-free after construction: the real-time core calls apply()
// and step() from the tick; the thread-safe mailbox lives in rt_core.h.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "firmware/config_schema.h"
#include "tables/gait_table.h"
#include "tables/interpolate.h"

namespace crawl6::firmware {

enum class State : std::uint8_t { off, standing, walking, stopping, jog, fault };
// What the state is doing right now: ramp = slewing to a start pose, entry/exit = playing a
// sequence, cycle = playing the periodic table, hold = holding a pose.
// transfer = playing a direct switch sequence from one gait's transition point to another's.
// rewind = playing the cycle backwards to the transition point just passed, for a switch or stop
// that starts sooner from there (every pose between two transition points is statically stable).
// hurry = playing the cycle forwards at the rewind's pace to a transition point ahead, for a
// switch or stop that starts sooner that way than walking on at the gait's period.
enum class Stage : std::uint8_t { none, ramp, entry, cycle, exit, hold, transfer, rewind, hurry };
const char* to_string(State s);
const char* to_string(Stage s);

enum class CommandKind : std::uint8_t { off, reset, stand, walk, stop, jog, set_period, relax, hold, drive };
const char* to_string(CommandKind k);

constexpr std::size_t kGaitNameChars = 32;
constexpr std::size_t kErrorChars = 160;

// One request to the real-time core (the socket's parsed line is control::Command, which
// CoreCommandHandler turns into this). Plain data so it can travel through a lock-free mailbox.
struct CoreCommand {
  CommandKind kind = CommandKind::stand;
  char gait[kGaitNameChars] = {};  // walk: gait name
  double period_s = 0.0;           // walk: 0 = the gait's default; set_period: new period
  std::int64_t cycles = 0;         // walk: 0 = until stop
  int servo = 0;                   // jog, relax, hold: 1..6
  double angle_rad = 0.0;          // jog: absolute joint angle, or the step when relative
  bool relative = false;           // jog: angle_rad is added to the servo's present jog target
  double drive_v = 0.0;            // drive: requested speed and turn, fractions of the maximum
  double drive_w = 0.0;            //   (shown in status; the gait was chosen from them)

  static CoreCommand simple(CommandKind k);
  static CoreCommand walk(const char* gait, double period_s = 0.0, std::int64_t cycles = 0);
  static CoreCommand jog(int servo, double angle_rad);
  // Relative jog, resolved by the controller against its target (not the slewing command), so
  // quick repeats add up: eight jog_by(s, 10 deg) reach +80 deg wherever the ramp is.
  static CoreCommand jog_by(int servo, double step_rad);
  static CoreCommand set_period(double period_s);
  // relax: that servo's channel full off (limp), the others keep holding; standing or jog.
  // hold: a relaxed servo takes its last commanded angle again. The daemon cannot know where
  // a limp servo was moved to, so that first pulse is a step at the servo's own speed.
  static CoreCommand relax(int servo);
  static CoreCommand hold(int servo);
  // drive: walk `gait` ("" = stop) until the deadman runs out; re-sending it renews the
  // deadman, a different gait switches at the next transition point.
  static CoreCommand drive(const char* gait, double v_frac, double w_frac, double period_s = 0.0);
};

struct ControllerConfig {
  double max_slew_rad_per_s = 2.0;   // no joint command ever moves more than this x dt per tick
  double jog_speed_rad_per_s = 0.5;  // jog moves slew at min(this, max_slew)
  double min_angle_rad[tables::kJoints] = {-0.5236, -0.5236, -0.5236, -0.5236, -0.5236, -0.5236};
  double max_angle_rad[tables::kJoints] = {0.5236, 0.5236, 0.5236, 0.5236, 0.5236, 0.5236};
  // Where the servos are assumed to be before the first command (their real position is
  // unknown with PWM servos); later ramps start from the last commanded pose.
  bool has_initial_pose = false;     // false: assume the stand pose
  tables::Pose initial_pose{};
  // A drive not renewed within this stops at the next transition point (drive.deadman_s).
  double drive_deadman_s = schema::kDriveDeadmanS.def;
  // A switch or stop commanded mid-step may rewind to the transition point just passed when its
  // route starts sooner from there; false = always the transition points ahead (tests, matrix).
  bool rewind = true;
  // ... and may hurry to a transition point ahead at the rewind's pace when that is sooner than
  // walking on at the gait's period; false = walk on (tests, matrix).
  bool hurry = true;
};

class Controller {
 public:
  // tables must outlive the controller and pass tables::validate.
  Controller(const tables::TableSet& tables, const ControllerConfig& config);

  // Checks that need only tables and config (gait known, period range, slew feasibility,
  // servo index). Thread-safe: reads immutable data only (joint limits change with a live
  // calibration, so apply() checks those). On failure writes a clear message into err and
  // returns false.
  bool check(const CoreCommand& c, char* err, std::size_t err_size) const;
  // check() plus "allowed in this state", then applies. A rejected command changes nothing.
  bool apply(const CoreCommand& c, char* err, std::size_t err_size);

  // A new calibration took effect: cmd_rad is the present command re-expressed in it (same
  // pulses), hold_rad the same for the jog targets, min/max its joint limits. Standing ramps
  // from there to the stand pose and jog holds, both under the slew limit; nothing jumps.
  void rebase(const double* cmd_rad, const double* hold_rad, const double* min_rad, const double* max_rad);
  const double* target_rad() const { return target_; }

  // Enter the latched fault state (outputs off). Only off/reset leave it.
  void fault();
  // SIGTERM: head for the next transition point that has an exit (finishing an entry/exit
  // sequence first) and hold there; parked() tells when the robot is in a pose that may be
  // powered off. When that point is more than budget_s away at the present period, the
  // nearest transition point instead: all four feet down without a route out beats being
  // powered off mid-step when the budget runs out. It hurries there where that is sooner.
  void begin_park(double budget_s = 1e300);
  bool parked() const;

  // Advances by dt_s and computes the commanded angles (slew-limited).
  void step(double dt_s);

  bool outputs_enabled() const { return state_ != State::off && state_ != State::fault; }
  // Servos whose channel is full off while the others are driven (relax); index servo-1.
  const bool* relaxed() const { return relaxed_; }
  const double* angle_rad() const { return cmd_; }
  const double* rate_rad_s() const { return rate_; }
  State state() const { return state_; }
  Stage stage() const { return stage_; }
  int gait_index() const { return gait_; }
  // Gait a walk-while-walking switches to once standing, or "" when none is queued.
  // (or, for a direct switch, once at the switch's transition point).
  const char* pending_gait_name() const {
    return switch_.valid ? tables_.gaits[switch_.gait]->name : pending_.valid ? tables_.gaits[pending_.gait]->name : "";
  }
  const char* gait_name() const;
  double phase() const;  // 0..1 within the cycle (0 outside walking)
  std::int64_t cycle() const;
  std::int64_t cycles_requested() const { return cycles_; }
  double period_s() const { return period_s_; }  // effective; eases toward the requested one
  double period_target_s() const { return period_target_s_; }
  // Drive mode: on from a drive with a gait until drive 0 0, another command or the deadman.
  bool drive_active() const { return drive_.active; }
  double drive_v() const { return drive_.active ? drive_.v : 0.0; }  // the request in force
  double drive_w() const { return drive_.active ? drive_.w : 0.0; }
  double drive_deadman_remaining_s() const { return drive_.active ? drive_.remaining_s : 0.0; }
  // Gait the drive asked for ("" when not driving): walking now or queued behind a switch.
  const char* drive_gait_name() const { return drive_.active ? tables_.gaits[drive_.gait]->name : ""; }
  std::int64_t deadman_stops() const { return drive_.deadman_stops; }
  // Fixed at construction, so any thread may read it.
  double drive_deadman_s() const { return config_.drive_deadman_s; }

 private:
  const tables::GaitTable& gait_table() const { return *tables_.gaits[gait_]; }
  // apply() by command; each checks its state first and changes nothing when it refuses.
  bool apply_off(const CoreCommand& c, char* err, std::size_t n);
  bool apply_stand(char* err, std::size_t n);
  bool apply_walk(const CoreCommand& c, char* err, std::size_t n);
  bool apply_stop(char* err, std::size_t n);
  bool apply_jog(const CoreCommand& c, char* err, std::size_t n);
  bool apply_relax(const CoreCommand& c, char* err, std::size_t n);
  bool apply_hold(const CoreCommand& c, char* err, std::size_t n);
  bool apply_set_period(const CoreCommand& c, char* err, std::size_t n);
  bool apply_drive(const CoreCommand& c, char* err, std::size_t n);
  // Gait known, period in its range and within the slew limit (walk and drive).
  bool check_gait(const char* what, const char* gait, double period_s, char* err, std::size_t n) const;
  // Walking or stopping: go on with `gait` from one of the next four transition points, the
  // one where the new gait's first step comes soonest: a direct switch of the tables there
  // (tables::GaitSwitch) or the way through the stand pose (that point's exit, then the entry).
  void switch_gait(int gait, double period_s, std::int64_t cycles);
  // Seconds from transition point k until `gait` (at period_s) walks its cycle: directly (sw) or
  // through the stand pose (sw == nullptr; needs an exit at k).
  double route_s(std::size_t k, const tables::GaitSwitch* sw, int gait, double period_s) const;
  // Seconds until `gait` walks when leaving transition point k lead_s from now: the sooner of the
  // direct switch (*sw = it) and the way through the stand pose (*sw = nullptr); 1e300 if neither.
  double soonest_route_s(double lead_s, std::size_t k, int gait, double period_s,
                         const tables::GaitSwitch** sw) const;
  // The transition point just passed (the nearest at or behind progress_, >= 0: the start point
  // at the earliest): false when the present progress is on one (nothing to rewind) or rewinding
  // is off.
  bool previous_transition_point(double* progress, std::size_t* which) const;
  // Seconds a rewind over `cycles` of the table takes (its pace: controller.cpp).
  double rewind_duration_s(double cycles) const;
  // Seconds to transition point progress p >= progress_ ahead: walking on at the gait's period,
  // or hurrying there (*hurry true) when config_.hurry and that is sooner by kMinRewindGainS.
  double ahead_s(double p, bool* hurry) const;
  // Play the cycle from progress_ to transition point `which` at progress p in rewind_duration_s
  // of the distance, ending at rest: way Stage::rewind backwards from rest, Stage::hurry forwards
  // from the cycle's present rate.
  void start_seek(Stage way, double p, std::size_t which);
  // At the rewind's (or hurry's) transition point with over_s of this tick left over: the switch
  // or stop it was for, from rest; or walking on forward when that was called off.
  void finish_seek(double over_s);
  // Stage rewind or hurry: on the way to seek_.tp.
  bool seeking() const { return stage_ == Stage::rewind || stage_ == Stage::hurry; }
  // At the direct switch's transition point with over_s of this tick left over.
  void start_transfer(double over_s);
  // The transfer sequence ended over_s ago: walk the new gait from its transition point.
  void finish_transfer(double over_s);
  // A jog's absolute target (relative ones against the jog target), inside the joint limits.
  bool resolve_jog(const CoreCommand& c, double* angle_rad, char* err, std::size_t n) const;
  // Joint speed gait `gait` needs at `period_s` (its cycle and its sequences, scaled).
  double slew_needed_rad_per_s(int gait, double period_s) const;
  // Entry/exit time scale: their own quasi-static speed, slowed with a longer period but never
  // sped up with a shorter one (the cycle's pace says nothing about a sequence's limits).
  static double seq_scale_at(const tables::GaitTable& g, double period_s) {
    return std::max(1.0, period_s / g.default_period_s);
  }
  double seq_scale() const { return seq_scale_at(gait_table(), period_s_); }
  // Progress (cycles since the start transition point start_tp_) of transition point k in cycle c.
  double transition_progress(std::int64_t c, std::size_t k) const;
  // The next four transition points at or after progress_, in walking order: progress and index.
  void next_transition_points(double* progress, std::size_t* which) const;
  // need_exit: of the next four transition-point progresses >= progress_ with an exit, the one
  // reaching the stand pose soonest (soonest_standing) or the first; else the first of any.
  double next_stop_progress(std::size_t* which, bool need_exit = true, bool soonest_standing = true) const;
  void go_standing_ramp();
  void clear_relaxed();
  void start_walk(int gait, double period_s, std::int64_t cycles);
  void begin_stop();
  void start_exit(std::size_t transition);
  // Arrived at stop_progress_ with over_s seconds of this tick left over; from_rest: the
  // sequence that follows starts at rest (after a rewind) instead of at the cycle's velocity.
  void arrive_at_stop(double over_s, bool from_rest = false);
  void sample_seq_target();
  void advance_cycle(double dt_s);
  void sample_cycle_target();  // target_ = the cycle table at progress_
  void ease_period(double dt_s);
  void compute_target(double dt_s);

  struct JoinRate {
    double rate_rad_s[tables::kJoints];  // gait rate at a transition keyframe, time scale 1
  };
  const double* join_rate(int gait, std::size_t transition) const {
    return join_rate_[static_cast<std::size_t>(gait) * tables::kTransitionPoints + transition].rate_rad_s;
  }

  const tables::TableSet& tables_;
  ControllerConfig config_;
  std::vector<JoinRate> join_rate_;  // per gait x transition point
  std::vector<double> max_rate_cycle_;  // per gait, rad per cycle
  std::vector<double> max_rate_seq_;    // per gait, rad/s at scale 1 (entry and exits)

  State state_ = State::off;
  Stage stage_ = Stage::none;
  int gait_ = -1;
  std::size_t start_tp_ = 0;  // transition point walking started at (the entry's end)
  double period_s_ = 0.0;
  double period_target_s_ = 0.0;
  std::int64_t cycles_ = 0;
  double progress_ = 0.0;        // cycles since the start transition point
  double stop_progress_ = -1.0;  // < 0: none
  std::size_t stop_transition_ = 0;
  bool stop_after_entry_ = false;
  bool parking_ = false;
  struct PendingWalk {
    bool valid = false;
    int gait = -1;
    double period_s = 0.0;
    std::int64_t cycles = 0;
  } pending_;  // walk requested while walking another gait: starts once standing
  struct DirectSwitch {
    bool valid = false;
    const tables::GaitSwitch* sw = nullptr;
    int gait = -1;
    double period_s = 0.0;
    std::int64_t cycles = 0;
  } switch_;  // planned at stop_transition_ (stop_progress_), or playing (Stage::transfer)
  bool parked_ = false;
  struct Drive {
    bool active = false;
    int gait = -1;
    double v = 0.0;
    double w = 0.0;
    double remaining_s = 0.0;
    std::int64_t deadman_stops = 0;
  } drive_;
  const tables::PoseSequence* seq_ = nullptr;
  double seq_t_s_ = 0.0;  // table seconds into seq_
  bool seq_from_rest_ = false;  // seq_ (an exit or transfer) starts at rest, after a rewind
  struct Seek {
    double from_p = 0.0, to_p = 0.0;  // progress at the start and at the transition point
    std::size_t tp = 0;               // that transition point
    double t_s = 0.0, duration_s = 0.0;
    double start_rate = 0.0;          // cycles per second at the start (hurry; a rewind starts at rest)
  } seek_;  // Stage::rewind and Stage::hurry

  double target_[tables::kJoints] = {};
  double cmd_[tables::kJoints] = {};
  double rate_[tables::kJoints] = {};
  bool relaxed_[tables::kJoints] = {};
};

}  // namespace crawl6::firmware
