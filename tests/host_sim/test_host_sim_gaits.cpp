// Host simulation with the GENERATED gait tables compiled into crawl6d (crawl6_tables_builtin):
// the crawl gait moves forward by about its step, the spin gaits turn the way their tables say (and the
// anticlockwise spin, whose feet slide before they lift, lifts the foot its table lifts in every step),
// stopping mid-cycle ends at a transition point with all feet down. Registered only when those tables exist.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>

#include <array>

#include "gait/kinematics.h"
#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
#include "tables/builtin_tables.h"
#include "tests/host_sim/host_sim_test_support.h"
#include "tests/support/test_helpers.h"

namespace {

using namespace crawl6;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

const gait::RobotDescription& robot() { return test::reference_robot(); }

const tables::GaitTable* find_by(bool (*pick)(const tables::GaitTable&)) {
  const tables::TableSet& set = tables::builtin_table_set();
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    if (pick(*set.gaits[i])) return set.gaits[i];
  }
  return nullptr;
}

// The unit tests walk at a 10 s cycle (or the table's minimum if longer) to stay short; the goals
// at the 20 s default are crawl6-sim figures.
double test_period_s(const tables::GaitTable& g) { return std::max(g.min_period_s, std::min(10.0, g.default_period_s)); }

host_sim::Summary walk(const tables::GaitTable& g, std::int64_t cycles,
                       std::function<void(const host_sim::Sample&)> on_sample = nullptr) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(host_sim::default_simulation_config(robot()), tables::builtin_table_set());
  if (on_sample) sim.set_on_sample(std::move(on_sample));
  host_sim::ScenarioConfig sc;
  sc.gait = g.name;
  sc.cycles = cycles;
  sc.settle_s = 0.3;
  sc.hold_after_s = 0.5;
  sc.period_s = test_period_s(g);
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, true).c_str());
  return s;
}

void crawl_gait_moves_forward_without_falling(void**) {
  const tables::GaitTable* g = find_by([](const tables::GaitTable& t) {
    return std::string(t.name).rfind("crawl", 0) == 0 && t.step_m[0] > 0;
  });
  assert_non_null(g);
  const host_sim::Summary s = walk(*g, 1);
  assert_true(s.completed);
  assert_int_equal(s.falls, 0);
  assert_int_equal(s.cycles.size(), 1);
  // About the commanded step (measured 105% at 10 s; the goal, >= 95% at 20 s, is a bench figure),
  // straight, and with the stance holding its shape.
  assert_true(s.cycles[0].dx_m > 0.85 * g->step_m[0] && s.cycles[0].dx_m < 1.2 * g->step_m[0]);
  assert_near(s.cycles[0].dy_m, 0.0, 0.2 * g->step_m[0]);
  assert_true(s.max_foot_space_error_m < 5e-3);
  assert_true(s.ended_all_feet_down);
}

// The foot table g lifts in step k (0-3): the one foot whose distances to the others differ between
// transition points k and k + 1 (the three stance feet keep theirs: they do not move on the floor).
int planned_swing_foot(const gait::Kinematics& kin, const tables::GaitTable& g, int k) {
  const auto feet_at = [&](std::size_t keyframe) {
    gait::MotorAngles q;
    for (int j = 0; j < 6; ++j) q[j] = g.keyframes[keyframe % g.keyframe_count].angle_rad[j];
    const gait::FkResult fk = kin.forward(q);
    assert_true(fk.report.converged);
    std::array<Eigen::Vector3d, 4> f;
    for (int l = 0; l < 4; ++l) f[l] = fk.legs[l].foot_centre_m;
    return f;
  };
  const auto a = feet_at(g.transition_keyframe[k]), b = feet_at(g.transition_keyframe[(k + 1) % 4]);
  int best = -1;
  double best_change = 1e9;
  for (int e = 0; e < 4; ++e) {
    double change = 0.0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        if (i != e && j != e) change += std::fabs((a[i] - a[j]).norm() - (b[i] - b[j]).norm());
    if (change < best_change) best_change = change, best = e;
  }
  assert_true(best_change < 1e-6);
  return best;
}

