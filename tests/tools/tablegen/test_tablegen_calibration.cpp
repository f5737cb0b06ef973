// select's calibration check: a generated set is checked exactly as crawl6d checks its compiled
// tables, and select skips a candidate that check refuses for the next, or leaves the gait out.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/calibration_limits.h"
#include "gait/kinematics.h"
#include "tables/builtin_tables.h"
#include "tests/gait/gait_test_support.h"
#include "tests/support/source_tree.h"
#include "tools/tablegen/calibration_check.h"
#include "tools/tablegen/tablegen.h"
#include "tests/support/test_helpers.h"  // last: cmocka's fail() macro clashes with member names

namespace tg = crawl6::tools::tablegen;
namespace search = crawl6::gait::search;

namespace {

struct Fixture {
  const crawl6::gait::RobotDescription& d = crawl6::gait::test::reference();
  crawl6::gait::Kinematics kin{d};
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Largest angle of servo index j over a generated set's keyframes, entry and exits.
double max_angle(const tg::GeneratedSet& set, int j) {
  double m = -1e9;
  for (const tg::GeneratedGait& g : set.gaits) {
    for (const tg::Pose6& p : g.keyframes) m = std::max(m, p[j]);
    for (const tg::Pose6& p : g.entry.poses) m = std::max(m, p[j]);
    for (const tg::GeneratedSequence& s : g.exit)
      for (const tg::Pose6& p : s.poses) m = std::max(m, p[j]);
  }
  return m;
}

tg::GaitRequest clockwise_spin() {
  tg::GaitRequest r;
  r.name = "spin_test";
  r.description = "test spin";
  r.spin = true;
  r.sequence = "1432";
  r.beta_deg = -10.0;
  r.has_ranking = true;
  r.ranking = search::PathRanking::nominal;
  return r;
}

tg::GenerateOptions quick() {
  tg::GenerateOptions o;
  o.spin_starts = 4;
  return o;
}

search::ConfigTable grid_only(const Fixture& f) {
  return search::make_table(search::TableIdentity{f.d.content_hash, search::make_grid(f.d, search::GridParams{})});
}

}  // namespace

// The committed tables regenerated and viewed as a table set get crawl6d's verdict on the
// compiled-in tables to the letter: accepted with the shipped calibration, and refused with the
// same words when servo 5's joint limit stops 1 mrad short of the largest angle it must reach.
static void a_generated_set_gets_crawl6ds_verdict(void**) {
  Fixture& f = fixture();
  const std::string text = crawl6::test::slurp(crawl6::test::source_dir() + "/tables/selection.json");
  const tg::Selection sel = tg::selection_from_json(text, "tables/selection.json");
  const tg::GeneratedSet set = tg::generate(f.kin, sel, tg::GenerateOptions{}, "gait/robots/reference.json",
                                            "tables/selection.json", text);
  tg::CalibrationCheck cal = tg::shipped_calibration_check();
  std::string why;
  if (!tg::fits_calibration(set, cal, &why)) fail_msg("%s", why.c_str());
  const crawl6::tables::TableSet& built = crawl6::tables::builtin_table_set();
  assert_true(crawl6::firmware::check_calibration_limits(built, cal.servos.data(), cal.period_us, &why));
  cal.servos[4].max_angle_rad = max_angle(set, 4) - 1e-3;
  std::string want;
  assert_false(crawl6::firmware::check_calibration_limits(built, cal.servos.data(), cal.period_us, &want));
  assert_false(tg::fits_calibration(set, cal, &why));
  if (why != want) fail_msg("got '%s', crawl6d says '%s'", why.c_str(), want.c_str());
  assert_true(why.rfind("servo 5: gait '", 0) == 0);
  // 50 Hz from the 25 MHz oscillator: prescale 121, 20.0704 ms.
  assert_true(std::fabs(cal.period_us - 1e6 / (25e6 / (4096.0 * 122))) < 1e-9);
}

// With servo j's joint limit cut just below what the best candidate needs, select skips it,
// says why in crawl6d's words, and takes the best candidate that fits; when none fits, the
// gait is left out and the note says how many the check refused.
static void select_skips_candidates_the_calibration_refuses(void**) {
  Fixture& f = fixture();
  const search::ConfigTable table = grid_only(f);
  // Every candidate, recorded by a check that refuses them all.
  std::vector<tg::GeneratedSet> seen;
  std::vector<std::string> notes;
  const tg::CandidateCheck refuse_all = [&](const tg::GeneratedSet& s, std::string* why) {
    seen.push_back(s);
    *why = "refused by the test";
    return false;
  };
  const tg::Selection none = tg::select_gaits(f.kin, table, {clockwise_spin()}, 1, 2, quick(), &notes, refuse_all);
  assert_true(none.gaits.empty());
  if (seen.size() < 2) fail_msg("need two candidates, got %zu", seen.size());
  assert_true(std::find_if(notes.begin(), notes.end(), [&](const std::string& n) {
                return n.find("spin_test: left out, none of its ") == 0 &&
                       n.find(std::to_string(seen.size()) + " refused by the calibration check") != std::string::npos;
              }) != notes.end());
  // A servo and a limit between the first candidate's largest angle and a later one's.
  int servo = -1;
  double limit = 0.0;
  std::size_t want = 0;
  for (int j = 0; j < 6 && servo < 0; ++j) {
    const double first = max_angle(seen[0], j);
    for (std::size_t c = 1; c < seen.size(); ++c) {
      if (max_angle(seen[c], j) < first - 2e-3) {
        servo = j;
        limit = first - 1e-3;
        break;
      }
    }
  }
  if (servo < 0) fail_msg("no servo separates the candidates");
  for (std::size_t c = 1; c < seen.size(); ++c)
    if (max_angle(seen[c], servo) <= limit) {
      want = c;
      break;
    }
  tg::CalibrationCheck cal = tg::shipped_calibration_check();
  cal.servos[servo].max_angle_rad = limit;
  notes.clear();
  const tg::CandidateCheck check = [&](const tg::GeneratedSet& s, std::string* why) {
    return tg::fits_calibration(s, cal, why);
  };
  const tg::Selection sel = tg::select_gaits(f.kin, table, {clockwise_spin()}, 1, 2, quick(), &notes, check);
  assert_int_equal(sel.gaits.size(), 1);
  const tg::GaitSpec& got = sel.gaits[0];
  const tg::GaitSpec& expected = seen[want].gaits[0].spec;
  for (int i = 0; i < 4; ++i) {
    assert_true(got.initial_feet_m[i].x == expected.initial_feet_m[i].x);
    assert_true(got.initial_feet_m[i].y == expected.initial_feet_m[i].y);
  }
  const std::string skipped = "spin_test: candidate 1 of " + std::to_string(seen.size()) +
                              " skipped, crawl6d would refuse it: servo " + std::to_string(servo + 1) +
                              ": gait 'spin_test' ";
  bool found = false;
  for (const std::string& n : notes) {
    print_message("note: %s\n", n.c_str());
    found = found || n.rfind(skipped, 0) == 0;
  }
  if (!found) fail_msg("no note starting '%s'", skipped.c_str());
  print_message("servo %d limited to %.4f rad: candidate %zu chosen\n", servo + 1, limit, want + 1);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_generated_set_gets_crawl6ds_verdict),
      cmocka_unit_test(select_skips_candidates_the_calibration_refuses),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
