// Daemon state machine: gait playback, transition-point stops, jog, latched fault.
#include "firmware/controller.h"

#include <algorithm>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "units/units.h"

namespace crawl6::firmware {
namespace {

using crawl6::units::kDegPerRad;


using tables::kJoints;
using tables::kTransitionPoints;
// Table playback (tables/interpolate.h).
using tables::JointSample;
using tables::slew_toward;
using tables::wrap_phase;

constexpr double kProgressEps = 1e-12;
// Time constant of a runtime period change: the phase rate eases to the new value instead of
// stepping, so every joint's velocity changes smoothly too.
constexpr double kPeriodChangeTauS = 0.5;
// A rewind follows smoothstep 3u^2 - 2u^3 in time (at rest at both ends): its peak rate is 1.5x
// its mean, so it lasts 1.5x the distance at the pace chosen for the peak.
constexpr double kSmoothstepPeak = 1.5;
// A rewind reverses the motion, so it must buy a real head start: at least this much sooner than
// going on (a gain under a tick or two is eaten by the 20 ms tick rounding of both ways).
constexpr double kMinRewindGainS = 0.1;

bool reject(char* err, std::size_t n, const char* fmt, ...) __attribute__((format(printf, 3, 4)));
bool reject(char* err, std::size_t n, const char* fmt, ...) {
  if (err && n > 0) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(err, n, fmt, ap);
    va_end(ap);
  }
  return false;
}

double max_rate_of_sequence(const tables::PoseSequence* s, const double* start_rate, const double* end_rate) {
  if (s == nullptr) return 0.0;
  constexpr int kSamplesPerSegment = 8;
  const std::size_t samples = (s->pose_count - 1) * kSamplesPerSegment;
  const double dur = sequence_duration_s(*s);
  double worst = 0.0;
  JointSample js;
  for (std::size_t i = 0; i <= samples; ++i) {
    sample_sequence(*s, dur * static_cast<double>(i) / static_cast<double>(samples), &js, start_rate, end_rate);
    for (double r : js.rate_rad_per_arg) worst = std::max(worst, std::fabs(r));
  }
  return worst;
}

}  // namespace

const char* to_string(State s) {
  switch (s) {
    case State::off: return "off";
    case State::standing: return "standing";
    case State::walking: return "walking";
    case State::stopping: return "stopping";
    case State::jog: return "jog";
    case State::fault: return "fault";
  }
  return "?";
}

const char* to_string(Stage s) {
  switch (s) {
    case Stage::none: return "none";
    case Stage::ramp: return "ramp";
    case Stage::entry: return "entry";
    case Stage::cycle: return "cycle";
    case Stage::exit: return "exit";
    case Stage::hold: return "hold";
    case Stage::transfer: return "switch";
    case Stage::rewind: return "rewind";
    case Stage::hurry: return "hurry";
  }
  return "?";
}

const char* to_string(CommandKind k) {
  switch (k) {
    case CommandKind::off: return "off";
    case CommandKind::reset: return "reset";
    case CommandKind::stand: return "stand";
    case CommandKind::walk: return "walk";
    case CommandKind::stop: return "stop";
    case CommandKind::jog: return "jog";
    case CommandKind::set_period: return "set_period";
    case CommandKind::relax: return "relax";
    case CommandKind::hold: return "hold";
    case CommandKind::drive: return "drive";
  }
  return "?";
}

CoreCommand CoreCommand::simple(CommandKind k) {
  CoreCommand c;
  c.kind = k;
  return c;
}

CoreCommand CoreCommand::walk(const char* gait, double period_s, std::int64_t cycles) {
  CoreCommand c;
  c.kind = CommandKind::walk;
  std::snprintf(c.gait, sizeof c.gait, "%s", gait ? gait : "");
  c.period_s = period_s;
  c.cycles = cycles;
  return c;
}

CoreCommand CoreCommand::drive(const char* gait, double v_frac, double w_frac, double period_s) {
  CoreCommand c = walk(gait, period_s, 0);
  c.kind = CommandKind::drive;
  c.drive_v = v_frac;
  c.drive_w = w_frac;
  return c;
}

CoreCommand CoreCommand::jog(int servo, double angle_rad) {
  CoreCommand c;
  c.kind = CommandKind::jog;
  c.servo = servo;
  c.angle_rad = angle_rad;
  return c;
}

CoreCommand CoreCommand::jog_by(int servo, double step_rad) {
  CoreCommand c = jog(servo, step_rad);
  c.relative = true;
  return c;
}

CoreCommand CoreCommand::set_period(double period_s) {
  CoreCommand c;
  c.kind = CommandKind::set_period;
  c.period_s = period_s;
  return c;
}

CoreCommand CoreCommand::relax(int servo) {
  CoreCommand c = simple(CommandKind::relax);
  c.servo = servo;
  return c;
}

CoreCommand CoreCommand::hold(int servo) {
  CoreCommand c = relax(servo);
  c.kind = CommandKind::hold;
  return c;
}

