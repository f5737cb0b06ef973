// Routes and switches chosen by time: the route choice beats the fewest-moves planner where that
// one is slow; every committed route is stable move by move and lets a stop stand within 8 s of its
// transition point; every committed switch is stable and quicker than the way through the stand
// pose, and replanning two gaits' switches on one thread gives the committed ones.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gait/kinematics.h"
#include "gait/statics.h"
#include "tests/gait/gait_test_support.h"
#include "tests/support/source_tree.h"
#include "tests/support/test_helpers.h"
#include "tools/tablegen/route_check.h"
#include "tools/tablegen/tablegen.h"

namespace tg = crawl6::tools::tablegen;
namespace search = crawl6::gait::search;

namespace {

// The stop goal of the drive work: standing <= 8 s after the transition point.
constexpr double kExitGoalS = 8.0;

struct Fixture {
  const crawl6::gait::RobotDescription& d = crawl6::gait::test::reference();
  crawl6::gait::Kinematics kin{d};
  tg::Selection sel = tg::selection_from_json(crawl6::test::slurp(crawl6::test::source_dir() + "/tables/selection.json"),
                                              "tables/selection.json");
  tg::GenerateOptions opt;
  crawl6::gait::IkResult home = tg::stance_of(kin, sel.home_feet_m, "home");
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

const tg::GaitSpec& gait_named(const std::string& name) {
  for (const tg::GaitSpec& g : fixture().sel.gaits)
    if (g.name == name) return g;
  fail_msg("no gait %s in tables/selection.json", name.c_str());
  throw 0;
}

// SP margin of `foot` (1..4) in the stance of `feet`.
double margin_of(const std::array<search::Vec2, 4>& feet, int foot) {
  Fixture& f = fixture();
  const crawl6::gait::IkResult r = tg::stance_of(f.kin, feet, "stance");
  return crawl6::gait::stability(f.d, r).sp[foot - 1].margin_m;
}

// Each move lifts with its foot's CoM margin >= the routes' edge margin (at home >= -slack: the
// CoM lies on both diagonals there), lands with it too, the replay is feasible with the CoM never
// outside at the gait's swing height, and the route ends on `target` (up to a rigid move: same motor angles).
void assert_route_stable(const tg::Route& r, const std::array<search::Vec2, 4>& target, double lift_m,
                         const std::string& what) {
  Fixture& f = fixture();
  std::array<search::Vec2, 4> feet = f.sel.home_feet_m;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double lift = margin_of(feet, r[k].foot);
    if (lift < (k == 0 ? -tg::kHomeSlackM : f.opt.route_edge_margin_m - 1e-9))
      fail_msg("%s: move %zu (foot %d) lifts with margin %.6f m", what.c_str(), k + 1, r[k].foot, lift);
    feet[r[k].foot - 1] = r[k].to_m;
    const double land = margin_of(feet, r[k].foot);
    if (land < f.opt.route_edge_margin_m - 1e-9)
      fail_msg("%s: move %zu (foot %d) lands with margin %.6f m", what.c_str(), k + 1, r[k].foot, land);
  }
  std::string why;
  const tg::GeneratedSequence s = tg::play_route(f.kin, f.home, r, lift_m, 20, f.opt.min_sequence_margin_m, &why);
  if (s.poses.empty()) fail_msg("%s: replay fails: %s", what.c_str(), why.c_str());
  assert_true(s.min_margin_m >= f.opt.min_sequence_margin_m - 1e-9);
  const crawl6::gait::IkResult want = tg::stance_of(f.kin, target, what);
  for (int j = 0; j < 6; ++j) assert_near(s.poses.back()[j], want.q_rad[j], 1e-7);
}

// Paced seconds of `r` played from `start`; fails naming `what` when the replay does.
double paced_s(const crawl6::gait::IkResult& start, const tg::Route& r, double lift_m, const std::string& what) {
  Fixture& f = fixture();
  std::string why;
  const double s = tg::paced_duration_s(f.kin, start, r, lift_m, f.opt, &why);
  if (s < 0) fail_msg("%s: %s", what.c_str(), why.c_str());
  return s;
}

// An entry route's (from home).
double seconds(const tg::Route& r, double lift_m, const std::string& what) { return paced_s(fixture().home, r, lift_m, what); }

// spin_clockwise is off the grid; the fewest-moves planner (its routes before) reaches its
// transition point 1 only by a 9 s exit. The route choice, off the grid, finds one to every
// transition point, each stable and no longer in time than the fewest-moves one, TP1's shorter by
// more than a second and within the goal.
void the_route_choice_beats_the_fewest_moves_planner_in_time(void**) {
  Fixture& f = fixture();
  tg::GaitSpec g = gait_named("spin_clockwise");
  g.routes = {};
  std::vector<std::string> notes;
  tg::plan_routes(f.kin, nullptr, f.sel.home_feet_m, f.opt, &g, &notes);
  for (const std::string& n : notes) print_message("note: %s\n", n.c_str());
  const int m = f.opt.dense_samples_per_part / 2;
  for (int k = 0; k < 4; ++k) {
    const std::string what = "spin_clockwise TP" + std::to_string(k);
    const auto target = tg::transition_layout(g, k);
    std::string why;
    const tg::Route fewest = tg::direct_route(f.kin, f.sel.home_feet_m, target, g.lift_height_m, m,
                                              f.opt.route_edge_margin_m, f.opt.min_sequence_margin_m, &why);
    if (fewest.empty()) fail_msg("%s: direct_route: %s", what.c_str(), why.c_str());
    if (g.routes[k].empty()) fail_msg("%s: no route", what.c_str());
    assert_route_stable(g.routes[k], target, g.lift_height_m, what);
    const double fewest_s = seconds(fewest, g.lift_height_m, what), chosen_s = seconds(g.routes[k], g.lift_height_m, what);
    print_message("%s: fewest moves %zu moves %.2f s, chosen %zu moves %.2f s\n", what.c_str(), fewest.size(), fewest_s,
                  g.routes[k].size(), chosen_s);
    assert_true(chosen_s <= fewest_s + 1e-9);
    if (k == 1) {
      assert_true(fewest_s > 8.5);
      assert_true(chosen_s < fewest_s - 1.0);
      assert_true(chosen_s <= kExitGoalS);
    }
  }
}

// The committed routes: one to every transition point of every gait, each stable move by move, and
// each exit (the route played back) within the goal at the sequences' pace.
void every_committed_route_is_stable_and_exits_within_the_goal(void**) {
  Fixture& f = fixture();
  double worst_s = 0;
  std::string worst;
  for (const tg::GaitSpec& g : f.sel.gaits)
    for (int k = 0; k < 4; ++k) {
      const std::string what = g.name + " TP" + std::to_string(k);
      if (g.routes[k].empty()) fail_msg("%s has no route (no exit)", what.c_str());
      assert_route_stable(g.routes[k], tg::transition_layout(g, k), g.lift_height_m, what);
      const double s = seconds(g.routes[k], g.lift_height_m, what);
      if (s > kExitGoalS) fail_msg("%s: exit %.2f s (%zu moves) > %.2f s", what.c_str(), s, g.routes[k].size(), kExitGoalS);
      if (s > worst_s) {
        worst_s = s;
        worst = what;
      }
    }
  print_message("longest exit: %s, %.2f s\n", worst.c_str(), worst_s);
}

// The way through the stand pose: the exit at the switch's transition point and the quickest entry.
double stand_way_s(const tg::GaitSpec& a, int tp, const tg::GaitSpec& b) {
  double entry_s = 1e300;
  for (int k = 0; k < 4; ++k)
    if (!b.routes[k].empty()) entry_s = std::min(entry_s, seconds(b.routes[k], b.lift_height_m, b.name + " entry"));
  if (a.routes[tp].empty()) return 1e300;
  return seconds(a.routes[tp], a.lift_height_m, a.name + " exit") + entry_s;
}

void every_committed_switch_is_stable_and_quicker_than_the_stand_way(void**) {
  Fixture& f = fixture();
  assert_true(f.sel.switches.size() > 100);
  double worst_s = 0, sum_gain_s = 0;
  std::string worst;
  for (const tg::SwitchSpec& w : f.sel.switches) {
    const tg::GaitSpec& a = gait_named(w.from);
    const tg::GaitSpec& b = gait_named(w.to);
    const std::string what = w.from + " TP" + std::to_string(w.from_tp) + " -> " + w.to + " TP" + std::to_string(w.to_tp);
    const auto from = tg::transition_layout(a, w.from_tp);
    std::string why;
    if (!tg::edges_hold(f.kin, from, w.route, f.opt.route_edge_margin_m, f.opt.route_edge_margin_m, &why))
      fail_msg("%s: %s", what.c_str(), why.c_str());
    const crawl6::gait::IkResult start = tg::stance_of(f.kin, from, what);
    const double s = w.route.empty() ? 0.0 : paced_s(start, w.route, a.lift_height_m, what);
    const double stand_s = stand_way_s(a, w.from_tp, b);
    if (!(s < stand_s)) fail_msg("%s: %.2f s, not quicker than the stand way's %.2f s", what.c_str(), s, stand_s);
    sum_gain_s += stand_s - s;
    if (s > worst_s) {
      worst_s = s;
      worst = what;
    }
  }
  print_message("%zu switches; longest %s %.2f s; mean gain over the stand way %.2f s\n", f.sel.switches.size(),
                worst.c_str(), worst_s, sum_gain_s / static_cast<double>(f.sel.switches.size()));
}

// The two crabs: all eight of their switches are direct, though each needs several moves.
void one_thread_replans_the_committed_switches(void**) {
  Fixture& f = fixture();
  tg::Selection two = f.sel;
  two.gaits = {gait_named("crab_left"), gait_named("crab_right")};
  two.switches.clear();
  std::vector<std::string> notes;
  const std::vector<tg::SwitchSpec> got = tg::plan_switches(f.kin, two, f.opt, &notes, 1);
  std::vector<const tg::SwitchSpec*> want;
  for (const tg::SwitchSpec& w : f.sel.switches)
    if ((w.from == "crab_left" && w.to == "crab_right") || (w.from == "crab_right" && w.to == "crab_left"))
      want.push_back(&w);
  print_message("%zu switches between the crabs (%zu notes)\n", got.size(), notes.size());
  assert_int_equal(got.size(), want.size());
  assert_int_equal(got.size(), 8);
  for (std::size_t k = 0; k < got.size(); ++k) {
    assert_string_equal(got[k].from.c_str(), want[k]->from.c_str());
    assert_string_equal(got[k].to.c_str(), want[k]->to.c_str());
    assert_int_equal(got[k].from_tp, want[k]->from_tp);
    assert_int_equal(got[k].to_tp, want[k]->to_tp);
    assert_int_equal(got[k].route.size(), want[k]->route.size());
    for (std::size_t i = 0; i < got[k].route.size(); ++i) {
      assert_int_equal(got[k].route[i].foot, want[k]->route[i].foot);
      assert_true(std::fabs(got[k].route[i].to_m.x - want[k]->route[i].to_m.x) < 1e-9);
      assert_true(std::fabs(got[k].route[i].to_m.y - want[k]->route[i].to_m.y) < 1e-9);
    }
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_route_choice_beats_the_fewest_moves_planner_in_time),
      cmocka_unit_test(every_committed_route_is_stable_and_exits_within_the_goal),
      cmocka_unit_test(every_committed_switch_is_stable_and_quicker_than_the_stand_way),
      cmocka_unit_test(one_thread_replans_the_committed_switches),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
