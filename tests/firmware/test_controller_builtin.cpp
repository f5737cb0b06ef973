// The state machine on the gait tables crawl6d really links: wherever a stop, a SIGTERM park or
// a switch to another gait comes, it ends on a transition point that has an exit (every compiled
// gait has one at each transition point today; the check holds for tables that do not), and
// walking resumes from exactly the stand pose.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/controller.h"
#include "tables/builtin_tables.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using firmware::CoreCommand;
using firmware::CommandKind;
using firmware::Controller;
using firmware::Stage;
using firmware::State;

namespace {

// Coarse ticks and the gait's shortest period keep this fast under qemu; where a stop lands
// does not depend on the tick.
constexpr double kDt = 0.1;

const tables::TableSet& set() { return tables::builtin_table_set(); }

// Phases (0..1) of gait g's transition points.
double tp_phase(const tables::GaitTable& g, std::size_t k) {
  return static_cast<double>(g.transition_keyframe[k]) / static_cast<double>(g.keyframe_count);
}

// Phase distance walked forward from `from` to `to`.
double ahead(double from, double to) { return tables::wrap_phase(to - from + 1e-12) - 1e-12; }

// The transition point a stop at `phase` must end on: the first at or after it with an exit.
std::size_t expected_stop(const tables::GaitTable& g, double phase) {
  std::size_t best = 0;
  double best_d = 2;
  for (std::size_t k = 0; k < tables::kTransitionPoints; ++k) {
    if (g.exit[k] == nullptr) continue;
    const double d = ahead(phase, tp_phase(g, k));
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

// One controller for the runs that do not park (its constructor measures every sequence's
// rates, the slow part under qemu); each starts from off. A park is final: own controller.
Controller& shared_controller() {
  static Controller c{set(), firmware::ControllerConfig{}};
  return c;
}

struct Run {
  std::unique_ptr<Controller> own;
  Controller& c;
  char err[firmware::kErrorChars] = {};
  explicit Run(bool fresh = false)
      : own(fresh ? std::make_unique<Controller>(set(), firmware::ControllerConfig{}) : nullptr),
        c(fresh ? *own : shared_controller()) {
    ok(CoreCommand::simple(CommandKind::off));
  }
  void ok(const CoreCommand& cmd) {
    if (!c.apply(cmd, err, sizeof err)) fail_msg("%s: %s", firmware::to_string(cmd.kind), err);
  }
  template <typename P>
  bool until(P pred, int max_ticks) {
    for (int i = 0; i < max_ticks; ++i) {
      if (pred()) return true;
      c.step(kDt);
    }
    return pred();
  }
  // Standing, then walking gait gi in its cycle at phase >= `phase` (first tick past it).
  void walk_to(int gi, double phase) {
    ok(CoreCommand::simple(CommandKind::stand));
    assert_true(until([&] { return c.stage() == Stage::hold; }, 2000));
    const tables::GaitTable& g = *set().gaits[gi];
    if (!c.apply(CoreCommand::walk(g.name, g.min_period_s), err, sizeof err)) ok(CoreCommand::walk(g.name));
    assert_true(until([&] { return c.stage() == Stage::cycle; }, 20000));
    const double start = c.phase();
    assert_true(until([&] { return ahead(start, c.phase()) >= ahead(start, phase); }, 20000));
  }
};

// Every stop moment: just past each transition point and (halfway) half way to the next.
template <typename F>
void for_each_stop_moment(F f, bool halfway = true) {
  for (std::size_t gi = 0; gi < set().gait_count; ++gi) {
    const tables::GaitTable& g = *set().gaits[gi];
    for (std::size_t k = 0; k < tables::kTransitionPoints; ++k) {
      const double next = tp_phase(g, (k + 1) % tables::kTransitionPoints);
      f(static_cast<int>(gi), tables::wrap_phase(tp_phase(g, k) + 0.01));
      if (halfway) f(static_cast<int>(gi), tables::wrap_phase(tp_phase(g, k) + 0.5 * ahead(tp_phase(g, k), next)));
    }
  }
}

}  // namespace

static void stop_anywhere_ends_on_the_next_transition_point_with_an_exit(void**) {
  std::size_t missing = 0;
  for (std::size_t gi = 0; gi < set().gait_count; ++gi) {
    for (const tables::PoseSequence* e : set().gaits[gi]->exit) missing += e == nullptr;
  }
  print_message("%zu gaits compiled in, %zu transition points without an exit\n", set().gait_count, missing);
  for_each_stop_moment([](int gi, double phase) {
    const tables::GaitTable& g = *set().gaits[gi];
    Run r;
    r.walk_to(gi, phase);
    const double at_stop = r.c.phase();
    r.ok(CoreCommand::simple(CommandKind::stop));
    assert_true(r.until([&] { return r.c.stage() == Stage::exit; }, 20000));
    const std::size_t want = expected_stop(g, at_stop);
    if (std::fabs(r.c.phase() - tp_phase(g, want)) > 1e-12) {
      fail_msg("%s: stop at phase %.3f exited at phase %.3f, want transition point %zu (%.3f)", g.name, at_stop,
               r.c.phase(), want, tp_phase(g, want));
    }
    assert_true(r.until([&] { return r.c.state() == State::standing; }, 40000));
    for (std::size_t j = 0; j < tables::kJoints; ++j) assert_true(r.c.angle_rad()[j] == set().stand.angle_rad[j]);
  });
}

static void sigterm_parks_on_the_next_transition_point_with_an_exit(void**) {
  for_each_stop_moment([](int gi, double phase) {
    const tables::GaitTable& g = *set().gaits[gi];
    Run r(true);
    r.walk_to(gi, phase);
    const double at_park = r.c.phase();
    r.c.begin_park();  // no budget limit: always the exit point
    assert_true(r.until([&] { return r.c.parked(); }, 20000));
    const std::size_t want = expected_stop(g, at_park);
    assert_near(r.c.phase(), tp_phase(g, want), 1e-12);
    const tables::Pose& p = g.keyframes[g.transition_keyframe[want]];
    for (std::size_t j = 0; j < tables::kJoints; ++j) assert_near(r.c.angle_rad()[j], p.angle_rad[j], 1e-12);
  }, false);
}

static void a_switch_leaves_through_an_exit_and_enters_the_new_gait_from_the_stand_pose(void**) {
  if (set().gait_count < 2) return;  // nothing to switch to
  for_each_stop_moment([](int gi, double phase) {
    const tables::GaitTable& g = *set().gaits[gi];
    const int other = (gi + 1) % static_cast<int>(set().gait_count);
    Run r;
    r.walk_to(gi, phase);
    const double at_switch = r.c.phase();
    r.ok(CoreCommand::walk(set().gaits[other]->name, set().gaits[other]->default_period_s));
    assert_true(r.until([&] { return r.c.stage() == Stage::exit; }, 20000));
    assert_near(r.c.phase(), tp_phase(g, expected_stop(g, at_switch)), 1e-12);
    assert_true(r.until([&] { return r.c.gait_index() == other; }, 40000));
    // The new gait starts from the stand pose exactly, then plays its entry.
    for (std::size_t j = 0; j < tables::kJoints; ++j) assert_true(r.c.angle_rad()[j] == set().stand.angle_rad[j]);
    assert_true(r.until([&] { return r.c.stage() == Stage::entry; }, 10));
  }, false);
}

// The tables store an exit that retraces the entry as the entry's poses marked reversed. Played
// against the same tables with that exit as an explicit reversed copy, the robot moves the same:
// every commanded angle of a walk and a stop through that exit agrees bit for bit.
static void a_reversed_exit_plays_exactly_as_its_stored_reversed_copy(void**) {
  std::size_t reversed = 0;
  for (std::size_t gi = 0; gi < set().gait_count; ++gi) {
    const tables::GaitTable& g = *set().gaits[gi];
    for (std::size_t k = 0; k < tables::kTransitionPoints; ++k) {
      if (g.exit[k] == nullptr || !g.exit[k]->reversed) continue;
      ++reversed;
      const tables::PoseSequence& rev = *g.exit[k];
      std::vector<tables::Pose> copy;
      for (std::size_t i = 0; i < rev.pose_count; ++i) copy.push_back(tables::sequence_pose(rev, i));
      assert_true(copy.front().angle_rad[0] == rev.poses[rev.pose_count - 1].angle_rad[0]);
      const tables::PoseSequence explicit_copy{rev.name, copy.data(), copy.size(), rev.segment_s};
      tables::GaitTable g2 = g;
      g2.exit[k] = &explicit_copy;
      std::vector<const tables::GaitTable*> gaits(set().gaits, set().gaits + set().gait_count);
      gaits[gi] = &g2;
      tables::TableSet set2 = set();
      set2.gaits = gaits.data();
      std::string why;
      if (!tables::validate(set2, &why)) fail_msg("copy: %s", why.c_str());
      Controller a{set(), firmware::ControllerConfig{}}, b{set2, firmware::ControllerConfig{}};
      char err[firmware::kErrorChars] = {};
      const auto both = [&](const CoreCommand& cmd) {
        if (!a.apply(cmd, err, sizeof err) || !b.apply(cmd, err, sizeof err)) fail_msg("%s: %s", g.name, err);
      };
      std::size_t ticks = 0, exit_ticks = 0;
      const auto step_both = [&] {
        a.step(kDt);
        b.step(kDt);
        ++ticks;
        if (a.stage() == Stage::exit && a.gait_index() == static_cast<int>(gi) && exit_ticks++ == 0 &&
            std::fabs(a.phase() - tp_phase(g, k)) > 1e-12)
          fail_msg("%s: left at phase %.6f, not through exit %zu", g.name, a.phase(), k);
        for (std::size_t j = 0; j < tables::kJoints; ++j) {
          if (a.angle_rad()[j] != b.angle_rad()[j]) {
            fail_msg("%s exit %zu, tick %zu, servo %zu: reversed %.17g, copy %.17g", g.name, k, ticks, j + 1,
                     a.angle_rad()[j], b.angle_rad()[j]);
          }
        }
      };
      both(CoreCommand::simple(CommandKind::off));
      both(CoreCommand::simple(CommandKind::stand));
      while (a.stage() != Stage::hold && ticks < 2000) step_both();
      both(CoreCommand::walk(g.name, g.default_period_s));
      while (a.stage() != Stage::cycle && ticks < 20000) step_both();
      // Stop just past the transition point before k: the stop then ends on k and leaves by exit[k].
      const std::size_t before = (k + tables::kTransitionPoints - 1) % tables::kTransitionPoints;
      const double stop_at = tables::wrap_phase(tp_phase(g, before) + 0.01);
      const double start = a.phase();
      while (ahead(start, a.phase()) < ahead(start, stop_at) && ticks < 40000) step_both();
      both(CoreCommand::simple(CommandKind::stop));
      while (a.state() != State::standing && ticks < 80000) step_both();
      assert_true(a.state() == State::standing && b.state() == State::standing);
      assert_true(exit_ticks > 0);  // it did leave through exit[k]
    }
  }
  print_message("%zu reversed exits played as their copies\n", reversed);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(stop_anywhere_ends_on_the_next_transition_point_with_an_exit),
      cmocka_unit_test(sigterm_parks_on_the_next_transition_point_with_an_exit),
      cmocka_unit_test(a_switch_leaves_through_an_exit_and_enters_the_new_gait_from_the_stand_pose),
      cmocka_unit_test(a_reversed_exit_plays_exactly_as_its_stored_reversed_copy),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