Controller::Controller(const tables::TableSet& tables, const ControllerConfig& config)
    : tables_(tables), config_(config) {
  for (std::size_t i = 0; i < tables.gait_count; ++i) {
    const tables::GaitTable& gt = *tables.gaits[i];
    max_rate_cycle_.push_back(max_rate_per_cycle(gt));
    for (std::size_t k = 0; k < kTransitionPoints; ++k) {
      JoinRate jr;
      gait_rate_at_keyframe(gt, gt.transition_keyframe[k], jr.rate_rad_s);
      join_rate_.push_back(jr);
    }
  }
  for (std::size_t i = 0; i < tables.gait_count; ++i) {  // a switch joins two gaits' rates
    const tables::GaitTable& gt = *tables.gaits[i];
    const double* at_entry = join_rate(static_cast<int>(i), gt.entry_transition);
    double seq = max_rate_of_sequence(gt.entry, nullptr, at_entry);
    for (std::size_t k = 0; k < kTransitionPoints; ++k) {
      if (gt.exit[k]) seq = std::max(seq, max_rate_of_sequence(gt.exit[k], join_rate(static_cast<int>(i), k), nullptr));
    }
    for (std::size_t s = 0; s < tables.switch_count; ++s) {
      const tables::GaitSwitch& sw = tables.switches[s];
      if (sw.from_gait == i && sw.sequence) {
        seq = std::max(seq, max_rate_of_sequence(sw.sequence, join_rate(static_cast<int>(i), sw.from_tp),
                                                 join_rate(static_cast<int>(sw.to_gait), sw.to_tp)));
      }
    }
    max_rate_seq_.push_back(seq);
  }
  const tables::Pose& start = config.has_initial_pose ? config.initial_pose : tables.stand;
  std::copy(start.angle_rad, start.angle_rad + kJoints, cmd_);
  std::copy(cmd_, cmd_ + kJoints, target_);
}

bool Controller::check(const CoreCommand& c, char* err, std::size_t n) const {
  switch (c.kind) {
    case CommandKind::walk:
      if (!check_gait("walk", c.gait, c.period_s, err, n)) return false;
      if (c.cycles < 0) return reject(err, n, "walk %s: cycles %lld must be >= 0 (0 = until stop)", c.gait,
                                      static_cast<long long>(c.cycles));
      return true;
    case CommandKind::drive:
      if (!(std::fabs(c.drive_v) <= 1.0) || !(std::fabs(c.drive_w) <= 1.0)) {
        return reject(err, n, "drive: V %g and W %g must be fractions in [-1, 1]", c.drive_v, c.drive_w);
      }
      if (std::memchr(c.gait, '\0', sizeof c.gait) == nullptr) return reject(err, n, "drive: gait name too long");
      return c.gait[0] == '\0' || check_gait("drive", c.gait, c.period_s, err, n);
    case CommandKind::jog:
      if (c.servo < 1 || c.servo > static_cast<int>(kJoints)) return reject(err, n, "jog: servo %d outside 1..6", c.servo);
      if (!std::isfinite(c.angle_rad)) return reject(err, n, "jog: servo %d angle %g rad beyond its joint limits", c.servo, c.angle_rad);
      return true;
    case CommandKind::set_period:
      if (!(c.period_s > 0) || !std::isfinite(c.period_s)) {
        return reject(err, n, "set_period: period_s %g must be a positive number", c.period_s);
      }
      return true;
    case CommandKind::relax:
    case CommandKind::hold:
      if (c.servo < 1 || c.servo > static_cast<int>(kJoints)) {
        return reject(err, n, "%s: servo %d outside 1..6", to_string(c.kind), c.servo);
      }
      return true;
    case CommandKind::off:
    case CommandKind::reset:
    case CommandKind::stand:
    case CommandKind::stop:
      return true;
  }
  return reject(err, n, "unknown command kind %d", static_cast<int>(c.kind));
}

bool Controller::check_gait(const char* what, const char* gait, double period_s, char* err, std::size_t n) const {
  if (std::memchr(gait, '\0', kGaitNameChars) == nullptr) return reject(err, n, "%s: gait name too long", what);
  const int gi = tables::find_gait(tables_, gait);
  if (gi < 0) {
    char known[96] = "";
    std::size_t used = 0;
    for (std::size_t i = 0; i < tables_.gait_count && used + 1 < sizeof known; ++i) {
      const int w = std::snprintf(known + used, sizeof known - used, "%s%s", i ? ", " : "", tables_.gaits[i]->name);
      if (w < 0) break;
      used += static_cast<std::size_t>(w);
    }
    return reject(err, n, "%s: unknown gait '%s' (known: %s)", what, gait,
                  tables_.gait_count ? known : "none, this build has no gait tables");
  }
  const tables::GaitTable& gt = *tables_.gaits[gi];
  const double p = (period_s == 0.0) ? gt.default_period_s : period_s;
  if (!(p >= gt.min_period_s && p <= gt.max_period_s)) {
    return reject(err, n, "%s %s: period_s %.12g outside the gait's range [%g, %g] s", what, gt.name, p,
                  gt.min_period_s, gt.max_period_s);
  }
  const double need = slew_needed_rad_per_s(gi, p);
  if (need > config_.max_slew_rad_per_s) {
    return reject(err, n, "%s %s: period_s %g needs %.3g rad/s, above max_slew_rad_per_s %g (use a longer period)",
                  what, gt.name, p, need, config_.max_slew_rad_per_s);
  }
  return true;
}

double Controller::slew_needed_rad_per_s(int gait, double period_s) const {
  const tables::GaitTable& gt = *tables_.gaits[gait];
  return std::max(max_rate_cycle_[gait] / period_s, max_rate_seq_[gait] / seq_scale_at(gt, period_s));
}

bool Controller::resolve_jog(const CoreCommand& c, double* angle_rad, char* err, std::size_t n) const {
  const std::size_t j = static_cast<std::size_t>(c.servo - 1);
  double a = c.angle_rad;
  if (c.relative) a += state_ == State::jog ? target_[j] : cmd_[j];
  if (!(a >= config_.min_angle_rad[j] - 1e-12 && a <= config_.max_angle_rad[j] + 1e-12)) {
    if (c.relative) {
      return reject(err, n, "jog: servo %d would reach %.6g deg, outside its joint limits [%.6g, %.6g] deg", c.servo,
                    a * kDegPerRad, config_.min_angle_rad[j] * kDegPerRad, config_.max_angle_rad[j] * kDegPerRad);
    }
    return reject(err, n, "jog: servo %d angle %g rad beyond its joint limits [%g, %g] rad", c.servo, c.angle_rad,
                  config_.min_angle_rad[j], config_.max_angle_rad[j]);
  }
  *angle_rad = std::clamp(a, config_.min_angle_rad[j], config_.max_angle_rad[j]);
  return true;
}

