// crawl6-campaign: bad perturbation files name file, key, value and range; draws depend only on
// (seed, gait, index); the fall test flags a robot that falls and not a nominal walk; a tiny
// campaign gives the same runs.csv and summary.txt bytes as a plain process, on 2 and 3 MPI ranks
// and after being killed and resumed; a checkpoint of other parameters is refused.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "host_sim/campaign/campaign.h"
#include "host_sim/campaign/perturbation.h"
#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
#include "tables/builtin_tables.h"
#include "tests/host_sim/host_sim_test_support.h"
#include "tests/support/test_helpers.h"

extern char** environ;

namespace {

using namespace crawl6;
using host_sim::campaign::PerturbationError;
using host_sim::campaign::parse_perturbation;

std::string source_dir() {
  const char* env = std::getenv("CRAWL6_SOURCE_DIR");
  return env ? env : CRAWL6_SOURCE_DIR_DEFAULT;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// Runs a shell command, returns its exit status; *out gets stdout and stderr.
int sh(const std::string& cmd, std::string* out) {
  std::FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  assert_non_null(p);
  char buf[4096];
  std::size_t n = 0;
  out->clear();
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out->append(buf, n);
  const int st = ::pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// The tiny campaign: 3 realistic runs of one cycle of the crawl at 8 s on a 2e-4 s time step
// (about 3 s of CPU each).
std::string campaign_args(const std::string& out, int seed = 7) {
  return " --gaits crawl_forward --runs 3 --cycles 1 --period 8 --timestep 2e-4 --seed " + std::to_string(seed) +
         " --quiet --no-plots" +
         " --perturbation " + source_dir() + "/host_sim/campaign/realistic.toml --out " + out;
}

void expect_error(const std::string& text, const std::vector<std::string>& parts) {
  try {
    parse_perturbation(text, "bad.toml");
    fail_msg("accepted: %s", text.c_str());
  } catch (const PerturbationError& e) {
    std::printf("%s\n", e.what());
    for (const std::string& p : parts) expect_contains(e.what(), p);
  }
}

void bad_perturbation_files_name_file_key_value_and_range(void**) {
  expect_error("friction = [0.2, 9]", {"bad.toml", "friction", "[0.2, 9]", "out of range", "[0.05, 2]"});
  expect_error("friction = [0.8, 0.2]", {"bad.toml", "friction", "lo > hi"});
  expect_error("servo_lag_ms = \"fast\"", {"bad.toml", "servo_lag_ms", "\"fast\"", "not a number", "[0, 200]"});
  expect_error("floor_tilt_deg = [1, 2, 3]", {"bad.toml", "floor_tilt_deg", "3 elements"});
  expect_error("frictoin = 0.3", {"bad.toml", "frictoin", "unknown key", "friction"});
  expect_error("friction = = 1", {"bad.toml:1"});
  // The tool says so too, and exits 2 before running anything.
  test::TempDir dir;
  std::ofstream(dir.file("bad.toml")) << "deadband_deg = -1\n";
  std::string out;
  const int rc = sh(std::string(CRAWL6_CAMPAIGN_EXE) + " --perturbation " + dir.file("bad.toml") + " --out " + dir.file("o"), &out);
  std::printf("%s", out.c_str());
  assert_int_equal(rc, 2);
  expect_contains(out, dir.file("bad.toml") + ": deadband_deg: value -1 is out of range");
  // The shipped files load.
  const std::string src = source_dir();
  const auto real = host_sim::campaign::load_perturbation(src + "/host_sim/campaign/realistic.toml");
  assert_true(real.range("servo_offset_deg").lo == -1.5 && real.range("floor_tilt_deg").hi == 2.0);
  const auto nominal = host_sim::campaign::load_perturbation(src + "/host_sim/campaign/nominal.toml");
  assert_string_equal(nominal.canonical().c_str(), host_sim::campaign::PerturbationSpec().canonical().c_str());
}

void draws_depend_only_on_seed_gait_and_index(void**) {
  host_sim::campaign::PerturbationSpec spec = parse_perturbation("servo_offset_deg = [-1.5, 1.5]\nfriction = [0.2, 0.8]", "t");
  const auto a = host_sim::campaign::draw(spec, 7, "crawl_forward", 2);
  const auto b = host_sim::campaign::draw(spec, 7, "crawl_forward", 2);
  const auto c = host_sim::campaign::draw(spec, 7, "crawl_forward", 3);
  const auto d = host_sim::campaign::draw(spec, 7, "crab_left", 2);
  assert_true(a.key == b.key && a.friction == b.friction && a.servo_offset_deg == b.servo_offset_deg);
  assert_true(a.key != c.key && a.friction != c.friction && a.key != d.key);
  for (double v : a.servo_offset_deg) assert_true(v >= -1.5 && v <= 1.5);
  assert_true(a.friction >= 0.2 && a.friction <= 0.8);
  // A fixed key still consumes its draws: fixing friction leaves the offsets as they were.
  spec.ranges[1] = {0.5, 0.5};
  const auto e = host_sim::campaign::draw(spec, 7, "crawl_forward", 2);
  assert_true(e.servo_offset_deg == a.servo_offset_deg && e.friction == 0.5);
}

host_sim::Summary simulate(const host_sim::SimulationConfig& config, const std::string& gait) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(config, tables::builtin_table_set());
  host_sim::ScenarioConfig sc;
  sc.gait = gait;
  sc.cycles = 1;
  sc.period_s = 8.0;
  sc.stand_s = 3.0;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, false).c_str());
  return s;
}

