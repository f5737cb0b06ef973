// Direct gait-to-gait switches: from each transition point of one gait to the transition point of
// another that it reaches quickest, planned off the grid like the spins' entries.
#include <cmath>
#include <mutex>

#include "gait/search/path_eval.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

namespace {

// Largest foot distance between two layouts after the least-squares rigid fit of b onto a: 0 when
// the stances are the same up to a rigid move (the motor angles then agree).
double rigid_mismatch_m(const std::array<search::Vec2, 4>& a, const std::array<search::Vec2, 4>& b) {
  const std::array<search::Vec2, 4> fit = rigid_fit(a, b);
  double worst = 0;
  for (int f = 0; f < 4; ++f) worst = std::fmax(worst, std::hypot(fit[f].x - a[f].x, fit[f].y - a[f].y));
  return worst;
}

}  // namespace

std::array<double, 4> route_seconds(const gait::Kinematics& kin, const gait::IkResult& home, const GaitSpec& g,
                                    const GenerateOptions& opt) {
  std::array<double, 4> out;
  for (int k = 0; k < 4; ++k) {
    std::string why;
    const double s = g.routes[k].empty() ? -1 : paced_duration_s(kin, home, g.routes[k], g.lift_height_m, opt, &why);
    out[k] = s < 0 ? kNoRouteS : s;
  }
  return out;
}

std::array<search::Vec2, search::kFeet> transition_layout(const GaitSpec& g, int k) {
  const search::CycleMotion motion = motion_of(g);
  std::array<search::Vec2, 4> feet = g.initial_feet_m;
  for (int s = 0; s < k; ++s) {
    const int leg = g.sequence[s] - 1;
    feet[leg] = motion.land(feet[leg]);
  }
  return feet;
}

std::vector<SwitchSpec> plan_switches(const gait::Kinematics& kin, const Selection& sel, const GenerateOptions& opt,
                                      std::vector<std::string>* notes, int threads, const Progress& progress) {
  const int m = opt.dense_samples_per_part / 2;
  const std::size_t n = sel.gaits.size();
  const gait::IkResult home = stance_of(kin, sel.home_feet_m, "home_feet_m");
  std::vector<std::array<double, 4>> stand_s(n);
  std::vector<double> entry_s(n, kNoRouteS);
  for (std::size_t g = 0; g < n; ++g) {
    stand_s[g] = route_seconds(kin, home, sel.gaits[g], opt);
    for (double s : stand_s[g]) entry_s[g] = std::fmin(entry_s[g], s);
  }
  // One task per (from gait, its transition point, to gait), each written to its own slot, so
  // the result is the same for any thread count.
  struct Task {
    bool found = false;
    SwitchSpec best;
    std::string note;
  };
  std::vector<Task> tasks(n * 4 * n);
  const auto plan = [&](std::size_t t) {
    const std::size_t ai = t / (4 * n), bi = t % n;
    const int i = static_cast<int>(t / n % 4);
    if (ai == bi) return;
    const GaitSpec& a = sel.gaits[ai];
    const GaitSpec& b = sel.gaits[bi];
    const auto from = transition_layout(a, i);
    Task& out = tasks[t];
    const gait::IkResult start = stance_of(kin, from, a.name + " transition point " + std::to_string(i));
    // Beat the way through the stand pose: a's exit here, then b's quickest entry.
    double best_s = stand_s[ai][i] + entry_s[bi];
    for (int j = 0; j < 4; ++j) {
      const auto to = transition_layout(b, j);
      if (rigid_mismatch_m(from, to) < 1e-9) {  // the same stance: no move at all
        out.best = {a.name, b.name, i, j, {}};
        out.found = true;
        break;
      }
      std::string why;
      for (const bool timed : {false, true}) {
        const Route r = timed ? timed_switch_route(kin, from, to, a.lift_height_m, m, opt, &why, &sel.home_feet_m)
                              : direct_route(kin, from, to, a.lift_height_m, m, opt.route_edge_margin_m,
                                             opt.min_sequence_margin_m, &why, opt.route_edge_margin_m);
        if (r.empty()) continue;
        const double s = paced_duration_s(kin, start, r, a.lift_height_m, opt, &why);
        if (s < 0 || s >= best_s - 1e-9) continue;
        best_s = s;
        out.best = {a.name, b.name, i, j, r};
        out.found = true;
      }
    }
    if (!out.found)
      out.note = a.name + " TP" + std::to_string(i) + " -> " + b.name + ": no direct switch quicker than through the stand pose";
  };
  std::size_t done = 0;
  std::mutex progress_mutex;
  search::parallel_for(tasks.size(), threads, [&](std::size_t t) {
    plan(t);
    if (!progress) return;
    const std::lock_guard<std::mutex> lock(progress_mutex);
    progress("switches", ++done, tasks.size());
  });
  std::vector<SwitchSpec> out;
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    if (tasks[t].found) out.push_back(tasks[t].best);
    else if (notes && !tasks[t].note.empty()) notes->push_back(tasks[t].note);
  }
  return out;
}

}  // namespace crawl6::tools::tablegen
