// One gait cycle simulated by IK along the swing paths; candidate ranking.
#include "gait/search/path_eval.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <thread>

#include "gait/statics.h"
#include "units/units.h"

namespace crawl6::gait::search {

namespace {

using crawl6::units::kPi;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Side of point p relative to the line a -> b of a triangle with orientation `orient`
// (> 0: on the triangle's side).
double side(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double orient) {
  return orient * cross2(b - a, p - a);
}

// With SP_f's vertices ordered (neighbour, opposite, neighbour) as statics.h builds them, the
// long diagonal is the edge v2 -> v0. Tipping "along the long diagonal" (3.1): the CoM is beyond
// that edge and inside the other two, i.e. over the swing foot's half of the support quadrilateral.
bool beyond_long_diagonal_only(const Eigen::Vector2d& p, const std::array<Eigen::Vector2d, 3>& v) {
  const double orient = cross2(v[1] - v[0], v[2] - v[0]) >= 0 ? 1.0 : -1.0;
  return side(p, v[2], v[0], orient) < 0 && side(p, v[0], v[1], orient) >= 0 && side(p, v[1], v[2], orient) >= 0;
}

std::string where(int step, int foot, double s) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "step %d (foot %d) at s = %.3f: ", step + 1, foot, s);
  return buf;
}

Vec2 rotate_about(const Vec2& p, const Vec2& c, double angle_rad) {
  const double cs = std::cos(angle_rad), sn = std::sin(angle_rad);
  const double x = p.x - c.x, y = p.y - c.y;
  return {c.x + cs * x - sn * y, c.y + sn * x + cs * y};
}

// Foot-sphere centres of a stance with all four contact points on the floor (gait::feet_on_floor).
std::array<Eigen::Vector3d, kLegCount> on_floor(const std::array<Vec2, kFeet>& feet, double foot_radius_m) {
  std::array<Eigen::Vector2d, kLegCount> xy;
  for (int i = 0; i < kFeet; ++i) xy[i] = {feet[i].x, feet[i].y};
  return feet_on_floor(xy, foot_radius_m);
}

// Floor point at `offset_m` (base frame, x forward, y left) from the base's floor point of stance r.
Vec2 body_floor_point(const IkResult& r, const Vec2& offset_m) {
  const double yaw = std::atan2(r.base.rotation(1, 0), r.base.rotation(0, 0));
  const double cs = std::cos(yaw), sn = std::sin(yaw);
  return {r.base.position_m.x() + cs * offset_m.x - sn * offset_m.y,
          r.base.position_m.y() + sn * offset_m.x + cs * offset_m.y};
}

Eigen::Vector3d centre_of(const Vec3& contact, double foot_radius_m) {
  return Eigen::Vector3d(contact.x, contact.y, contact.z + foot_radius_m);
}

}  // namespace

double smooth_time(double u) { return 0.5 * (1.0 - std::cos(std::clamp(u, 0.0, 1.0) * kPi)); }

Vec2 CycleMotion::land(const Vec2& p) const {
  if (!spin) return {p.x + step_m.x, p.y + step_m.y};
  return rotate_about(p, centre_m, beta_rad);
}

Vec2 CycleMotion::slide_of(int leg) const { return leg >= 0 && leg < kFeet ? lift_slide_m[leg] : Vec2{0.0, 0.0}; }

bool CycleMotion::slides(int leg) const {
  const Vec2 d = slide_of(leg);
  return d.x != 0.0 || d.y != 0.0;
}

bool CycleMotion::sliding(double s, int leg) const { return slides(leg) && s > 0.0 && s <= 1.0 / 6.0; }

