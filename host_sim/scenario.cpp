// Scenario runner and run summary of the host simulation.
#include "host_sim/scenario.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "units/units.h"

namespace crawl6::host_sim {
namespace {

using crawl6::units::kPi;

double wrap_pi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

// Displacement p1 - p0 in the frame yawed by yaw0 (x = that heading).
void in_heading_frame(const Sample& s0, const Sample& s1, double* dx, double* dy) {
  const double wx = s1.base_pos_m[0] - s0.base_pos_m[0], wy = s1.base_pos_m[1] - s0.base_pos_m[1];
  const double c = std::cos(s0.yaw_rad), s = std::sin(s0.yaw_rad);
  *dx = c * wx + s * wy;
  *dy = -s * wx + c * wy;
}

// Planar rigid motion that best maps the feet of s0 onto those of s1 (2-D Kabsch on x, y):
// displacement of the feet's centroid (W) and rotation.
void feet_motion(const Sample& s0, const Sample& s1, double* dx, double* dy, double* dyaw) {
  double c0[2] = {0, 0}, c1[2] = {0, 0};
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    for (int i = 0; i < 2; ++i) {
      c0[i] += s0.foot_m[leg][i] / gait::kLegCount;
      c1[i] += s1.foot_m[leg][i] / gait::kLegCount;
    }
  }
  double sin_sum = 0.0, cos_sum = 0.0;
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    const double px = s0.foot_m[leg][0] - c0[0], py = s0.foot_m[leg][1] - c0[1];
    const double qx = s1.foot_m[leg][0] - c1[0], qy = s1.foot_m[leg][1] - c1[1];
    cos_sum += px * qx + py * qy;
    sin_sum += px * qy - py * qx;
  }
  *dx = c1[0] - c0[0];
  *dy = c1[1] - c0[1];
  *dyaw = std::atan2(sin_sum, cos_sum);
}

bool faulted(Simulation& sim) { return sim.core().safety().tripped(); }

class Runner {
 public:
  Runner(Simulation& sim, const ScenarioConfig& sc, Summary* out) : sim_(sim), sc_(sc), out_(out) {}

  // One tick plus the scenario's scheduled events. False when the core ended.
  bool step() {
    const double t = sim_.time_s();
    if (sc_.estop_at_s >= 0 && !estop_done_ && t >= sc_.estop_at_s) {
      sim_.estop().set(true);
      estop_done_ = true;
    }
    if (sc_.i2c_fault_at_s >= 0 && !i2c_done_ && t >= sc_.i2c_fault_at_s) {
      sim_.bus().fail_always(hal::Status::nack);
      i2c_done_ = true;
    }
    if (sc_.stop_at_s >= 0 && !stop_done_ && t >= sc_.stop_at_s) {
      post(firmware::CoreCommand::simple(firmware::CommandKind::stop));
      stop_done_ = true;
    }
    return sim_.run_ticks(1) == 1;
  }
  template <typename Pred>
  bool wait_for(Pred done, double max_s, const char* what) {
    const std::int64_t max_ticks = static_cast<std::int64_t>(std::ceil(max_s / sim_.tick_period_s()));
    for (std::int64_t i = 0; i < max_ticks; ++i) {
      if (!step() || faulted(sim_)) return false;
      if (done(sim_.samples().back())) return true;
    }
    out_->problems.push_back(std::string("timed out after ") + std::to_string(max_s) + " s waiting for " + what);
    return false;
  }
  void hold_quietly(double s) {
    const std::int64_t n = static_cast<std::int64_t>(std::llround(s / sim_.tick_period_s()));
    for (std::int64_t i = 0; i < n; ++i) {
      if (!step()) return;
    }
  }
  bool post(const firmware::CoreCommand& c) {
    std::string err;
    if (sim_.post(c, &err)) return true;
    out_->problems.push_back(std::string(firmware::to_string(c.kind)) + " refused: " + err);
    return false;
  }
  bool hold_until_fault_or(double s) {
    const std::int64_t n = static_cast<std::int64_t>(std::llround(s / sim_.tick_period_s()));
    for (std::int64_t i = 0; i < n; ++i) {
      if (!step() || faulted(sim_)) return false;
    }
    return true;
  }

