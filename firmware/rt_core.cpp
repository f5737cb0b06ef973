// The tick of crawl6d: safety triggers, queued commands, controller step, one output burst.
#include "firmware/rt_core.h"

#include <string.h>

#include <algorithm>
#include <cstdio>

namespace crawl6::firmware {

ControllerConfig RtCore::with_limits(ControllerConfig c, const ServoCalibration* cal) {
  for (std::size_t i = 0; i < kServos; ++i) {
    c.min_angle_rad[i] = cal[i].min_angle_rad;
    c.max_angle_rad[i] = cal[i].max_angle_rad;
  }
  return c;
}

RtCore::RtCore(const tables::TableSet& tables, const ServoCalibration* cal, hal::pca9685::Driver& driver,
               const CoreConfig& config, const SafetyLines& lines)
    : controller_(tables, with_limits(config.controller, cal)),
      output_(driver, cal, config.deadband),
      safety_(driver, config.safety, lines),
      config_(config) {}

bool RtCore::post(const CoreCommand& c, std::uint32_t* seq, char* err, std::size_t err_size) {
  if (!controller_.check(c, err, err_size)) return false;
  const std::uint32_t s = next_seq_;
  if (!mailbox_.push({s, c})) {
    std::snprintf(err, err_size, "%s: command queue full (%zu pending), try again", to_string(c.kind), kMailboxSlots);
    return false;
  }
  ++next_seq_;
  if (seq) *seq = s;
  return true;
}

bool RtCore::post_calibration(const ServoCalibration* cal, std::uint32_t* seq, char* err, std::size_t err_size) {
  std::string why;  // control thread: validate_calibrations may allocate
  if (!validate_calibrations(cal, &why)) {
    std::snprintf(err, err_size, "calibration: %s", why.c_str());
    return false;
  }
  CalibrationRequest req;
  req.seq = next_seq_;
  std::copy(cal, cal + kServos, req.cal);
  if (!calibration_mailbox_.push(req)) {
    std::snprintf(err, err_size, "calibration: a calibration change is already pending, try again");
    return false;
  }
  ++next_seq_;
  if (seq) *seq = req.seq;
  return true;
}

void RtCore::handle_calibration(const ServoCalibration* cal, CoreReply* r) {
  r->ok = false;
  const State st = controller_.state();
  if (terminating_) {
    std::snprintf(r->message, sizeof r->message, "calibration: daemon is shutting down (SIGTERM)");
    return;
  }
  if (st == State::walking || st == State::stopping) {
    // Gait playback would have to chase a shifted pose mid-step: only at rest.
    std::snprintf(r->message, sizeof r->message, "calibration: not allowed in state %s (stop and wait for standing)",
                  to_string(st));
    return;
  }
  if (!output_.accepts(cal, outputs_live_, controller_.relaxed(), r->message, sizeof r->message)) return;
  // Same pulse, new meaning: a' = angle of (old pulse of a) in the new calibration.
  double cmd[kServos], hold[kServos], lo[kServos], hi[kServos];
  for (std::size_t i = 0; i < kServos; ++i) {
    const ServoCalibration& old_cal = output_.calibration(i);
    const ServoCalibration& c = cal[i];
    cmd[i] = std::clamp(pulse_us_to_angle_rad(c, angle_to_pulse_us(old_cal, controller_.angle_rad()[i])),
                        c.min_angle_rad, c.max_angle_rad);
    hold[i] = pulse_us_to_angle_rad(c, angle_to_pulse_us(old_cal, controller_.target_rad()[i]));
    lo[i] = c.min_angle_rad;
    hi[i] = c.max_angle_rad;
  }
  output_.recalibrate(cal);
  controller_.rebase(cmd, hold, lo, hi);
  r->ok = true;
  r->message[0] = '\0';
}

void RtCore::enter_fault() {
  controller_.fault();
  output_.forget_setpoints();
}

void RtCore::handle(const CoreCommand& c, CoreReply* r) {
  r->ok = false;
  // While parking after SIGTERM only what brings the robot to rest is taken: off (a person
  // must always be able to switch the outputs off) and stop (the park is one already).
  if (terminating_ && c.kind != CommandKind::off && c.kind != CommandKind::stop) {
    std::snprintf(r->message, sizeof r->message, "%s: daemon is shutting down (SIGTERM)", to_string(c.kind));
    return;
  }
  if (terminating_ && c.kind == CommandKind::stop) {
    r->ok = true;
    r->message[0] = '\0';
    return;
  }
  const bool leaving_fault =
      controller_.state() == State::fault && (c.kind == CommandKind::off || c.kind == CommandKind::reset);
  if (leaving_fault) {
    const char* why_not = "";
    if (!safety_.clear(&why_not)) {
      std::snprintf(r->message, sizeof r->message, "%s: fault cannot be cleared: %s", to_string(c.kind), why_not);
      return;
    }
  }
  r->ok = controller_.apply(c, r->message, sizeof r->message);
  if (r->ok) r->message[0] = '\0';
}

bool RtCore::tick(const TickInfo& info) {
  if (finished_) return false;

  // Safety triggers first: a fault found now must stop this tick's output.
  if (!hal::ok(info.sleep_status)) {
    char why[kReasonChars];
    std::snprintf(why, sizeof why, "loop clock sleep failed (%s)", hal::to_string(info.sleep_status));
    safety_.shutdown(why);
  }
  safety_.poll_estop();
  safety_.note_deadlines(info.missed_streak);
  safety_.note_overruns(info.overruns, info.wake_ns);
  if (safety_.tripped() && controller_.state() != State::fault) enter_fault();

  for (int k = 0; k < kCommandsPerTick && !replies_.full(); ++k) {
    std::pair<std::uint32_t, CoreCommand> item;
    if (!mailbox_.pop(&item)) break;
    CoreReply r;
    r.seq = item.first;
    handle(item.second, &r);
    replies_.push(r);
  }

  {
    CalibrationRequest req;
    if (!replies_.full() && calibration_mailbox_.pop(&req)) {
      CoreReply r;
      r.seq = req.seq;
      handle_calibration(req.cal, &r);
      replies_.push(r);
    }
  }

  if (!terminating_ && terminate_.load(std::memory_order_acquire)) {
    terminating_ = true;
    terminate_while_moving_ = controller_.state() == State::walking || controller_.state() == State::stopping;
    terminate_deadline_ns_ =
        info.wake_ns + static_cast<std::int64_t>(config_.safety.terminate_timeout_s * 1e9);
    controller_.begin_park(config_.safety.terminate_timeout_s);
  }

  // Motion advances by at most one nominal period per tick, whatever the gap since the last
  // one: after a stall (SIGSTOP, a slow transfer) the servos are still where the last tick left
  // them, so the table resumes from there and the slew limit keeps its per-tick meaning.
  const double dt_s = info.period_s > 0 ? std::min(info.dt_s, info.period_s) : info.dt_s;
  controller_.step(dt_s);

  if (terminating_ && (controller_.parked() || info.wake_ns >= terminate_deadline_ns_)) {
    // sigabbrev_np (glibc >= 2.32) is a table lookup: no allocation on the loop thread.
    const char* abbrev = sigabbrev_np(terminate_signo_.load(std::memory_order_relaxed));
    const char* sig = abbrev ? abbrev : "TERM";
    char why[kReasonChars];
    if (controller_.state() == State::off && terminate_while_moving_) {
      std::snprintf(why, sizeof why, "SIG%s: outputs off by an off command while parking", sig);
    } else if (controller_.parked()) {
      std::snprintf(why, sizeof why, "SIG%s: %s", sig,
                    terminate_while_moving_ ? "stopped at a transition point" : "outputs off");
    } else {
      std::snprintf(why, sizeof why, "SIG%s: no transition point reached within %g s", sig,
                    config_.safety.terminate_timeout_s);
    }
    safety_.shutdown(why);
    enter_fault();
    finished_ = true;
  }

  if (controller_.outputs_enabled()) {
    const hal::Status st = output_.write(controller_.angle_rad(), controller_.rate_rad_s(), dt_s, controller_.relaxed());
    chip_off_confirmed_ = false;  // even a failed burst may have reached some channels
    if (!safety_.note_bus(st)) enter_fault();
  } else if (!chip_off_confirmed_) {
    // Off (commanded or a fault): all-off, then read the channels back; repeated every tick
    // until the chip itself says every channel is full off. Status reports this, not the ask.
    bool confirmed = false;
    const hal::Status st = output_.all_off_confirmed(&confirmed);
    if (confirmed) chip_off_confirmed_ = true;
    if (!safety_.note_bus(hal::ok(st) && !confirmed ? hal::Status::io_error : st)) enter_fault();
  }
  outputs_live_ = !chip_off_confirmed_;
  // Servo power follows what is asked (off at once on a fault); the LED blinks while the chip
  // is not yet confirmed dark after an off.
  safety_.set_outputs_live(controller_.outputs_enabled(), info.tick, outputs_live_ && !controller_.outputs_enabled());
  publish(info);
  return !finished_;
}

void RtCore::publish(const TickInfo& info) {
  if (config_.timing_summary_every_ticks <= 1 || info.tick % config_.timing_summary_every_ticks == 0) {
    if (info.period_error) period_summary_ = info.period_error->summary();
    if (info.compute) compute_summary_ = info.compute->summary();
  }
  CoreStatus& s = status_.back();
  s.tick = info.tick;
  s.state = controller_.state();
  s.stage = controller_.stage();
  std::snprintf(s.gait, sizeof s.gait, "%s", controller_.gait_name());
  std::snprintf(s.next_gait, sizeof s.next_gait, "%s", controller_.pending_gait_name());
  s.phase = controller_.phase();
  s.cycle = controller_.cycle();
  s.cycles_requested = controller_.cycles_requested();
  s.drive_active = controller_.drive_active();
  std::snprintf(s.drive_gait, sizeof s.drive_gait, "%s", controller_.drive_gait_name());
  s.drive_v = controller_.drive_v();
  s.drive_w = controller_.drive_w();
  s.drive_deadman_remaining_s = controller_.drive_deadman_remaining_s();
  s.deadman_stops = controller_.deadman_stops();
  s.period_s = controller_.period_s();
  s.period_target_s = controller_.period_target_s();
  s.outputs_live = outputs_live_;
  for (std::size_t i = 0; i < kServos; ++i) {
    s.commanded_angle_rad[i] = controller_.angle_rad()[i];
    s.target_angle_rad[i] = controller_.target_rad()[i];
    s.relaxed[i] = controller_.relaxed()[i];
    s.counts[i] = outputs_live_ && !s.relaxed[i] ? output_.acked_counts(i) : 0;
  }
  s.period_error = period_summary_;
  s.compute = compute_summary_;
  s.overruns = info.overruns;
  s.missed_streak = info.missed_streak;
  s.bus_failures = safety_.bus_failures();
  s.estop_active = safety_.estop_active();
  s.terminating = terminating_;
  std::snprintf(s.fault_reason, sizeof s.fault_reason, "%s", safety_.reason());
  status_.publish();
}

}  // namespace crawl6::firmware