bool Controller::apply(const CoreCommand& c, char* err, std::size_t n) {
  if (!check(c, err, n)) return false;
  if (state_ == State::fault && c.kind != CommandKind::off && c.kind != CommandKind::reset) {
    return reject(err, n, "%s: not allowed in state fault (send reset or off first)", to_string(c.kind));
  }
  // Any other motion command takes over from a drive (set_period only paces it).
  if (c.kind == CommandKind::off || c.kind == CommandKind::reset || c.kind == CommandKind::walk ||
      c.kind == CommandKind::stop) {
    const bool was = drive_.active;
    drive_.active = false;
    const bool ok = c.kind == CommandKind::walk ? apply_walk(c, err, n)
                    : c.kind == CommandKind::stop ? apply_stop(err, n)
                                                  : apply_off(c, err, n);
    if (!ok) drive_.active = was;
    return ok;
  }
  switch (c.kind) {
    case CommandKind::off:
    case CommandKind::reset: return apply_off(c, err, n);
    case CommandKind::stand: return apply_stand(err, n);
    case CommandKind::walk: return apply_walk(c, err, n);
    case CommandKind::stop: return apply_stop(err, n);
    case CommandKind::jog: return apply_jog(c, err, n);
    case CommandKind::relax: return apply_relax(c, err, n);
    case CommandKind::hold: return apply_hold(c, err, n);
    case CommandKind::set_period: return apply_set_period(c, err, n);
    case CommandKind::drive: return apply_drive(c, err, n);
  }
  return reject(err, n, "unknown command");
}

bool Controller::apply_off(const CoreCommand& c, char* err, std::size_t n) {
  if (c.kind == CommandKind::reset && state_ != State::fault) {
    return reject(err, n, "reset: only allowed in state fault (state is %s)", to_string(state_));
  }
  state_ = State::off;
  stage_ = Stage::none;
  gait_ = -1;
  pending_.valid = false;
  switch_.valid = false;
  clear_relaxed();
  parked_ = parking_;
  return true;
}

bool Controller::apply_stand(char* err, std::size_t n) {
  if (state_ == State::walking || state_ == State::stopping) {
    return reject(err, n, "stand: not allowed in state %s (send stop)", to_string(state_));
  }
  if (state_ != State::standing) go_standing_ramp();
  return true;
}

bool Controller::apply_walk(const CoreCommand& c, char* err, std::size_t n) {
  const int gi = tables::find_gait(tables_, c.gait);
  const double period = (c.period_s == 0.0) ? tables_.gaits[gi]->default_period_s : c.period_s;
  if (state_ == State::standing) {
    start_walk(gi, period, c.cycles);
    return true;
  }
  if (state_ == State::walking || state_ == State::stopping) {
    if (parking_) return reject(err, n, "walk: not allowed while shutting down");
    if (gi == gait_ && state_ == State::walking && switch_.valid) {  // walk on instead of the switch
      switch_.valid = false;
      stop_progress_ = -1.0;
      return true;
    }
    if (gi == gait_ && state_ == State::walking) {
      return reject(err, n, "walk: already walking %s (use period S to change its period)", c.gait);
    }
    // Stopping this very gait: walk it again after the stop.
    switch_gait(gi, period, c.cycles);
    return true;
  }
  return reject(err, n, "walk: not allowed in state %s (send stand first)", to_string(state_));
}

double Controller::route_s(std::size_t k, const tables::GaitSwitch* sw, int gait, double period_s) const {
  const tables::GaitTable& to = *tables_.gaits[gait];
  if (sw != nullptr) return sw->sequence ? sequence_duration_s(*sw->sequence) * seq_scale() : 0.0;
  return sequence_duration_s(*gait_table().exit[k]) * seq_scale() +
         sequence_duration_s(*to.entry) * seq_scale_at(to, period_s);
}

double Controller::soonest_route_s(double lead_s, std::size_t k, int gait, double period_s,
                                   const tables::GaitSwitch** sw) const {
  const tables::GaitSwitch* direct_sw =
      tables::find_switch(tables_, static_cast<std::size_t>(gait_), k, static_cast<std::size_t>(gait));
  const double direct = direct_sw ? lead_s + route_s(k, direct_sw, gait, period_s) : 1e300;
  const double stand = gait_table().exit[k] ? lead_s + route_s(k, nullptr, gait, period_s) : 1e300;
  *sw = direct <= stand ? direct_sw : nullptr;
  return std::min(direct, stand);
}

bool Controller::previous_transition_point(double* progress, std::size_t* which) const {
  if (!config_.rewind) return false;
  const std::int64_t c0 = static_cast<std::int64_t>(std::floor(progress_));
  // The nearest at or behind the present progress: on a transition point that is the present
  // one (the points ahead include it), so nothing to rewind -- not a whole step back.
  bool found = false;
  for (std::int64_t c = c0 + 1; c >= 0 && c >= c0 - 1; --c) {
    for (std::size_t k = 0; k < kTransitionPoints; ++k) {
      const double p = transition_progress(c, k);
      if (p >= 0.0 && p <= progress_ + kProgressEps && (!found || p > *progress)) {
        *progress = p;
        *which = k;
        found = true;
      }
    }
  }
  return found && *progress < progress_ - kProgressEps;
}