 private:
  Simulation& sim_;
  const ScenarioConfig& sc_;
  Summary* out_;
  bool estop_done_ = false, i2c_done_ = false, stop_done_ = false;
};

bool standing_hold(const Sample& s) {
  return s.state == firmware::State::standing && s.stage == firmware::Stage::hold;
}

}  // namespace

bool is_falling(const Sample& s, const SimulationConfig& config) {
  return s.body_clearance_m < config.body_contact_clearance_m || s.tilt_excess_rad > config.fall_tilt_excess_rad;
}

std::string default_gait_name(const tables::TableSet& tables) {
  for (const char* name : {"crawl", "crawl_forward"}) {
    if (tables::find_gait(tables, name) >= 0) return name;
  }
  // Else the first crawl* gait that goes forward, else any crawl* gait.
  for (int forward_only = 1; forward_only >= 0; --forward_only) {
    for (std::size_t i = 0; i < tables.gait_count; ++i) {
      const tables::GaitTable& g = *tables.gaits[i];
      if (std::string(g.name).rfind("crawl", 0) == 0 && (!forward_only || g.step_m[0] > 0)) return g.name;
    }
  }
  return "";
}

Summary run_scenario(Simulation& sim, const ScenarioConfig& sc) {
  Summary problems_only;
  Runner run(sim, sc, &problems_only);
  bool ok = run.post(firmware::CoreCommand::simple(firmware::CommandKind::stand)) &&
            run.wait_for(standing_hold, 30.0, "the stand ramp to end");
  if (ok && sc.gait.empty()) {
    ok = run.hold_until_fault_or(sc.stand_s);
  } else if (ok) {
    ok = run.hold_until_fault_or(sc.settle_s);
    const int g = tables::find_gait(sim.tables(), sc.gait.c_str());
    if (ok && g < 0) {
      problems_only.problems.push_back("no gait named '" + sc.gait + "' is compiled in");
      ok = false;
    }
    if (ok) ok = run.post(firmware::CoreCommand::walk(sc.gait.c_str(), sc.period_s, sc.cycles));
    if (ok) {
      const tables::GaitTable& gt = *sim.tables().gaits[g];
      const double period = sc.period_s > 0 ? sc.period_s : gt.default_period_s;
      const double cycles = sc.cycles > 0 ? static_cast<double>(sc.cycles) : 1.0;
      // Entry and exit play at the period's time scale; allow them generously.
      const double max_s = (cycles + 4.0) * period + 60.0;
      bool walked = false;
      ok = run.wait_for(
          [&walked](const Sample& s) {
            if (s.state == firmware::State::walking) walked = true;
            return walked && standing_hold(s);
          },
          max_s, "the gait to end standing (exit sequence)");
    }
    if (ok) ok = run.hold_until_fault_or(sc.hold_after_s);
  }
  if (faulted(sim)) run.hold_quietly(sc.run_after_fault_s);
  Summary s = summarize(sim, sc);
  s.problems.insert(s.problems.begin(), problems_only.problems.begin(), problems_only.problems.end());
  for (const std::string& r : sim.refused()) s.problems.push_back("daemon refused " + r);
  const bool fault_expected = sc.estop_at_s >= 0 || sc.i2c_fault_at_s >= 0;
  s.completed = s.problems.empty() && (ok || (fault_expected && faulted(sim)));
  return s;
}

