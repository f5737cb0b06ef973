// One short crawl6-sim drive script on the generated tables: forward two cycles at the shortest
// period, back one, then drive 0 0 -- each drive goes through the daemon's mapping, is kept alive
// past its deadman by the runner's re-sends, and the figures say what the robot did per line.
#include <cmath>
#include <string>

#include "firmware/command_handler.h"
#include "host_sim/drive_script.h"
#include "host_sim/simulation.h"
#include "tables/builtin_tables.h"
#include "tests/host_sim/host_sim_test_support.h"
#include "tests/support/test_helpers.h"

namespace {

using namespace crawl6;

void a_short_drive_script_walks_and_reports(void**) {
  const tables::TableSet& set = tables::builtin_table_set();
  const host_sim::DriveScript script = host_sim::parse_drive_script(
      "drive 1 0 period 8 for 2 cycles\n"
      "drive -1 0 period 8 for 1 cycles\n"
      "drive 0 0\n",
      "short.txt", firmware::table_limits(set));
  host_sim::MujocoErrorScope errors;
  host_sim::SimulationConfig config = host_sim::default_simulation_config(test::reference_robot());
  config.core.controller.drive_deadman_s = 0.5;  // far shorter than the walk: only re-sends keep it going
  host_sim::Simulation sim(config, set);
  const host_sim::ScriptResult r = host_sim::run_drive_script(sim, script);
  if (!r.completed) print_error("%s", host_sim::format_script_result(r).c_str());
  assert_true(r.completed);
  assert_int_equal(r.steps.size(), 3);
  assert_int_equal(sim.core().controller().deadman_stops(), 0);
  const host_sim::StepResult& fwd = r.steps[0];
  assert_true(fwd.gait == "crawl_forward");
  if (fwd.reply.find("crawl_forward, step 60.0 mm and turn 0.00 deg per cycle at period 8 s") == std::string::npos) {
    print_error("reply: %s\n", fwd.reply.c_str());
    fail();
  }
  assert_int_equal(fwd.cycles, 2);
  assert_near(fwd.commanded_dx_m, 2 * set.gaits[tables::find_gait(set, "crawl_forward")]->step_m[0], 1e-15);
  // Forward by most of its two steps, little sideways.
  assert_true(fwd.dx_m > 0.08 && fwd.dx_m < 0.16);
  assert_true(std::fabs(fwd.dy_m) < 0.03);
  // The backward line counts its own cycle, not the forward one's still stopping when it came.
  const host_sim::StepResult& back = r.steps[1];
  assert_true(back.gait == "crawl_backward");
  assert_int_equal(back.cycles, 1);
  assert_true(back.dx_m < -0.03 && back.dx_m > -0.09);
  assert_true(back.start_t_s >= fwd.end_t_s);
  assert_true(r.steps[2].gait.empty());
  // Ended standing two steps forward, one back: closure = that distance.
  assert_near(r.closure_m, std::hypot(r.end_com_m[0] - r.start_com_m[0], r.end_com_m[1] - r.start_com_m[1]), 1e-12);
  assert_true(r.closure_m > 0.02 && r.closure_m < 0.1);
  assert_int_equal(r.falls, 0);
  assert_true(std::isfinite(r.straight_trim_deg_per_cycle));
  const std::string text = host_sim::format_script_result(r);
  assert_true(text.find("closure error") != std::string::npos);
  assert_true(text.find("heading trim that would cancel") != std::string::npos);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_short_drive_script_walks_and_reports),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