// The rewind's pace. Backwards the swing foot retraces the path it came (three feet down all
// along), which is what the entry, exit and switch sequences do too: a single foot moving over a
// statically stable stance. So its fastest joint turns no faster than the fastest joint of this
// gait's own sequences (the pace crawl6-sim checked them at), nor than the gait at its shortest
// allowed period or the slew limit allow -- and never slower than the gait walks now.
double Controller::rewind_duration_s(double cycles) const {
  const tables::GaitTable& gt = gait_table();
  const double cycle_rad = max_rate_cycle_[gait_];  // fastest joint, rad per cycle
  double period = std::max(gt.min_period_s, cycle_rad / config_.max_slew_rad_per_s);
  if (max_rate_seq_[gait_] > 0.0) period = std::max(period, cycle_rad * seq_scale() / max_rate_seq_[gait_]);
  return kSmoothstepPeak * cycles * std::min(period, period_s_);
}

// Forwards every pose is one the cycle passes anyway, at the pace the rewind has (its peak rate
// at most the gait's at its shortest period). The hurry starts at the cycle's rate, so unlike the
// rewind no joint's velocity steps at its start: a cubic Hermite from (from_p, 1 / period_s_) to
// (to_p, 0). It is only taken when quicker than walking on, i.e. duration < distance x period,
// and then the progress rises monotonically (that needs duration <= 3 x distance x period).
double Controller::ahead_s(double p, bool* hurry) const {
  const double walk_s = (p - progress_) * period_s_;
  *hurry = false;
  if (!config_.hurry || p <= progress_ + kProgressEps) return walk_s;
  const double hurry_s = rewind_duration_s(p - progress_);
  if (hurry_s < walk_s - kMinRewindGainS) {
    *hurry = true;
    return hurry_s;
  }
  return walk_s;
}

void Controller::start_seek(Stage way, double p, std::size_t which) {
  stage_ = way;
  stop_progress_ = -1.0;
  const double start_rate = way == Stage::hurry ? 1.0 / period_s_ : 0.0;  // a rewind reverses: from rest
  seek_ = {progress_, p, which, 0.0, rewind_duration_s(std::fabs(p - progress_)), start_rate};
}

void Controller::finish_seek(double over_s) {
  progress_ = seek_.to_p;
  const std::size_t k = seek_.tp;
  const bool to_switch = switch_.valid && !parking_ && switch_.sw->from_tp == k;
  const bool to_stop = state_ == State::stopping && (parking_ || gait_table().exit[k] != nullptr);
  if (to_switch || to_stop) {
    stop_progress_ = progress_;
    stop_transition_ = k;
    arrive_at_stop(over_s, true);
    return;
  }
  // The switch was called off (walk on), or a stop has no exit here: forward again from rest.
  switch_.valid = false;
  stage_ = Stage::cycle;
  stop_progress_ = -1.0;
  if (state_ == State::stopping) stop_progress_ = next_stop_progress(&stop_transition_);
  advance_cycle(over_s);
}

void Controller::switch_gait(int gait, double period_s, std::int64_t cycles) {
  if (stage_ == Stage::transfer) {  // finish this switch, stop the gait it reaches, then enter
    state_ = State::stopping;
    stop_after_entry_ = true;
    pending_ = {true, gait, period_s, cycles};
    return;
  }
  switch_.valid = false;
  pending_.valid = false;
  if (seeking()) {  // the rewind's (hurry's) transition point, now towards this gait
    const tables::GaitSwitch* sw =
        tables::find_switch(tables_, static_cast<std::size_t>(gait_), seek_.tp, static_cast<std::size_t>(gait));
    if (sw != nullptr) {
      state_ = State::walking;
      switch_ = {true, sw, gait, period_s, cycles};
    } else {  // its exit (or, without one, the next point with one: finish_seek), then the entry
      state_ = State::stopping;
      pending_ = {true, gait, period_s, cycles};
    }
    return;
  }
  if (stage_ == Stage::cycle && !parking_) {
    // Of the next four transition points and both ways from each, the soonest first step.
    double best_s = 1e300, best_p = -1.0;
    std::size_t best_k = 0;
    Stage best_way = Stage::cycle;  // walk on there, or Stage::hurry / Stage::rewind
    const tables::GaitSwitch* best_sw = nullptr;
    double ps[kTransitionPoints];
    std::size_t ks[kTransitionPoints];
    next_transition_points(ps, ks);
    for (std::size_t n = 0; n < kTransitionPoints; ++n) {
      const double p = ps[n];
      const std::size_t k = ks[n];
      const tables::GaitSwitch* sw = nullptr;
      bool hurry = false;
      const double cost = soonest_route_s(ahead_s(p, &hurry), k, gait, period_s, &sw);
      if (cost < best_s - 1e-9) {
        best_s = cost;
        best_p = p;
        best_k = k;
        best_sw = sw;
        best_way = hurry ? Stage::hurry : Stage::cycle;
      }
    }
    // ... or back to the transition point just passed, when the route from there starts sooner.
    double rp = 0.0;
    std::size_t rk = 0;
    if (previous_transition_point(&rp, &rk)) {
      const tables::GaitSwitch* sw = nullptr;
      if (soonest_route_s(rewind_duration_s(progress_ - rp), rk, gait, period_s, &sw) < best_s - kMinRewindGainS) {
        best_p = rp;
        best_k = rk;
        best_sw = sw;
        best_way = Stage::rewind;
      }
    }
    if (best_sw != nullptr) {
      state_ = State::walking;
      stop_progress_ = best_p;
      stop_transition_ = best_k;
      switch_ = {true, best_sw, gait, period_s, cycles};
      if (best_way != Stage::cycle) start_seek(best_way, best_p, best_k);
      return;
    }
    if (best_p >= 0) {
      // Through the stand pose from the point found (step() enters the new gait once standing).
      state_ = State::stopping;
      stop_progress_ = best_p;
      stop_transition_ = best_k;
      pending_ = {true, gait, period_s, cycles};
      if (best_way != Stage::cycle) start_seek(best_way, best_p, best_k);
      return;
    }
  }
  // Ramp, entry, exit or transfer under way: through the stand pose (stop, exit, enter).
  if (state_ == State::walking) begin_stop();
  pending_ = {true, gait, period_s, cycles};
}