namespace {

// One line: what was run, on which contact model.
std::string scenario_line(const Simulation& sim, const ScenarioConfig& sc) {
  std::ostringstream what;
  if (sc.gait.empty()) {
    what << "stand " << sc.stand_s << " s";
  } else {
    what << "gait " << sc.gait << ", " << sc.cycles << " cycles";
    if (sc.period_s > 0) what << " at " << sc.period_s << " s";
  }
  what << ", friction " << sim.config().mjcf.floor_friction
       << (sim.config().mjcf.cone == gait::mjcf::FrictionCone::kElliptic ? " (elliptic cone)" : " (pyramidal cone)")
       << ", timestep " << sim.robot().timestep_s() << " s";
  return what.str();
}

// Cycle boundaries: the first sample of the periodic stage, then every cycle count increment
// (the last one is where the exit begins after the requested cycles).
std::vector<std::size_t> cycle_bounds(const std::vector<Sample>& v) {
  std::vector<std::size_t> bounds;
  std::int64_t last_cycle = -1;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const bool in_gait = v[i].state == firmware::State::walking || v[i].state == firmware::State::stopping;
    if (!in_gait) {
      if (!bounds.empty()) last_cycle = std::numeric_limits<std::int64_t>::max();  // walked already
      continue;
    }
    if (bounds.empty() && v[i].stage == firmware::Stage::cycle) {
      bounds.push_back(i);
      last_cycle = v[i].cycle;
    } else if (!bounds.empty() && last_cycle != std::numeric_limits<std::int64_t>::max() && v[i].cycle > last_cycle &&
               (v[i].stage == firmware::Stage::cycle || v[i].stage == firmware::Stage::exit)) {
      bounds.push_back(i);
      last_cycle = v[i].cycle;
    }
  }
  return bounds;
}

// Per cycle, the feet's motion between consecutive boundaries in the heading the cycle starts with.
std::vector<CycleFigures> cycle_figures(const std::vector<Sample>& v, const std::vector<std::size_t>& bounds) {
  std::vector<CycleFigures> cycles;
  double heading_rad = v.front().yaw_rad;  // standing at home: base and stance aligned
  for (std::size_t k = 0; k + 1 < bounds.size(); ++k) {
    const Sample& a = v[bounds[k]];
    const Sample& b = v[bounds[k + 1]];
    CycleFigures c;
    c.start_t_s = a.t_s;
    double wx = 0.0, wy = 0.0;
    feet_motion(a, b, &wx, &wy, &c.dyaw_rad);
    const double cs = std::cos(heading_rad), sn = std::sin(heading_rad);
    c.dx_m = cs * wx + sn * wy;
    c.dy_m = -sn * wx + cs * wy;
    heading_rad += c.dyaw_rad;
    cycles.push_back(c);
  }
  return cycles;
}

// Start to end of the whole run: both standing at the home pose, so the base's twist relative to
// the feet within a cycle (the stance's type-1 singular motion, +-10 deg) cancels out.
void add_run_displacement(const std::vector<Sample>& v, Summary* out) {
  in_heading_frame(v.front(), v.back(), &out->total_dx_m, &out->total_dy_m);
  double yaw_sum = 0.0;  // unwrapped over the run (spins can exceed pi)
  for (std::size_t i = 1; i < v.size(); ++i) yaw_sum += wrap_pi(v[i].yaw_rad - v[i - 1].yaw_rad);
  out->heading_change_rad = yaw_sum;
}

// Foot slip while down, sink and contact-point sliding over every sample; the feet at the end.
void add_foot_figures(const std::vector<Sample>& v, double foot_radius_m, Summary* out) {
  std::array<bool, gait::kLegCount> was_down{};
  std::array<std::array<double, 2>, gait::kLegCount> touch_xy{};
  for (const Sample& s : v) {
    for (int leg = 0; leg < gait::kLegCount; ++leg) {
      if (s.down[leg]) {
        if (!was_down[leg]) touch_xy[leg] = {s.foot_m[leg][0], s.foot_m[leg][1]};
        const double slip = std::hypot(s.foot_m[leg][0] - touch_xy[leg][0], s.foot_m[leg][1] - touch_xy[leg][1]);
        out->max_foot_slip_m = std::max(out->max_foot_slip_m, slip);
      }
      was_down[leg] = s.down[leg];
      out->max_sink_m = std::max(out->max_sink_m, foot_radius_m - s.foot_m[leg][2]);
    }
  }
  for (int leg = 0; leg < gait::kLegCount; ++leg) out->max_foot_slid_m = std::max(out->max_foot_slid_m, v.back().foot_slid_m[leg]);
  out->ended_all_feet_down = v.back().feet_down == gait::kLegCount;
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    out->end_feet_touching += v.back().contact[leg] ? 1 : 0;
    out->end_max_hover_m = std::max(out->end_max_hover_m, v.back().foot_m[leg][2] - foot_radius_m);
  }
}

