// Drive mapping: nearest drive gait in the normalised (v, w) plane, with the heading trim.
#include "firmware/drive.h"

#include <algorithm>
#include <cmath>

namespace crawl6::firmware {

namespace {

double largest_forward_step_m(const tables::TableSet& set) {
  double m = 0.0;
  for (std::size_t i = 0; i < set.gait_count; ++i) m = std::max(m, std::fabs(set.gaits[i]->step_m[0]));
  return m;
}

bool is_drive(const tables::GaitTable& g, double largest_step_m) {
  const double lateral = std::fabs(g.step_m[1]);
  return !(lateral > std::fabs(g.step_m[0]) && lateral > 0.25 * largest_step_m);
}

}  // namespace

bool is_drive_gait(const tables::TableSet& set, std::size_t gait) {
  return gait < set.gait_count && is_drive(*set.gaits[gait], largest_forward_step_m(set));
}

DriveAxes drive_axes(const tables::TableSet& set) {
  DriveAxes a;
  const double largest = largest_forward_step_m(set);
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    const tables::GaitTable& g = *set.gaits[i];
    if (!is_drive(g, largest)) continue;
    a.max_speed_m_s = std::max(a.max_speed_m_s, std::fabs(g.step_m[0]) / g.default_period_s);
    a.max_turn_rad_s = std::max(a.max_turn_rad_s, std::fabs(g.rotation_rad) / g.default_period_s);
  }
  return a;
}

DrivePoint drive_point(const tables::TableSet& set, std::size_t gait, const DriveAxes& axes) {
  const tables::GaitTable& g = *set.gaits[gait];
  DrivePoint p;
  if (axes.max_speed_m_s > 0) p.v = g.step_m[0] / g.default_period_s / axes.max_speed_m_s;
  if (axes.max_turn_rad_s > 0) p.w = g.rotation_rad / g.default_period_s / axes.max_turn_rad_s;
  return p;
}

DriveChoice choose_drive_gait(const tables::TableSet& set, double v_frac, double w_frac, double trim_rad_per_cycle) {
  DriveChoice c;
  if (v_frac == 0.0 && w_frac == 0.0) return c;
  const DriveAxes axes = drive_axes(set);
  const double largest = largest_forward_step_m(set);
  const double edge = std::max(std::fabs(v_frac), std::fabs(w_frac));
  const double v = v_frac / edge, w = w_frac / edge;
  double best = INFINITY;
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    if (!is_drive(*set.gaits[i], largest)) continue;
    const DrivePoint p = drive_point(set, i, axes);
    const double d = std::hypot(p.v - v, p.w - w);
    if (d < best) {
      best = d;
      c.gait = static_cast<int>(i);
    }
  }
  c.untrimmed_gait = c.gait;
  if (c.gait < 0 || w_frac != 0.0 || v_frac == 0.0 || trim_rad_per_cycle == 0.0) return c;
  c.trim_applied = true;
  const tables::GaitTable& straight = *set.gaits[c.gait];
  double best_miss = std::fabs(straight.rotation_rad - trim_rad_per_cycle);
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    const tables::GaitTable& g = *set.gaits[i];
    if (!is_drive(g, largest) || static_cast<int>(i) == c.untrimmed_gait) continue;
    const bool same_way = (g.step_m[0] > 0) == (v_frac > 0) && g.step_m[0] != 0.0;
    if (!same_way || std::fabs(g.step_m[0]) < 0.5 * std::fabs(straight.step_m[0])) continue;
    const double miss = std::fabs(g.rotation_rad - trim_rad_per_cycle);
    if (miss < best_miss) {
      best_miss = miss;
      c.gait = static_cast<int>(i);
    }
  }
  return c;
}

double drive_period_s(const tables::GaitTable& g, double v_frac, double w_frac) {
  const double pace = std::min(1.0, std::max(std::fabs(v_frac), std::fabs(w_frac)));
  if (pace == 0.0) return g.default_period_s;
  return std::clamp(g.default_period_s / pace, g.min_period_s, g.max_period_s);
}

}  // namespace crawl6::firmware