void Controller::start_transfer(double over_s) {
  if (switch_.sw->sequence == nullptr) {  // the stances coincide: the new gait walks on at once
    finish_transfer(over_s);
    return;
  }
  stage_ = Stage::transfer;
  seq_ = switch_.sw->sequence;
  seq_t_s_ = over_s / seq_scale();
  sample_seq_target();
}

void Controller::finish_transfer(double over_s) {
  const DirectSwitch s = switch_;
  switch_.valid = false;
  gait_ = s.gait;
  start_tp_ = s.sw->to_tp;
  period_s_ = s.period_s;
  period_target_s_ = s.period_s;
  cycles_ = s.cycles;
  progress_ = 0.0;
  stop_progress_ = -1.0;
  seq_ = nullptr;
  stage_ = Stage::cycle;
  if (state_ == State::stopping || stop_after_entry_) {  // a stop came during the transfer
    stop_after_entry_ = false;
    state_ = State::stopping;
    stop_progress_ = next_stop_progress(&stop_transition_);
    if (stop_progress_ <= kProgressEps) {
      arrive_at_stop(over_s);
      return;
    }
  }
  advance_cycle(over_s);
}

bool Controller::apply_drive(const CoreCommand& c, char* err, std::size_t n) {
  if (c.gait[0] == '\0') {  // drive 0 0: a stop that is never refused
    drive_.active = false;
    apply_stop(nullptr, 0);  // refused only where nothing walks: nothing to stop then
    return true;
  }
  if (parking_) return reject(err, n, "drive: not allowed while shutting down");
  if (state_ != State::standing && state_ != State::walking && state_ != State::stopping) {
    return reject(err, n, "drive: not allowed in state %s (send stand first)", to_string(state_));
  }
  const int gi = tables::find_gait(tables_, c.gait);
  const double period = (c.period_s == 0.0) ? tables_.gaits[gi]->default_period_s : c.period_s;
  if (state_ == State::standing) {
    pending_.valid = false;
    start_walk(gi, period, 0);
  } else if (state_ == State::walking && gi == gait_ && stage_ != Stage::transfer) {
    pending_.valid = false;
    if (switch_.valid) {  // a switch was planned away from this gait: walk on
      switch_.valid = false;
      stop_progress_ = -1.0;
    }
    if (period != period_target_s_) {
      CoreCommand p = CoreCommand::set_period(period);
      if (!apply_set_period(p, err, n)) return false;
    }
  } else if (!(pending_.valid && pending_.gait == gi && pending_.period_s == period) &&
             !(switch_.valid && switch_.gait == gi && switch_.period_s == period) &&
             !(stage_ == Stage::transfer && gi == gait_)) {
    switch_gait(gi, period, 0);
  }
  drive_.active = true;
  drive_.gait = gi;
  drive_.v = c.drive_v;
  drive_.w = c.drive_w;
  drive_.remaining_s = config_.drive_deadman_s;
  return true;
}

bool Controller::apply_stop(char* err, std::size_t n) {
  pending_.valid = false;
  if (stage_ == Stage::transfer) {  // finish the switch, then stop the new gait
    state_ = State::stopping;
    stop_after_entry_ = true;
    return true;
  }
  if (switch_.valid) {
    switch_.valid = false;
    stop_progress_ = -1.0;
  }
  if (state_ == State::walking) {
    begin_stop();
    return true;
  }
  if (state_ == State::stopping || state_ == State::standing) return true;  // already there
  return reject(err, n, "stop: not allowed in state %s (nothing is walking)", to_string(state_));
}

bool Controller::apply_jog(const CoreCommand& c, char* err, std::size_t n) {
  double angle_rad = 0.0;
  if (!resolve_jog(c, &angle_rad, err, n)) return false;
  if (state_ != State::standing && state_ != State::jog) {
    return reject(err, n, "jog: not allowed in state %s (send %s)", to_string(state_),
                  state_ == State::off ? "stand first" : "stop and wait for standing");
  }
  if (relaxed_[c.servo - 1]) {
    return reject(err, n, "jog: servo %d is relaxed (send hold %d first)", c.servo, c.servo);
  }
  if (state_ == State::standing) std::copy(cmd_, cmd_ + kJoints, target_);
  state_ = State::jog;
  stage_ = Stage::hold;
  target_[c.servo - 1] = angle_rad;
  return true;
}

bool Controller::apply_relax(const CoreCommand& c, char* err, std::size_t n) {
  if (state_ != State::jog && !(state_ == State::standing && stage_ == Stage::hold)) {
    return reject(err, n, "relax: not allowed in state %s%s (only standing still or jogging)", to_string(state_),
                  state_ == State::standing ? " while ramping" : "");
  }
  if (state_ == State::standing) std::copy(cmd_, cmd_ + kJoints, target_);
  state_ = State::jog;
  stage_ = Stage::hold;
  // Frozen where it was last commanded: that is where hold re-engages it.
  target_[c.servo - 1] = cmd_[c.servo - 1];
  relaxed_[c.servo - 1] = true;
  return true;
}

bool Controller::apply_hold(const CoreCommand& c, char* err, std::size_t n) {
  if (state_ != State::jog && state_ != State::standing) {
    return reject(err, n, "hold: not allowed in state %s (no servo is relaxed)", to_string(state_));
  }
  relaxed_[c.servo - 1] = false;
  return true;
}