Vec3 CycleMotion::swing_point(const Vec2& start, double s, int leg) const {
  s = std::clamp(s, 0.0, 1.0);
  const double third = 1.0 / 3.0;
  const Vec2 d = slide_of(leg);
  if (s <= third) {
    if (!slides(leg)) return {start.x, start.y, lift_height_m * smooth_time(s / third)};
    // Slide on the floor in the first half of the lift part, then straight up in the second.
    const double u = s / third;
    if (u <= 0.5) {
      const double w = smooth_time(2.0 * u);
      return {start.x + w * d.x, start.y + w * d.y, 0.0};
    }
    return {start.x + d.x, start.y + d.y, lift_height_m * smooth_time(2.0 * u - 1.0)};
  }
  const Vec2 end = land(start);
  if (s >= 2 * third) return {end.x, end.y, lift_height_m * (1.0 - smooth_time((s - 2 * third) / third))};
  const double u = smooth_time((s - third) / third);
  const double keep = 1.0 - u;  // the slide's offset fades out along the traverse
  if (!spin) return {start.x + u * step_m.x + keep * d.x, start.y + u * step_m.y + keep * d.y, lift_height_m};
  // eq. 5.1-5.2: rotate the start point about the centre by the fraction u of beta.
  const Vec2 q = rotate_about(start, centre_m, u * beta_rad);
  return {q.x + keep * d.x, q.y + keep * d.y, lift_height_m};
}

PathResult evaluate_cycle(const Kinematics& kin, const std::array<Vec2, kFeet>& initial_feet,
                          const GaitSequence& gait, const CycleMotion& motion, const PathOptions& opt) {
  const RobotDescription& d = kin.description();
  const double radius = d.rod.foot_radius_m;
  PathResult res;
  res.initial_feet_m = initial_feet;
  res.gait = gait;
  res.motion = motion;
  res.min_margin_m = std::numeric_limits<double>::infinity();
  res.min_clearance_m = std::numeric_limits<double>::infinity();
  auto fail = [&](const std::string& why) {
    if (res.failure.empty()) res.failure = why;
  };

  std::array<Vec2, kFeet> feet = initial_feet;
  std::array<Eigen::Vector3d, kLegCount> targets;
  for (int i = 0; i < kFeet; ++i) targets[i] = centre_of({feet[i].x, feet[i].y, 0.0}, radius);
  IkResult stance = kin.solve_stance(targets, nullptr, opt.ik);
  if (!stance.report.converged || !stance.assembly_ok) {
    res.failure = "initial configuration: IK did not converge on the reference branch";
    return res;
  }
  const IkResult start = stance;
  IkResult prev = stance;
  const int per_step = 3 * opt.samples_per_part;
  double sum = 0.0, sum_tip_zero = 0.0;
  int count = 0, tipping = 0;

  for (int k = 0; k < kFeet; ++k) {
    const int foot = gait[k];
    const int leg = foot - 1;
    const Vec2 from = feet[leg];
    for (int i = (k == 0 ? 0 : 1); i <= per_step; ++i) {
      const double s = static_cast<double>(i) / per_step;
      const Vec3 p = motion.swing_point(from, s, leg);
      const bool slide = motion.sliding(s, leg);  // four feet on the floor
      const IkResult r = kin.solve_step(stance, leg, centre_of(p, radius), &prev, opt.ik);
      PathSample smp;
      smp.cycle_phase = (k + s) / kFeet;
      smp.step = k;
      smp.swing_foot = foot;
      smp.swing_foot_m = p;
      smp.q_rad = r.q_rad;
      if (!r.report.converged || !r.assembly_ok) {
        fail(where(k, foot, s) + "IK failed (residual " + std::to_string(r.report.residual_m) + " m)");
        res.samples.push_back(smp);
        return res;  // nothing after this point is meaningful
      }
      if (!r.within_limits()) fail(where(k, foot, s) + r.problem());
      const ClearanceReport cl = self_clearance(d, r.legs);
      res.min_clearance_m = std::min(res.min_clearance_m, cl.min_clearance_m);
      if (!cl.ok) {
        fail(where(k, foot, s) + "self-collision clearance " + std::to_string(cl.min_clearance_m * 1e3) + " mm");
      }
      for (int j = 0; j < kLegCount; ++j) {
        const Eigen::Vector3d w = r.foot_centre_world_m(j);
        if (j == leg) {
          if (i > 0 && i < per_step && !slide && w.z() - radius <= opt.min_swing_height_m) {
            fail(where(k, foot, s) + "swing foot touches the floor");
          }
          continue;
        }
        const double drift = (w - stance.foot_centre_world_m(j)).norm();
        res.max_stance_drift_m = std::max(res.max_stance_drift_m, drift);
        if (drift > opt.stance_tolerance_m) fail(where(k, foot, s) + "stance foot " + std::to_string(j + 1) + " moved");
      }
      const StabilityReport st = stability(d, r);
      const SupportTriangle& sp = st.sp[leg];
      smp.com_xy_m = {st.com_xy_m.x(), st.com_xy_m.y()};
      smp.margin_m = sp.margin_m;
      smp.sliding = slide;
      if (slide) {  // the sliding foot still supports: no tipping, not a swing sample
        res.samples.push_back(smp);
        prev = r;
        continue;
      }
      if (sp.margin_m < 0) {
        smp.tipping = beyond_long_diagonal_only(st.com_xy_m, sp.vertices_xy_m);
        if (!smp.tipping) fail(where(k, foot, s) + "CoM outside SP" + std::to_string(foot) + " across an outer edge");
      }
      sum += smp.margin_m;
      sum_tip_zero += smp.tipping ? 0.0 : smp.margin_m;
      tipping += smp.tipping;
      ++count;
      res.min_margin_m = std::min(res.min_margin_m, smp.margin_m);
      res.samples.push_back(smp);
      prev = r;
    }
    // Touch-down: the new transition configuration holds the next step's stance feet.
    feet[leg] = motion.land(from);
    stance = prev;
  }
  // The closing configuration has the start's shape, so it must have the start's motor angles.
  for (int j = 0; j < kServoCount; ++j) {
    res.closure_error_rad = std::max(res.closure_error_rad, std::fabs(stance.q_rad[j] - start.q_rad[j]));
  }
  if (res.closure_error_rad > 1e-6) fail("cycle does not close: motor angles differ by " +
                                         std::to_string(res.closure_error_rad) + " rad");
  res.avg_margin_m = sum / count;
  res.avg_margin_tip_zero_m = sum_tip_zero / count;
  res.tipping_fraction = static_cast<double>(tipping) / count;
  res.meets_avg_margin = res.avg_margin_m >= opt.required_avg_margin_m;
  res.feasible = res.failure.empty();
  return res;
}