// The fall test over every sample; the support margin over the samples with live outputs; tipping
// and unplanned lifts while walking.
void add_stability_figures(const std::vector<Sample>& v, const SimulationConfig& config, double foot_radius_m,
                           double tick_s, Summary* out) {
  double margin_sum = 0.0;
  std::int64_t margin_n = 0;
  out->min_margin_m = std::numeric_limits<double>::infinity();
  out->min_body_clearance_m = std::numeric_limits<double>::infinity();
  out->fall_tilt_excess_rad = config.fall_tilt_excess_rad;
  bool falling = false;
  std::array<bool, gait::kLegCount> lifted{};
  for (const Sample& s : v) {
    out->max_tilt_rad = std::max(out->max_tilt_rad, s.tilt_rad);
    if (!std::isnan(s.tilt_excess_rad)) out->max_tilt_excess_rad = std::max(out->max_tilt_excess_rad, s.tilt_excess_rad);
    out->min_body_clearance_m = std::min(out->min_body_clearance_m, s.body_clearance_m);
    const bool body_contact = s.body_clearance_m < config.body_contact_clearance_m;
    out->body_contact_samples += body_contact ? 1 : 0;
    const bool now_falling = is_falling(s, config);
    if (now_falling && !falling) ++out->falls;
    falling = now_falling;
    if (!s.outputs_live) continue;
    if (s.feet_down >= 3) {
      out->min_margin_m = std::min(out->min_margin_m, s.margin_m);
      margin_sum += s.margin_m;
      ++margin_n;
    } else {
      ++out->samples_under_3_feet;
    }
    const bool walking = s.state == firmware::State::walking || s.state == firmware::State::stopping;
    if (!walking) continue;
    out->walk_s += tick_s;
    if (s.feet_down < 3 || s.margin_m < 0) {
      out->tipping_s += tick_s;
      if (s.feet_down >= 3) out->tipping_depth_m = std::max(out->tipping_depth_m, -s.margin_m);
    }
    for (int leg = 0; leg < gait::kLegCount; ++leg) {
      const double rise_m = s.foot_m[leg][2] - foot_radius_m;
      const bool now_lifted = s.planned_down[leg] && rise_m > kUnplannedLiftM;
      if (now_lifted && !lifted[leg]) ++out->unplanned_lifts;
      if (now_lifted) out->max_unplanned_lift_m = std::max(out->max_unplanned_lift_m, rise_m);
      lifted[leg] = now_lifted;
    }
  }
  if (margin_n == 0) out->min_margin_m = std::numeric_limits<double>::quiet_NaN();
  out->avg_margin_m = margin_n ? margin_sum / static_cast<double>(margin_n) : std::numeric_limits<double>::quiet_NaN();
}

// Over the samples with live outputs: joint tracking of the servos that are not limp, and the
// foot-space error while walking.
void add_tracking_figures(const std::vector<Sample>& v, Summary* out) {
  for (const Sample& s : v) {
    if (!s.outputs_live) continue;
    for (int k = 0; k < gait::kServoCount; ++k) {
      if (s.limp[k]) continue;
      const double e = std::abs(s.cmd_rad[k] - s.actual_rad[k]);
      if (e > out->max_tracking_error_rad) {
        out->max_tracking_error_rad = e;
        out->max_tracking_servo = k + 1;
      }
    }
    if (s.stage == firmware::Stage::cycle && s.state != firmware::State::standing) {
      if (std::isnan(out->max_foot_space_error_m)) out->max_foot_space_error_m = 0.0;
      out->max_foot_space_error_m = std::max(out->max_foot_space_error_m, s.foot_space_error_m);
    }
  }
}

// Summary::command_t_s .. standing_t_s from the daemon's state and stage per sample.
void add_start_stop_times(const std::vector<Sample>& v, Summary* out) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Sample& s = v[i];
    if (out->command_t_s < 0 && s.state == firmware::State::walking) out->command_t_s = i ? v[i - 1].t_s : 0.0;
    if (out->command_t_s >= 0 && out->first_step_t_s < 0 && s.stage == firmware::Stage::cycle) out->first_step_t_s = s.t_s;
    if (out->first_step_t_s >= 0 && out->exit_t_s < 0 && s.stage == firmware::Stage::exit) out->exit_t_s = s.t_s;
    if (out->exit_t_s >= 0 && out->standing_t_s < 0 && standing_hold(s)) out->standing_t_s = s.t_s;
  }
}

}  // namespace