bool Controller::apply_set_period(const CoreCommand& c, char* err, std::size_t n) {
  if (state_ != State::walking && state_ != State::stopping) {
    return reject(err, n, "set_period: not allowed in state %s (only while walking)", to_string(state_));
  }
  const tables::GaitTable& gt = gait_table();
  if (!(c.period_s >= gt.min_period_s && c.period_s <= gt.max_period_s)) {
    return reject(err, n, "set_period: period %.12g is outside [%g, %g] s for gait %s", c.period_s, gt.min_period_s,
                  gt.max_period_s, gt.name);
  }
  const double need = slew_needed_rad_per_s(gait_, c.period_s);
  if (need > config_.max_slew_rad_per_s) {
    return reject(err, n, "set_period: period %g s needs %.3g rad/s, above max_slew_rad_per_s %g (use a longer period)",
                  c.period_s, need, config_.max_slew_rad_per_s);
  }
  period_target_s_ = c.period_s;  // reached smoothly, see ease_period()
  return true;
}

void Controller::start_walk(int gait, double period_s, std::int64_t cycles) {
  gait_ = gait;
  start_tp_ = tables_.gaits[gait]->entry_transition;
  period_s_ = period_s;
  period_target_s_ = period_s;
  cycles_ = cycles;
  progress_ = 0.0;
  stop_progress_ = -1.0;
  stop_after_entry_ = false;
  seq_ = nullptr;
  state_ = State::walking;
  stage_ = Stage::ramp;
  std::copy(tables_.stand.angle_rad, tables_.stand.angle_rad + kJoints, target_);
}

void Controller::begin_stop() {
  if (stage_ == Stage::ramp) {
    go_standing_ramp();
  } else if (stage_ == Stage::entry || stage_ == Stage::transfer) {
    state_ = State::stopping;
    stop_after_entry_ = true;
  } else if (seeking()) {  // its transition point's exit, else on to one with an exit
    state_ = State::stopping;
    switch_.valid = false;
  } else {
    state_ = State::stopping;
    stop_progress_ = next_stop_progress(&stop_transition_);
    if (stage_ != Stage::cycle) return;
    // On to that point (walking or hurrying) and its exit, or back to the one just passed and its.
    const tables::GaitTable& gt = gait_table();
    auto exit_s = [&](std::size_t k) { return gt.exit[k] ? sequence_duration_s(*gt.exit[k]) * seq_scale() : 0.0; };
    bool hurry = false;
    const double ahead_total_s = ahead_s(stop_progress_, &hurry) + exit_s(stop_transition_);
    double rp = 0.0;
    std::size_t rk = 0;
    if (previous_transition_point(&rp, &rk) && gt.exit[rk] != nullptr &&
        rewind_duration_s(progress_ - rp) + exit_s(rk) < ahead_total_s - kMinRewindGainS) {
      start_seek(Stage::rewind, rp, rk);
    } else if (hurry) {
      start_seek(Stage::hurry, stop_progress_, stop_transition_);
    }
  }
}

void Controller::rebase(const double* cmd_rad, const double* hold_rad, const double* min_rad, const double* max_rad) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    config_.min_angle_rad[j] = min_rad[j];
    config_.max_angle_rad[j] = max_rad[j];
    cmd_[j] = cmd_rad[j];
    if (state_ == State::jog) target_[j] = std::clamp(hold_rad[j], min_rad[j], max_rad[j]);
  }
  // The stand pose now means other pulses: ramp to it (stage hold again on arrival).
  if (state_ == State::standing) stage_ = Stage::ramp;
}

void Controller::fault() {
  pending_.valid = false;
  switch_.valid = false;
  drive_.active = false;
  clear_relaxed();
  state_ = State::fault;
  stage_ = Stage::none;
  gait_ = -1;
  seq_ = nullptr;
}

void Controller::begin_park(double budget_s) {
  parking_ = true;
  pending_.valid = false;
  drive_.active = false;
  if (switch_.valid) {  // not started: park on this gait instead
    switch_.valid = false;
    stop_progress_ = -1.0;
  }
  if (state_ == State::walking || state_ == State::stopping) {
    if (stage_ == Stage::ramp) {
      go_standing_ramp();
      parked_ = true;
    } else if (stage_ == Stage::entry || stage_ == Stage::transfer) {
      state_ = State::stopping;
      stop_after_entry_ = true;
    } else if (seeking()) {  // hold its transition point: all four feet down
      state_ = State::stopping;
    } else if (stage_ == Stage::cycle) {
      // Like stop: a transition point with an exit, so the pose it is powered off in is one
      // the tables can leave (one without may be nearer, but has no route to stand).
      // Either way it hurries there where that is sooner (ahead_s), as a stop does.
      state_ = State::stopping;
      stop_progress_ = next_stop_progress(&stop_transition_, true, false);
      bool hurry = false;
      if (ahead_s(stop_progress_, &hurry) > budget_s) {
        stop_progress_ = next_stop_progress(&stop_transition_, false);
        ahead_s(stop_progress_, &hurry);
      }
      if (hurry) start_seek(Stage::hurry, stop_progress_, stop_transition_);
    }
    // Stage::exit finishes its sequence; Stage::hold means already at a transition point.
    if (stage_ == Stage::hold) parked_ = true;
    return;
  }
  parked_ = true;
}

bool Controller::parked() const { return parked_; }

const char* Controller::gait_name() const { return gait_ >= 0 ? gait_table().name : ""; }

double Controller::phase() const {
  if (gait_ < 0) return 0.0;
  const tables::GaitTable& gt = gait_table();
  const double n = static_cast<double>(gt.keyframe_count);
  const double start = static_cast<double>(gt.transition_keyframe[start_tp_]) / n;
  if (stage_ == Stage::exit || stage_ == Stage::transfer) {
    return static_cast<double>(gt.transition_keyframe[stop_transition_]) / n;
  }
  if (stage_ == Stage::cycle || stage_ == Stage::hold || seeking()) return wrap_phase(start + progress_);
  return start;
}