void parallel_for(size_t count, int threads, const std::function<void(size_t)>& fn) {
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i = next++; i < count; i = next++) fn(i);
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
}

namespace {

// Robustness of every feasible path (when ranked by it), then the ranking.
void rank_paths(const Kinematics& kin, const PathOptions& opt, int threads, std::vector<PathResult>* v) {
  if (opt.ranking == PathRanking::robust) {
    parallel_for(v->size(), threads, [&](size_t i) {
      PathResult& p = (*v)[i];
      if (p.feasible) p.robustness = evaluate_robustness(kin, p, opt.robustness);
    });
  }
  std::stable_sort(v->begin(), v->end(),
                   [&](const PathResult& x, const PathResult& y) { return ranks_before(x, y, opt.ranking); });
}

// Smallest SP margin of the next foot over the three rotated transitions of a spin, or -inf when
// one of them is infeasible.
float spin_transition_margin(const Kinematics& kin, std::array<Vec2, kFeet> feet, const GaitSequence& gait,
                             const CycleMotion& motion, float first_margin, const SolveOptions& ik) {
  const RobotDescription& d = kin.description();
  float m = first_margin;
  for (int k = 0; k < kFeet - 1; ++k) {
    const int leg = gait[k] - 1;
    feet[leg] = motion.land(feet[leg]);
    const std::array<Eigen::Vector3d, kLegCount> target = on_floor(feet, d.rod.foot_radius_m);
    const IkResult r = kin.solve_stance(target, nullptr, ik);
    if (!r.feasible() || !self_clearance(d, r.legs).ok) return -std::numeric_limits<float>::infinity();
    const StabilityReport st = stability(d, r);
    const SupportTriangle& sp = st.sp[gait[k + 1] - 1];
    if (!sp.contains_com) return -std::numeric_limits<float>::infinity();
    m = std::min(m, static_cast<float>(sp.margin_m));
  }
  return m;
}

// The grid's rotation trials: every layout of `t` feasible with the CoM in SP of gait[0], every
// motion; motion_for(layout, motion index, &m) may move the motion's centre with the layout
// (arcs: fixed to the body) or refuse the layout. The best `k` by transition margin are
// simulated and ranked.
SpinSearch rotation_trials(const Kinematics& kin, const ConfigTable& t, const GaitSequence& gait,
                           const std::vector<CycleMotion>& motions, int k, const PathOptions& opt, int threads,
                           const std::function<bool(uint32_t, size_t, CycleMotion*)>& motion_for) {
  if (!t.complete()) throw std::invalid_argument("spin search needs a complete configuration table");
  if (gait[0] != 1) throw std::invalid_argument("spin gait " + gait_name(gait) + ": must start with foot 1");
  const GridDefinition& g = t.id.grid;
  std::vector<uint32_t> layouts;
  for (uint32_t I = 0; I < t.records.size(); ++I) {
    const ConfigRecord& r = t.records[I];
    if (r.has(kFeasible) && r.in_support(gait[0])) layouts.push_back(I);
  }
  // Trial i = (motion i / layouts, layout i % layouts): enumeration order is the tie-break.
  const size_t trials = motions.size() * layouts.size();
  std::vector<float> margin(trials);
  std::vector<CycleMotion> used(trials);
  parallel_for(trials, threads, [&](size_t i) {
    const uint32_t I = layouts[i % layouts.size()];
    used[i] = motions[i / layouts.size()];
    if (!motion_for(I, i / layouts.size(), &used[i])) {
      margin[i] = -std::numeric_limits<float>::infinity();
      return;
    }
    margin[i] = spin_transition_margin(kin, g.feet_xy_m(grid_coords(I, g.n)), gait, used[i],
                                       t.records[I].margin_m[gait[0] - 1], opt.ik);
  });
  SpinSearch out;
  out.trials = trials;
  std::vector<size_t> order;
  for (size_t i = 0; i < trials; ++i) {
    if (std::isfinite(margin[i])) order.push_back(i);
  }
  out.transition_feasible = order.size();
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return margin[a] > margin[b]; });
  order.resize(std::min(order.size(), static_cast<size_t>(std::max(0, k))));
  out.paths.resize(order.size());
  parallel_for(order.size(), threads, [&](size_t i) {
    const uint32_t I = layouts[order[i] % layouts.size()];
    out.paths[i] = evaluate_cycle(kin, g.feet_xy_m(grid_coords(I, g.n)), gait, used[order[i]], opt);
    out.paths[i].initial = I;
    out.paths[i].transition_margin_m = margin[order[i]];
  });
  rank_paths(kin, opt, threads, &out.paths);
  return out;
}