Summary summarize(const Simulation& sim, const ScenarioConfig& sc) {
  Summary out;
  const std::vector<Sample>& v = sim.samples();
  out.scenario = scenario_line(sim, sc);
  out.sim_s = sim.time_s();
  out.wall_s = sim.wall_s();
  out.cpu_s = sim.cpu_s();
  out.timestep_s = sim.robot().timestep_s();
  out.fault_reason = sim.core().safety().reason();
  const firmware::Controller& ctl = sim.core().controller();
  out.end_state = std::string(firmware::to_string(ctl.state())) + "/" + firmware::to_string(ctl.stage());
  out.max_foot_space_error_m = std::numeric_limits<double>::quiet_NaN();
  if (v.empty()) return out;

  const int g = sc.gait.empty() ? -1 : tables::find_gait(sim.tables(), sc.gait.c_str());
  if (g >= 0) {
    const tables::GaitTable& gt = *sim.tables().gaits[g];
    out.commanded_step_m[0] = gt.step_m[0];
    out.commanded_step_m[1] = gt.step_m[1];
    out.commanded_rotation_rad = gt.rotation_rad;
  }
  out.cycles = cycle_figures(v, cycle_bounds(v));
  add_run_displacement(v, &out);
  add_foot_figures(v, sim.physics_robot().rod.foot_radius_m, &out);
  add_stability_figures(v, sim.config(), sim.physics_robot().rod.foot_radius_m, sim.tick_period_s(), &out);
  add_tracking_figures(v, &out);
  add_start_stop_times(v, &out);
  return out;
}