std::int64_t Controller::cycle() const {
  return static_cast<std::int64_t>(std::floor(progress_ + kProgressEps));
}

double Controller::transition_progress(std::int64_t c, std::size_t k) const {
  const tables::GaitTable& gt = gait_table();
  // Measured from the start transition point, so the ones before it in the table come last.
  const std::size_t n = gt.keyframe_count;
  const std::size_t ahead = (gt.transition_keyframe[k] + n - gt.transition_keyframe[start_tp_]) % n;
  return static_cast<double>(c) + static_cast<double>(ahead) / static_cast<double>(n);
}

void Controller::next_transition_points(double* progress, std::size_t* which) const {
  const std::int64_t c0 = static_cast<std::int64_t>(std::floor(progress_));
  std::size_t seen = 0;
  for (std::int64_t c = c0; c <= c0 + 2 && seen < kTransitionPoints; ++c) {
    for (std::size_t kk = 0; kk < kTransitionPoints && seen < kTransitionPoints; ++kk) {
      const std::size_t k = (start_tp_ + kk) % kTransitionPoints;
      const double p = transition_progress(c, k);
      if (p + kProgressEps < progress_) continue;
      progress[seen] = p;
      which[seen++] = k;
    }
  }
}

double Controller::next_stop_progress(std::size_t* which, bool need_exit, bool soonest_standing) const {
  const tables::GaitTable& gt = gait_table();
  const std::int64_t c0 = static_cast<std::int64_t>(std::floor(progress_));
  // need_exit: of the next four transition points, the one standing soonest (walking there plus
  // its exit), the nearest on a tie: a long exit at the next point can lose to a short one later.
  double best_p = -1.0, best_s = 0.0;
  double ps[kTransitionPoints];
  std::size_t ks[kTransitionPoints];
  next_transition_points(ps, ks);
  for (std::size_t n = 0; n < kTransitionPoints; ++n) {
    const double p = ps[n];
    const std::size_t k = ks[n];
    if (!need_exit) {
      *which = k;
      return p;
    }
    if (gt.exit[k] == nullptr) continue;
    if (!soonest_standing) {
      *which = k;
      return p;
    }
    const double done_s = (p - progress_) * period_s_ + sequence_duration_s(*gt.exit[k]) * seq_scale();
    if (best_p < 0 || done_s < best_s - 1e-9) {
      best_p = p;
      best_s = done_s;
      *which = k;
    }
  }
  if (best_p >= 0) return best_p;
  *which = start_tp_;  // unreachable for validated tables (at least one exit exists)
  return transition_progress(c0 + 1, start_tp_);
}

void Controller::clear_relaxed() {
  for (bool& r : relaxed_) r = false;
}

void Controller::go_standing_ramp() {
  clear_relaxed();  // stand re-engages every servo, ramping from its last commanded angle
  state_ = State::standing;
  stage_ = Stage::ramp;
  gait_ = -1;
  seq_ = nullptr;
  std::copy(tables_.stand.angle_rad, tables_.stand.angle_rad + kJoints, target_);
}

void Controller::start_exit(std::size_t transition) {
  stage_ = Stage::exit;
  stop_transition_ = transition;
  seq_ = gait_table().exit[transition];
  seq_t_s_ = 0.0;
}

void Controller::arrive_at_stop(double over_s, bool from_rest) {
  seq_from_rest_ = from_rest;
  progress_ = stop_progress_;
  stop_progress_ = -1.0;
  const tables::GaitTable& gt = gait_table();
  if (switch_.valid && !parking_ && switch_.sw->from_tp == stop_transition_) {
    start_transfer(over_s);
    return;
  }
  switch_.valid = false;
  if (parking_) {
    // Hold the transition keyframe itself: the pose that may be powered off.
    stage_ = Stage::hold;
    parked_ = true;
    const tables::Pose& p = gt.keyframes[gt.transition_keyframe[stop_transition_]];
    std::copy(p.angle_rad, p.angle_rad + kJoints, target_);
    return;
  }
  start_exit(stop_transition_);
  // The time past the transition point is already exit time (no pause at the join).
  seq_t_s_ = over_s / seq_scale();
  sample_seq_target();
}

void Controller::sample_seq_target() {
  JointSample js;
  // C1 joins: the entry ends, and an exit starts, at the cycle's own velocity.
  // The join rates are at time scale 1; the sequence plays at seq_scale(), the cycle at
  // period / default, so the cycle's velocity in sequence time is the ratio times it.
  const double* join = stage_ == Stage::entry ? join_rate(gait_, start_tp_) : join_rate(gait_, stop_transition_);
  const double ratio = seq_scale() * gait_table().default_period_s / period_s_;
  double rate[kJoints];
  for (std::size_t j = 0; j < kJoints; ++j) rate[j] = join[j] * ratio;
  // A transfer also ends on the new gait's cycle at its own period.
  double to_rate[kJoints];
  if (stage_ == Stage::transfer) {
    const tables::GaitTable& to = *tables_.gaits[switch_.gait];
    const double* tj = join_rate(switch_.gait, switch_.sw->to_tp);
    const double to_ratio = seq_scale() * to.default_period_s / switch_.period_s;
    for (std::size_t j = 0; j < kJoints; ++j) to_rate[j] = tj[j] * to_ratio;
  }
  const double* start_rate = stage_ == Stage::entry || seq_from_rest_ ? nullptr : rate;
  const double* end_rate = stage_ == Stage::entry ? rate : stage_ == Stage::transfer ? to_rate : nullptr;
  sample_sequence(*seq_, std::min(seq_t_s_, sequence_duration_s(*seq_)), &js, start_rate, end_rate);
  std::copy(js.angle_rad, js.angle_rad + kJoints, target_);
}