CycleMotion rotation_motion(double beta_rad, const Vec2& centre_m, double lift_height_m) {
  CycleMotion m;
  m.spin = true;
  m.beta_rad = beta_rad;
  m.centre_m = centre_m;
  m.lift_height_m = lift_height_m;
  return m;
}

}  // namespace

SpinSearch search_spin(const Kinematics& kin, const ConfigTable& t, const GaitSequence& gait,
                       const std::vector<double>& betas_rad, const std::vector<Vec2>& centres_m, int k,
                       const PathOptions& opt, int threads, double lift_height_m) {
  std::vector<CycleMotion> motions;
  for (double beta : betas_rad)
    for (const Vec2& c : centres_m) motions.push_back(rotation_motion(beta, c, lift_height_m));
  return rotation_trials(kin, t, gait, motions, k, opt, threads, [](uint32_t, size_t, CycleMotion*) { return true; });
}

Vec2 arc_centre_offset_m(double step_x_m, double turn_rad) {
  if (step_x_m == 0.0 || turn_rad == 0.0) throw std::invalid_argument("arc: needs a step and a turn, both non-zero");
  const double r = std::fabs(step_x_m) / (2.0 * std::sin(std::fabs(turn_rad) / 2.0));
  return {0.0, (step_x_m > 0) == (turn_rad > 0) ? r : -r};
}

