// Direct gait-to-gait switches: from each transition point of one gait to the nearest (fewest
// foot moves) transition point of another, planned off the grid like the spins' entries.
#include <cmath>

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

// Moves of the way through the stand pose from g's transition point k (its exit), or a large
// number where it has none.
std::size_t stand_moves(const GaitSpec& g, int k) { return g.routes[k].empty() ? 1000 : g.routes[k].size(); }

std::size_t entry_moves(const GaitSpec& g) {
  std::size_t best = 1000;
  for (const Route& r : g.routes)
    if (!r.empty()) best = std::min(best, r.size());
  return best;
}

}  // namespace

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
                                      std::vector<std::string>* notes) {
  const int m = opt.dense_samples_per_part / 2;
  std::vector<SwitchSpec> out;
  for (const GaitSpec& a : sel.gaits) {
    for (const GaitSpec& b : sel.gaits) {
      if (&a == &b) continue;
      for (int i = 0; i < 4; ++i) {
        const auto from = transition_layout(a, i);
        SwitchSpec best;
        std::size_t best_moves = stand_moves(a, i) + entry_moves(b);  // beat the way through stand
        bool found = false;
        for (int j = 0; j < 4; ++j) {
          const auto to = transition_layout(b, j);
          if (rigid_mismatch_m(from, to) < 1e-9) {  // the same stance: no move at all
            best = {a.name, b.name, i, j, {}};
            found = true;
            break;
          }
          std::string why;
          const Route r = direct_route(kin, from, to, a.lift_height_m, m, opt.route_edge_margin_m,
                                       opt.min_sequence_margin_m, &why, opt.route_edge_margin_m);
          if (r.empty() || r.size() >= best_moves) continue;
          best_moves = r.size();
          best = {a.name, b.name, i, j, r};
          found = true;
        }
        if (found) {
          out.push_back(best);
        } else if (notes) {
          notes->push_back(a.name + " TP" + std::to_string(i) + " -> " + b.name +
                           ": no direct switch shorter than through the stand pose");
        }
      }
    }
  }
  return out;
}

}  // namespace crawl6::tools::tablegen