void Controller::advance_cycle(double dt_s) {
  const double next = progress_ + dt_s / period_s_;
  if (state_ == State::walking && cycles_ > 0 && !switch_.valid && next >= static_cast<double>(cycles_)) {
    progress_ = static_cast<double>(cycles_);
    state_ = State::stopping;
    stop_progress_ = next_stop_progress(&stop_transition_);
  }
  if (stop_progress_ >= 0 && next + kProgressEps >= stop_progress_) {
    arrive_at_stop(std::max(0.0, next - stop_progress_) * period_s_);
    return;
  }
  progress_ = next;
  sample_cycle_target();
}

void Controller::sample_cycle_target() {
  const tables::GaitTable& gt = gait_table();
  JointSample js;
  const double start = static_cast<double>(gt.transition_keyframe[start_tp_]) / static_cast<double>(gt.keyframe_count);
  sample_gait(gt, start + progress_, &js);
  std::copy(js.angle_rad, js.angle_rad + kJoints, target_);
}

void Controller::ease_period(double dt_s) {
  if (period_s_ == period_target_s_) return;
  const double rate = 1.0 / period_s_;
  const double goal = 1.0 / period_target_s_;
  const double next = rate + (goal - rate) * std::min(1.0, dt_s / kPeriodChangeTauS);
  period_s_ = (std::fabs(next - goal) < 1e-4 * goal) ? period_target_s_ : 1.0 / next;
}

void Controller::compute_target(double dt_s) {
  if (state_ == State::walking || state_ == State::stopping) ease_period(dt_s);
  switch (state_) {
    case State::off:
    case State::fault:
    case State::jog:
      return;
    case State::standing:
      return;  // target_ is the stand pose; the ramp ends in step()
    case State::walking:
    case State::stopping:
      break;
  }
  switch (stage_) {
    case Stage::ramp:
      return;
    case Stage::entry:
    case Stage::exit:
    case Stage::transfer: {
      seq_t_s_ += dt_s / seq_scale();
      const double dur = sequence_duration_s(*seq_);
      if (seq_t_s_ < dur) {
        sample_seq_target();
        return;
      }
      if (stage_ == Stage::transfer) {
        finish_transfer((seq_t_s_ - dur) * seq_scale());
        return;
      }
      if (stage_ == Stage::exit) {
        // Exactly the stand pose (validated to 1e-9 rad) and done walking.
        std::copy(tables_.stand.angle_rad, tables_.stand.angle_rad + kJoints, target_);
        state_ = State::standing;
        stage_ = Stage::hold;
        gait_ = -1;
        seq_ = nullptr;
        if (parking_) parked_ = true;
        return;
      }
      // Entry done: the time past its end is already cycle time, so the join has no pause.
      const double over_s = (seq_t_s_ - dur) * seq_scale();
      stage_ = Stage::cycle;
      seq_ = nullptr;
      progress_ = 0.0;
      if (stop_after_entry_) {
        stop_after_entry_ = false;
        stop_progress_ = next_stop_progress(&stop_transition_);
        if (stop_progress_ <= kProgressEps) {
          arrive_at_stop(over_s);
          return;
        }
      }
      advance_cycle(over_s);
      return;
    }
    case Stage::cycle:
      advance_cycle(dt_s);
      return;
    case Stage::rewind:
    case Stage::hurry: {
      seek_.t_s += dt_s;
      if (seek_.t_s >= seek_.duration_s) {
        finish_seek(seek_.t_s - seek_.duration_s);
        return;
      }
      // Cubic Hermite: from_p at start_rate to to_p at rest (a rewind: smoothstep, from rest).
      const double u = seek_.t_s / seek_.duration_s;
      const double h = u * u * (3.0 - 2.0 * u), g = u * (1.0 - u) * (1.0 - u);
      progress_ = seek_.from_p + (seek_.to_p - seek_.from_p) * h + seek_.start_rate * seek_.duration_s * g;
      sample_cycle_target();
      return;
    }
    case Stage::none:
    case Stage::hold:
      return;
  }
}

void Controller::step(double dt_s) {
  if (!(dt_s > 0)) dt_s = 0.0;
  if (drive_.active) {
    drive_.remaining_s -= dt_s;
    if (drive_.remaining_s <= 0.0) {
      // Deadman: the client stopped re-sending; stop as `stop` would (next transition point
      // with an exit), and drop any switch the drive had queued.
      drive_.active = false;
      ++drive_.deadman_stops;
      pending_.valid = false;
      if (state_ == State::walking) begin_stop();
    }
  }
  double before[kJoints];
  std::copy(cmd_, cmd_ + kJoints, before);
  if (outputs_enabled()) {
    compute_target(dt_s);
    const double speed =
        state_ == State::jog ? std::min(config_.jog_speed_rad_per_s, config_.max_slew_rad_per_s) : config_.max_slew_rad_per_s;
    const bool arrived = slew_toward(cmd_, target_, speed * dt_s, kJoints);
    if (arrived && stage_ == Stage::ramp) {
      if (state_ == State::standing) {
        stage_ = Stage::hold;
      } else if (state_ == State::walking) {
        stage_ = Stage::entry;
        seq_ = gait_table().entry;
        seq_t_s_ = 0.0;
      }
    }
  }
  for (std::size_t j = 0; j < kJoints; ++j) rate_[j] = dt_s > 0 ? (cmd_[j] - before[j]) / dt_s : 0.0;
  if (pending_.valid && state_ == State::standing && stage_ == Stage::hold) {
    pending_.valid = false;
    start_walk(pending_.gait, pending_.period_s, pending_.cycles);
  }
}

}  // namespace crawl6::firmware