ArcSearch search_arc(const Kinematics& kin, const ConfigTable& t, const std::array<Vec2, kFeet>& home_feet_m,
                     const GaitSequence& gait, double step_x_m, double turn_rad, const ArcOptions& aopt,
                     const PathOptions& opt, int threads, double lift_height_m) {
  const Vec2 offset = arc_centre_offset_m(step_x_m, turn_rad);
  ArcSearch out;
  if (aopt.grid_k > 0) {
    const RobotDescription& d = kin.description();
    // The centre follows each layout's base: its TP0 stance is solved once more for the pose.
    const SpinSearch g = rotation_trials(
        kin, t, gait, {rotation_motion(turn_rad, {0.0, 0.0}, lift_height_m)}, aopt.grid_k, opt, threads,
        [&](uint32_t I, size_t, CycleMotion* m) {
          const IkResult r = kin.solve_stance(on_floor(t.id.grid.feet_xy_m(grid_coords(I, t.id.grid.n)),
                                                       d.rod.foot_radius_m), nullptr, opt.ik);
          if (!r.report.converged || !r.assembly_ok) return false;
          m->centre_m = body_floor_point(r, offset);
          return true;
        });
    out.grid_trials = g.trials;
    out.grid_transition_feasible = g.transition_feasible;
    out.grid_paths = g.paths.size();
    out.paths = g.paths;
  }
  if (aopt.refine.starts > 0) {
    SpinRefineOptions ro = aopt.refine;
    ro.centre_on_body = true;
    ro.centre_offset_m = offset;
    out.refined = refine_spin(kin, home_feet_m, gait, turn_rad, ro, opt, threads, lift_height_m);
    PathResult best = out.refined.best;
    best.initial = kNoConfig;  // off the grid (refine_spin numbers its starts here, for its own ties)
    if (opt.ranking == PathRanking::robust && best.feasible && !best.robustness.evaluated)
      best.robustness = evaluate_robustness(kin, best, opt.robustness);
    out.paths.push_back(best);
  }
  std::stable_sort(out.paths.begin(), out.paths.end(),
                   [&](const PathResult& x, const PathResult& y) { return ranks_before(x, y, opt.ranking); });
  return out;
}

TransitionMargins transition_margins(const Kinematics& kin, const std::array<Vec2, kFeet>& initial_feet,
                                     const GaitSequence& gait, const CycleMotion& motion) {
  const RobotDescription& d = kin.description();
  TransitionMargins out;
  out.lift_m = out.touchdown_m = std::numeric_limits<double>::infinity();
  std::array<Vec2, kFeet> feet = initial_feet;
  bool ok = true;
  for (int k = 0; k < kFeet; ++k) {
    if (k > 0) feet[gait[k - 1] - 1] = motion.land(feet[gait[k - 1] - 1]);
    std::array<Eigen::Vector3d, kLegCount> target = on_floor(feet, d.rod.foot_radius_m);
    const IkResult r = kin.solve_stance(target);
    if (!r.report.converged || !r.assembly_ok) {
      out.lift_m = out.touchdown_m = -std::numeric_limits<double>::infinity();
      return out;
    }
    for (const LimitViolation& v : r.limit_violations) out.limit_excess_rad = std::max(out.limit_excess_rad, v.excess_rad);
    ok = ok && r.within_limits() && self_clearance(d, r.legs).ok;
    const StabilityReport st = stability(d, r);
    const int lift_leg = gait[k] - 1;
    if (motion.slides(lift_leg)) {
      const Vec2 slide = motion.slide_of(lift_leg);
      // The foot lifts where its slide ends: that stance must hold the CoM.
      target[lift_leg] += Eigen::Vector3d(slide.x, slide.y, 0.0);
      const IkResult e = kin.solve_step(r, lift_leg, target[lift_leg], &r);
      if (!e.report.converged || !e.assembly_ok) {
        out.lift_m = out.touchdown_m = -std::numeric_limits<double>::infinity();
        return out;
      }
      for (const LimitViolation& v : e.limit_violations) out.limit_excess_rad = std::max(out.limit_excess_rad, v.excess_rad);
      ok = ok && e.within_limits() && self_clearance(d, e.legs).ok;
      out.lift_m = std::min(out.lift_m, stability(d, e).sp[lift_leg].margin_m);
    } else {
      out.lift_m = std::min(out.lift_m, st.sp[lift_leg].margin_m);
    }
    // TP0's touch-down is that of the last foot of the previous cycle (the same shape turned).
    out.touchdown_m = std::min(out.touchdown_m, st.sp[gait[(k + kFeet - 1) % kFeet] - 1].margin_m);
  }
  out.feasible = ok;
  return out;
}