std::string format_summary(const Summary& s, bool with_timing) {
  std::ostringstream os;
  char line[512];
  os << "scenario: " << s.scenario << "\n";
  os << "result:   " << (s.completed ? "completed" : "NOT completed") << ", daemon " << s.end_state;
  if (!s.fault_reason.empty()) os << ", shutdown reason: " << s.fault_reason;
  os << "\n";
  for (const std::string& p : s.problems) os << "problem:  " << p << "\n";
  const double sx = s.commanded_step_m[0], sy = s.commanded_step_m[1];
  const double step = std::hypot(sx, sy);
  for (std::size_t k = 0; k < s.cycles.size(); ++k) {
    const CycleFigures& c = s.cycles[k];
    std::snprintf(line, sizeof line, "cycle %zu:  dx %+.1f mm", k + 1, c.dx_m * 1e3);
    os << line;
    if (step > 0) {
      // Progress along the commanded step direction (x for crawls, y for crabs).
      const double along_m = (c.dx_m * sx + c.dy_m * sy) / step;
      std::snprintf(line, sizeof line, " (%.0f%% of the commanded %.1f mm along (%+.0f, %+.0f))", 100.0 * along_m / step,
                    step * 1e3, sx / step, sy / step);
      os << line;
    }
    std::snprintf(line, sizeof line, ", dy %+.1f mm, heading %+.2f deg", c.dy_m * 1e3, units::deg_from_rad(c.dyaw_rad));
    os << line;
    if (s.commanded_rotation_rad != 0) {
      std::snprintf(line, sizeof line, " (%.0f%% of the commanded %+.2f deg)", 100.0 * c.dyaw_rad / s.commanded_rotation_rad,
                    units::deg_from_rad(s.commanded_rotation_rad));
      os << line;
    }
    os << "\n";
  }
  if (s.first_step_t_s >= 0) {
    std::snprintf(line, sizeof line, "timing:   walk at %.2f s, first step %.2f s later", s.command_t_s,
                  s.first_step_t_s - s.command_t_s);
    os << line;
    if (s.standing_t_s >= 0) {
      std::snprintf(line, sizeof line, "; stop: exit at the transition point at %.2f s, standing still %.2f s later",
                    s.exit_t_s, s.standing_t_s - s.exit_t_s);
      os << line;
    }
    os << "\n";
  }
  auto mm = [](double m) { return m * 1e3; };
  std::snprintf(line, sizeof line, "total:    dx %+.1f mm, lateral drift %+.1f mm, heading change %+.2f deg\n",
                mm(s.total_dx_m), mm(s.total_dy_m), units::deg_from_rad(s.heading_change_rad));
  os << line;
  if (!s.cycles.empty() && (step > 0 || s.commanded_rotation_rad != 0)) {
    // Achieved vs commanded over the whole cycles (turning gaits are judged on both).
    double along_m = 0.0, turn_rad = 0.0;
    for (const CycleFigures& c : s.cycles) {
      if (step > 0) along_m += (c.dx_m * sx + c.dy_m * sy) / step;
      turn_rad += c.dyaw_rad;
    }
    const double n = static_cast<double>(s.cycles.size());
    os << "achieved: over " << s.cycles.size() << " cycle(s)";
    if (step > 0) {
      std::snprintf(line, sizeof line, ", progress %.0f%% of the commanded step", 100.0 * along_m / (n * step));
      os << line;
    }
    if (s.commanded_rotation_rad != 0) {
      std::snprintf(line, sizeof line, ", turn %.0f%% of the commanded %+.2f deg per cycle (%+.2f deg per cycle)",
                    100.0 * turn_rad / (n * s.commanded_rotation_rad), units::deg_from_rad(s.commanded_rotation_rad),
                    units::deg_from_rad(turn_rad / n));
      os << line;
    }
    os << "\n";
  }
  std::snprintf(line, sizeof line,
                "feet:     max slip while down %.2f mm (contact point slid %.1f mm in all), max sink %.3f mm, %s at the "
                "end (%d touching, highest %.1f mm up)\n",
                mm(s.max_foot_slip_m), mm(s.max_foot_slid_m), mm(s.max_sink_m), s.ended_all_feet_down ? "all four down" : "NOT all down",
                s.end_feet_touching, mm(s.end_max_hover_m));
  os << line;
  std::snprintf(line, sizeof line, "margin:   min %.1f mm, avg %.1f mm (live samples with >= 3 feet down; %lld with fewer)\n",
                mm(s.min_margin_m), mm(s.avg_margin_m), static_cast<long long>(s.samples_under_3_feet));
  os << line;
  std::snprintf(line, sizeof line,
                "falls:    %d (base > %.0f deg from the planned attitude or body on the floor): max %.2f deg from the "
                "plan, body %.1f mm above the floor at the lowest (%lld samples in contact); max base tilt %.2f deg\n",
                s.falls, units::deg_from_rad(s.fall_tilt_excess_rad), units::deg_from_rad(s.max_tilt_excess_rad),
                mm(s.min_body_clearance_m), static_cast<long long>(s.body_contact_samples), units::deg_from_rad(s.max_tilt_rad));
  os << line;
  if (s.walk_s > 0) {
    std::snprintf(line, sizeof line,
                  "tipping:  %.2f s of %.1f s walking (%.1f%%) with the CoM outside the feet down, %.1f mm deep at "
                  "most; %d unplanned foot lifts (highest %.1f mm)\n",
                  s.tipping_s, s.walk_s, 100.0 * s.tipping_s / s.walk_s, mm(s.tipping_depth_m), s.unplanned_lifts,
                  mm(s.max_unplanned_lift_m));
    os << line;
  }
  std::snprintf(line, sizeof line, "tracking: max |commanded - actual| %.2f deg (servo %d)", units::deg_from_rad(s.max_tracking_error_rad),
                s.max_tracking_servo);
  os << line;
  if (!std::isnan(s.max_foot_space_error_m)) {
    std::snprintf(line, sizeof line, ", max foot-space error while walking %.2f mm", mm(s.max_foot_space_error_m));
    os << line;
  }
  os << "\n";
  if (with_timing) {
    std::snprintf(line, sizeof line,
                  "speed:    %.1f s simulated in %.2f s wall (real-time factor %.2fx) and %.2f s CPU (%.2fx on one core)",
                  s.sim_s, s.wall_s, s.wall_s > 0 ? s.sim_s / s.wall_s : 0.0, s.cpu_s, s.cpu_s > 0 ? s.sim_s / s.cpu_s : 0.0);
    os << line;  // the 1e-4 s speed goal is judged by bench_sim (make bench), not in every summary
    os << "\n";
  }
  return os.str();
}

}  // namespace crawl6::host_sim
