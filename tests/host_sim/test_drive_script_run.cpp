// One short crawl6-sim drive script on the generated tables: forward one cycle at the shortest
// period, then drive 0 0 -- the drive goes through the daemon's mapping, is kept alive past its
// deadman by the runner's re-sends, and the figures say what the robot did.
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
      "drive 1 0 period 8 for 1 cycles\n"
      "drive 0 0\n",
      "short.txt", firmware::table_limits(set));
  host_sim::MujocoErrorScope errors;
  host_sim::SimulationConfig config = host_sim::default_simulation_config(test::reference_robot());
  config.core.controller.drive_deadman_s = 0.5;  // far shorter than the walk: only re-sends keep it going
  host_sim::Simulation sim(config, set);
  const host_sim::ScriptResult r = host_sim::run_drive_script(sim, script);
  if (!r.completed) print_error("%s", host_sim::format_script_result(r).c_str());
  assert_true(r.completed);
  assert_int_equal(r.steps.size(), 2);
  assert_int_equal(sim.core().controller().deadman_stops(), 0);
  const host_sim::StepResult& fwd = r.steps[0];
  assert_true(fwd.gait == "crawl_forward");
  if (fwd.reply.find("crawl_forward, step 60.0 mm and turn 0.00 deg per cycle at period 8 s") == std::string::npos) {
    print_error("reply: %s\n", fwd.reply.c_str());
    fail();
  }
  assert_int_equal(fwd.cycles, 1);
  assert_near(fwd.commanded_dx_m, tables::builtin_table_set().gaits[tables::find_gait(set, "crawl_forward")]->step_m[0], 1e-15);
  // Forward by most of its step (measured 0.057 m), little sideways.
  assert_true(fwd.dx_m > 0.04 && fwd.dx_m < 0.08);
  assert_true(std::fabs(fwd.dy_m) < 0.02);
  assert_true(r.steps[1].gait.empty());
  // Ended standing where it walked to: closure = the distance covered.
  assert_near(r.closure_m, std::hypot(r.end_com_m[0] - r.start_com_m[0], r.end_com_m[1] - r.start_com_m[1]), 1e-12);
  assert_true(r.closure_m > 0.03);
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