CycleMotion choose_lift_slides(const Kinematics& kin, const std::array<Vec2, kFeet>& initial_feet,
                               const GaitSequence& gait, const CycleMotion& motion, double target_m,
                               double max_slide_m, std::array<double, kFeet>* margins_m) {
  const RobotDescription& d = kin.description();
  CycleMotion out = motion;
  out.lift_slide_m = {};
  std::array<Vec2, kFeet> feet = initial_feet;
  for (int k = 0; k < kFeet; ++k) {
    if (k > 0) feet[gait[k - 1] - 1] = motion.land(feet[gait[k - 1] - 1]);
    const int leg = gait[k] - 1;
    const std::array<Eigen::Vector3d, kLegCount> target = on_floor(feet, d.rod.foot_radius_m);
    const IkResult tp = kin.solve_stance(target);
    double best = tp.report.converged ? stability(d, tp).sp[leg].margin_m : -std::numeric_limits<double>::infinity();
    Vec2 best_slide{0.0, 0.0};
    if (tp.report.converged && best < target_m) {
      // Shortest first: the first length that reaches the target wins; ties in margin go to
      // the lower direction index, so the choice is deterministic.
      bool reached = false;
      for (int mm = 1; !reached && mm <= static_cast<int>(std::floor(max_slide_m * 1e3 + 1e-9)); ++mm) {
        for (int a = 0; a < 24; ++a) {
          const double ang = a * kPi / 12.0, len = mm * 1e-3;
          const Eigen::Vector3d p = target[leg] + Eigen::Vector3d(len * std::cos(ang), len * std::sin(ang), 0.0);
          const IkResult r = kin.solve_step(tp, leg, p, &tp);
          if (!r.report.converged || !r.assembly_ok || !r.within_limits() || !self_clearance(d, r.legs).ok) continue;
          const double m = stability(d, r).sp[leg].margin_m;
          if (m > best + 1e-12) {
            best = m;
            best_slide = {len * std::cos(ang), len * std::sin(ang)};
          }
        }
        reached = best >= target_m;
      }
    }
    out.lift_slide_m[leg] = best_slide;
    if (margins_m) (*margins_m)[leg] = best;
  }
  return out;
}

namespace {

struct RefineEval {
  double score = -std::numeric_limits<double>::infinity();
  bool feasible = false;
};

// Objective of refine_spin: the worst margin over the cycle when it is feasible with the slacks,
// otherwise a negative penalty ordered so the search climbs toward feasibility (stances that
// solve, then limits, then the whole path).
RefineEval refine_objective(const Kinematics& kin, const std::array<Vec2, kFeet>& feet, const GaitSequence& gait,
                            const CycleMotion& motion, const SpinRefineOptions& ro, const PathOptions& base) {
  const RobotDescription& d = kin.description();
  const TransitionMargins tm = transition_margins(kin, feet, gait, motion);
  if (!std::isfinite(tm.lift_m)) return {-100.0, false};
  if (!tm.feasible) return {-10.0 - tm.limit_excess_rad, false};
  if (ro.objective == SpinObjective::lift) return {tm.lift_m, true};
  if (ro.objective == SpinObjective::transitions) return {std::min(tm.lift_m, tm.touchdown_m), true};
  PathOptions o = base;
  o.samples_per_part = ro.samples_per_part;
  const PathResult p = evaluate_cycle(kin, feet, gait, motion, o);
  double v = 0.0;
  if (p.samples.size() != static_cast<size_t>(1 + 4 * 3 * ro.samples_per_part)) v += 1.0;  // IK failed
  for (const PathSample& s : p.samples) {
    for (int j = 0; j < kServoCount; ++j) {
      const ServoDescription& sv = d.servos[j];
      v = std::max({v, s.q_rad[j] - (sv.max_angle_rad - ro.limit_slack_rad), (sv.min_angle_rad + ro.limit_slack_rad) - s.q_rad[j]});
    }
    if (s.margin_m < 0 && !s.tipping) v = std::max(v, -s.margin_m);  // across an outer edge
  }
  const double want_clearance = d.min_clearance_m + ro.clearance_slack_m;
  if (p.min_clearance_m < want_clearance) v += 10.0 * (want_clearance - p.min_clearance_m);
  if (p.max_stance_drift_m > o.stance_tolerance_m) v += 1.0;
  if (v > 0 || !p.feasible) return {-1.0 - v, false};
  if (ro.objective == SpinObjective::liftoff) return {tm.lift_m, true};
  return {std::min({p.min_margin_m, tm.lift_m, tm.touchdown_m}), true};
}

}  // namespace