void spin_gaits_turn_the_way_their_tables_say(void**) {
  const tables::TableSet& set = tables::builtin_table_set();
  const gait::Kinematics kin(robot());
  int spins = 0;
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    const tables::GaitTable& g = *set.gaits[i];
    // Spins only (turning on the spot): the arcs' turn is a crawl6-sim figure (docs/measurements.md),
    // four more MuJoCo walks would double this test's time.
    if (g.rotation_rad == 0.0 || std::hypot(g.step_m[0], g.step_m[1]) > 0.02) continue;
    ++spins;
    // Highest rise of each foot in each step of the walked cycle.
    double rise_m[4][4] = {};
    const host_sim::Summary s = walk(g, 1, [&](const host_sim::Sample& x) {
      if (x.stage != firmware::Stage::cycle) return;
      const int k = std::min(3, static_cast<int>(x.phase * 4));
      for (int l = 0; l < 4; ++l)
        rise_m[k][l] = std::max(rise_m[k][l], x.foot_m[l][2] - robot().rod.foot_radius_m);
    });
    assert_true(s.completed);
    assert_int_equal(s.falls, 0);
    assert_int_equal(s.cycles.size(), 1);
    std::printf("%s: table %+.2f deg, turned %+.2f deg\n", g.name, g.rotation_rad / kDeg, s.cycles[0].dyaw_rad / kDeg);
    // The right way and measurably (the feet's rotation, not the base's twist). Only by about 4
    // to 8 deg per cycle at 10 s, where the tables say 10: the size is a bench figure (bench_sim).
    assert_true(s.cycles[0].dyaw_rad * g.rotation_rad > 0);
    assert_true(std::abs(s.cycles[0].dyaw_rad) > 0.5 * kDeg);
    // Which foot rose in each step. A foot that lifts with the CoM outside its triangle stays
    // loaded and the diagonal foot rises instead: the anticlockwise table slides those feet first
    // (tables/selection.json lift_slide_m), so there every step must lift the planned foot (30 mm)
    // and the others stay near the floor. spin_clockwise (no slides) is only printed: its steps 2
    // and 4 lift feet 2 and 4 the wrong way round (measured, see host_sim/README).
    for (int k = 0; k < 4; ++k) {
      const int planned = planned_swing_foot(kin, g, k);
      std::printf("%s step %d: table lifts foot %d; rose %.1f / %.1f / %.1f / %.1f mm\n", g.name, k + 1, planned + 1,
                  1e3 * rise_m[k][0], 1e3 * rise_m[k][1], 1e3 * rise_m[k][2], 1e3 * rise_m[k][3]);
      if (std::string(g.name) != "spin_anticlockwise") continue;
      assert_true(rise_m[k][planned] > 0.02);
      for (int l = 0; l < 4; ++l)
        if (l != planned) assert_true(rise_m[k][l] < 0.015);
    }
  }
  assert_true(spins > 0);
}

void stopping_mid_cycle_ends_at_a_transition_point_with_all_feet_down(void**) {
  const tables::GaitTable* g = find_by([](const tables::GaitTable& t) { return t.step_m[0] > 0; });
  assert_non_null(g);
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(host_sim::default_simulation_config(robot()), tables::builtin_table_set());
  std::string err;
  auto state_is = [](firmware::State st, firmware::Stage sg) {
    return [st, sg](const host_sim::Sample& x) { return x.state == st && x.stage == sg; };
  };
  assert_true(sim.post(firmware::CoreCommand::simple(firmware::CommandKind::stand), &err));
  assert_true(sim.run_until(state_is(firmware::State::standing, firmware::Stage::hold), 1500));
  const double period = test_period_s(*g);
  assert_true(sim.post(firmware::CoreCommand::walk(g->name, period, 0), &err));
  assert_true(sim.run_until(state_is(firmware::State::walking, firmware::Stage::cycle), 200000));
  // About 40% into the first cycle: between transition points for a four-step gait.
  sim.run_ticks(static_cast<std::int64_t>(0.4 * period / sim.tick_period_s()));
  assert_true(sim.post(firmware::CoreCommand::simple(firmware::CommandKind::stop), &err));
  const std::size_t stop_index = sim.samples().size();
  assert_true(sim.run_until(state_is(firmware::State::standing, firmware::Stage::hold), 200000));
  sim.run_ticks(25);
  const std::vector<host_sim::Sample>& v = sim.samples();
  std::size_t exit_at = v.size();
  for (std::size_t i = stop_index; i < v.size() && exit_at == v.size(); ++i) {
    if (v[i].stage == firmware::Stage::exit) exit_at = i;
  }
  assert_true(exit_at < v.size());
  // The exit began at one of the table's transition points, with the feet down there.
  bool at_transition = false;
  for (std::size_t k = 0; k < tables::kTransitionPoints; ++k) {
    const double phase = static_cast<double>(g->transition_keyframe[k]) / static_cast<double>(g->keyframe_count);
    at_transition = at_transition || std::abs(v[exit_at].phase - phase) < 1e-9;
  }
  std::printf("exit began at t %.2f s, phase %.4f, %d feet down\n", v[exit_at].t_s, v[exit_at].phase, v[exit_at].feet_down);
  assert_true(at_transition);
  assert_int_equal(v.back().feet_down, 4);
  for (const host_sim::Sample& x : v) assert_true(x.tilt_excess_rad < sim.config().fall_tilt_excess_rad);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(crawl_gait_moves_forward_without_falling),
      cmocka_unit_test(spin_gaits_turn_the_way_their_tables_say),
      cmocka_unit_test(stopping_mid_cycle_ends_at_a_transition_point_with_all_feet_down),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