// A floor tilted 45 deg with a sticky floor (friction 1.5, so it tips rather than slides): the
// robot falls over. A nominal walk of the crawl, whose base leans ~10 deg by design and which
// tips onto diagonals, is not a fall.
void fall_test_flags_a_fall_and_not_a_nominal_walk(void**) {
  host_sim::SimulationConfig config = host_sim::default_simulation_config(test::reference_robot());
  config.mjcf.timestep_s = 2e-4;
  const host_sim::Summary walk = simulate(config, "crawl_forward");
  assert_true(walk.completed);
  assert_int_equal(walk.falls, 0);
  assert_int_equal(walk.body_contact_samples, 0);
  assert_true(walk.max_tilt_rad > units::rad_from_deg(5.0));  // leaning by design, still no fall
  config.floor_tilt_rad = units::rad_from_deg(45.0);
  config.floor_tilt_azimuth_rad = units::rad_from_deg(30.0);
  config.mjcf.floor_friction = 1.5;
  const host_sim::Summary tipped = simulate(config, "");
  assert_true(tipped.falls >= 1);
  assert_true(tipped.max_tilt_excess_rad > config.fall_tilt_excess_rad);
}

// Runs the campaign, kills it (SIGKILL) once its checkpoint holds a finished run, and resumes it.
void run_killed_then_resumed(const std::string& out) {
  const std::string cmd = std::string("exec ") + CRAWL6_CAMPAIGN_EXE + campaign_args(out) + " > /dev/null 2>&1";
  const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = 0;
  assert_int_equal(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  int lines = 0;
  for (int i = 0; i < 1200 && lines < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::string text = read_file(out + "/checkpoint.csv");
    lines = 0;
    for (char c : text) lines += c == '\n' ? 1 : 0;
  }
  ::kill(pid, SIGKILL);
  int st = 0;
  ::waitpid(pid, &st, 0);
  assert_true(WIFSIGNALED(st));  // killed, not finished
  const std::string ckpt = read_file(out + "/checkpoint.csv");
  int rows = -1;
  for (char c : ckpt) rows += c == '\n' ? 1 : 0;
  std::printf("killed with %d of 3 runs in the checkpoint\n", rows);
  assert_true(rows >= 1 && rows < 3);
  std::string text;
  assert_int_equal(sh(std::string(CRAWL6_CAMPAIGN_EXE) + campaign_args(out) + " --resume", &text), 0);
}

void campaign_is_the_same_for_any_rank_count_and_after_resume(void**) {
  test::TempDir dir;
  std::string out;
  assert_int_equal(sh(std::string(CRAWL6_CAMPAIGN_EXE) + campaign_args(dir.file("plain")), &out), 0);
  std::printf("%s", out.c_str());
  const std::string csv = read_file(dir.file("plain/runs.csv")), summary = read_file(dir.file("plain/summary.txt"));
  // Three different draws, each a row.
  assert_int_equal(std::count(csv.begin(), csv.end(), '\n'), 4);
  expect_contains(summary, "crawl_forward: 3 runs");

  run_killed_then_resumed(dir.file("resumed"));
  assert_true(read_file(dir.file("resumed/runs.csv")) == csv);
  assert_true(read_file(dir.file("resumed/summary.txt")) == summary);

  // Another seed in the same directory: refused, naming the parameter.
  const int rc = sh(std::string(CRAWL6_CAMPAIGN_EXE) + campaign_args(dir.file("plain"), 8), &out);
  std::printf("%s", out.c_str());
  assert_int_equal(rc, 2);
  expect_contains(out, "seed: checkpoint 7, now 8");

  const std::string mpirun = CRAWL6_MPIEXEC;
  if (mpirun.empty() || mpirun.find("NOTFOUND") != std::string::npos) {
    std::printf("SKIPPED: no mpirun found at configure time: the 2- and 3-rank runs did not run\n");
    skip();
  }
  for (const char* n : {"2", "3"}) {
    const std::string o = dir.file(std::string("n") + n);
    assert_int_equal(sh(mpirun + " --allow-run-as-root --oversubscribe --bind-to none -n " + n + " " + CRAWL6_CAMPAIGN_EXE +
                            campaign_args(o),
                        &out),
                     0);
    std::printf("-n %s: runs.csv %s, summary.txt %s\n", n, read_file(o + "/runs.csv") == csv ? "identical" : "DIFFERENT",
                read_file(o + "/summary.txt") == summary ? "identical" : "DIFFERENT");
    assert_true(read_file(o + "/runs.csv") == csv);
    assert_true(read_file(o + "/summary.txt") == summary);
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(bad_perturbation_files_name_file_key_value_and_range),
      cmocka_unit_test(draws_depend_only_on_seed_gait_and_index),
      cmocka_unit_test(fall_test_flags_a_fall_and_not_a_nominal_walk),
      cmocka_unit_test(campaign_is_the_same_for_any_rank_count_and_after_resume),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