SpinRefinement refine_spin(const Kinematics& kin, const std::array<Vec2, kFeet>& home, const GaitSequence& gait,
                           double beta_rad, const SpinRefineOptions& ro, const PathOptions& opt, int threads,
                           double lift_height_m) {
  if (ro.starts < 1) throw std::invalid_argument("refine_spin: starts must be >= 1");
  if (!(ro.final_step_m > 0 && ro.initial_step_m >= ro.final_step_m))
    throw std::invalid_argument("refine_spin: need 0 < final_step_m <= initial_step_m");
  constexpr int kDims = 8;  // feet 2-4 (x, y), centre (x, y)
  struct Slot {
    std::array<double, kDims> x{};
    RefineEval f;
    uint64_t evals = 0;
  };
  std::vector<Slot> slots(ro.starts);
  const RobotDescription& d = kin.description();
  // False when the TP0 stance does not solve (only possible with centre_on_body).
  const auto unpack = [&](const std::array<double, kDims>& x, std::array<Vec2, kFeet>* feet, CycleMotion* m) {
    *feet = {home[0], Vec2{x[0], x[1]}, Vec2{x[2], x[3]}, Vec2{x[4], x[5]}};
    m->spin = true;
    m->beta_rad = beta_rad;
    m->centre_m = {x[6], x[7]};
    m->lift_height_m = lift_height_m;
    if (!ro.centre_on_body) return true;
    const std::array<Eigen::Vector3d, kLegCount> target = on_floor(*feet, d.rod.foot_radius_m);
    const IkResult r = kin.solve_stance(target);
    if (!r.report.converged || !r.assembly_ok) return false;
    m->centre_m = body_floor_point(r, ro.centre_offset_m);
    return true;
  };
  parallel_for(slots.size(), threads, [&](size_t i) {
    // Start i draws from its own stream: the result does not depend on which thread ran it.
    uint64_t state = ro.seed * 0x9E3779B97F4A7C15ull + i * 0xD1B54A32D192ED03ull + 1;
    const auto uniform = [&state] {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      return static_cast<double>(state >> 11) / 9007199254740992.0;  // [0, 1)
    };
    Slot& s = slots[i];
    for (int f = 1; f < kFeet; ++f) {
      s.x[2 * (f - 1)] = home[f].x + (uniform() - 0.5) * ro.feet_spread_m;
      s.x[2 * (f - 1) + 1] = home[f].y + (uniform() - 0.5) * ro.feet_spread_m;
    }
    s.x[6] = (uniform() - 0.5) * ro.centre_spread_m;
    s.x[7] = (uniform() - 0.5) * ro.centre_spread_m;
    std::array<Vec2, kFeet> feet;
    CycleMotion m;
    const auto eval = [&](const std::array<double, kDims>& x) {
      ++s.evals;
      if (!unpack(x, &feet, &m)) return RefineEval{-100.0, false};
      return refine_objective(kin, feet, gait, m, ro, opt);
    };
    s.f = eval(s.x);
    for (double h = ro.initial_step_m; h >= ro.final_step_m;) {
      bool improved = false;
      for (int dim = 0; dim < (ro.centre_on_body ? kDims - 2 : kDims); ++dim)
        for (double sign : {1.0, -1.0}) {
          std::array<double, kDims> y = s.x;
          y[dim] += sign * h;
          const RefineEval fy = eval(y);
          if (fy.score > s.f.score) {
            s.f = fy;
            s.x = y;
            improved = true;
          }
        }
      if (!improved) h *= 0.5;
    }
  });
  SpinRefinement out;
  for (const Slot& s : slots) out.evaluations += s.evals;
  // Every feasible optimum simulated in full (robustness when ranked by it), then ordered: by the
  // objective (nominal) or by ranks_before (robust); ties go to the lower start.
  std::vector<SpinCandidate> cand(slots.size());
  parallel_for(slots.size(), threads, [&](size_t i) {
    if (!slots[i].f.feasible) return;
    std::array<Vec2, kFeet> f;
    CycleMotion mo;
    unpack(slots[i].x, &f, &mo);
    SpinCandidate& c = cand[i];
    c.path = evaluate_cycle(kin, f, gait, mo, opt);
    c.path.initial = static_cast<uint32_t>(i);
    if (ro.pick == PathRanking::robust && c.path.feasible)
      c.path.robustness = evaluate_robustness(kin, c.path, opt.robustness);
    const TransitionMargins tm = transition_margins(kin, f, gait, mo);
    c.path.transition_margin_m = static_cast<float>(tm.lift_m);
    c.worst_margin_m = slots[i].f.score;
    c.touchdown_margin_m = tm.touchdown_m;
  });
  std::vector<size_t> order;
  for (size_t i = 0; i < slots.size(); ++i)
    if (slots[i].f.feasible && (ro.pick == PathRanking::nominal || cand[i].path.feasible)) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (ro.pick == PathRanking::robust) return ranks_before(cand[a].path, cand[b].path, PathRanking::robust);
    return slots[a].f.score > slots[b].f.score;
  });
  for (size_t i : order) out.candidates.push_back(std::move(cand[i]));
  out.found = !out.candidates.empty();
  if (out.found) {
    out.best = out.candidates.front().path;
    out.worst_margin_m = out.candidates.front().worst_margin_m;
    out.touchdown_margin_m = out.candidates.front().touchdown_margin_m;
    return out;
  }
  // No feasible optimum: the best-scoring start, for its failure.
  size_t best = 0;
  for (size_t i = 0; i < slots.size(); ++i)
    if (slots[i].f.score > slots[best].f.score) best = i;
  std::array<Vec2, kFeet> feet;
  CycleMotion m;
  unpack(slots[best].x, &feet, &m);
  out.worst_margin_m = slots[best].f.score;
  out.best = evaluate_cycle(kin, feet, gait, m, opt);
  const TransitionMargins tm = transition_margins(kin, feet, gait, m);
  out.best.transition_margin_m = static_cast<float>(tm.lift_m);
  out.touchdown_margin_m = tm.touchdown_m;
  return out;
}

std::vector<PathResult> evaluate_paths(const Kinematics& kin, const ConfigTable& t, const GaitSequence& gait,
                                       const StepVector& a, int k, const PathOptions& opt, int threads,
                                       double lift_height_m) {
  const std::vector<Candidate> cands = best_candidates(t, gait, a, k);
  CycleMotion motion;
  motion.step_m = {a.mx * t.id.grid.spacing_m, a.my * t.id.grid.spacing_m};
  motion.lift_height_m = lift_height_m;
  std::vector<PathResult> out(cands.size());
  parallel_for(cands.size(), threads, [&](size_t i) {
    const GridDefinition& g = t.id.grid;
    out[i] = evaluate_cycle(kin, g.feet_xy_m(grid_coords(cands[i].initial, g.n)), gait, motion, opt);
    out[i].initial = cands[i].initial;
    out[i].transition_margin_m = cands[i].margin_m;
  });
  rank_paths(kin, opt, threads, &out);
  return out;
}

}  // namespace crawl6::gait::search
