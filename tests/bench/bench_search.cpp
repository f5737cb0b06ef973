// bench_search: the gait search's speed targets on the reference robot, with baselines
// measured in the same run: full 9^6 configuration evaluation on 2 threads (goal <= 30 s; thesis
// ~3 h; with the prefilter against without it, goal <= 2.5 s), foot error of every stored configuration (goal <= 1e-6 m), sample evaluation over all
// step vectors and gait types (goal <= 10 s), path evaluation of the 50 best candidates.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/config_eval.h"
#include "gait/search/config_table.h"
#include "gait/search/path_eval.h"
#include "gait/search/sample_eval.h"
#include "gait/search/stance_solver.h"
#include "tests/support/source_tree.h"

using namespace crawl6::gait::search;
using Clock = std::chrono::steady_clock;

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

std::string load_average() {
  std::FILE* f = std::fopen("/proc/loadavg", "r");
  char buf[64] = "?";
  if (f) {
    if (!std::fgets(buf, sizeof buf, f)) buf[0] = 0;
    std::fclose(f);
  }
  std::string s(buf);
  return s.substr(0, s.find(' '));
}

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_utime.tv_usec * 1e-6 + u.ru_stime.tv_sec + u.ru_stime.tv_usec * 1e-6;
}

const char* verdict(bool ok) { return ok ? "met" : "NOT met"; }

// One chunk of the snake solved with or without warm starts, one thread: CPU us per config
// (thread CPU time, so other processes on the machine do not inflate it).
double chunk_us(const crawl6::gait::Kinematics& kin, const GridDefinition& g, bool warm) {
  const Chunk ch = snake_chunks(g.n)[g.n * g.n / 2];  // a chunk through the middle of the grid
  StanceSolver s(kin);
  const double t0 = thread_cpu_s();
  for (uint64_t k = ch.begin; k < ch.end; ++k) {
    const FeetXY feet = g.feet_xy_m(snake_coords(k, g.n));
    if (warm && k != ch.begin) {
      s.solve_warm(feet);
    } else {
      s.solve_cold(feet);
    }
  }
  return (thread_cpu_s() - t0) * 1e6 / static_cast<double>(ch.end - ch.begin);
}

// Alg. 2 as written: every initial configuration of the whole grid for every step vector, on-grid
// checked per sample. Counts feasible samples of one gait (to compare with evaluate_samples).
uint64_t literal_alg2(const ConfigTable& t, const GaitSequence& g) {
  uint64_t feasible = 0;
  for (const StepVector& a : all_step_vectors(t.id.grid.n)) {
    for (uint32_t I = 0; I < t.records.size(); ++I) {
      const SampleVerdict v = judge_sample(t, I, a, g);
      feasible += v.reachable && v.stable;
    }
  }
  return feasible;
}

}  // namespace

int main() {
  const std::string robot_path = crawl6::test::source_dir(CRAWL6_SOURCE_DIR_DEFAULT) + "/gait/robots/reference.json";
  const crawl6::gait::RobotDescription robot = crawl6::gait::load_robot_description(robot_path);
  const crawl6::gait::Kinematics kin(robot);
  const GridDefinition grid = make_grid(robot, GridParams{});
  const int threads = 2;
  std::printf("gait search, reference robot (%s), n = %d, spacing %.4f m, %ld cores online, load average %s\n",
              robot.content_hash.c_str(), grid.n, grid.spacing_m, sysconf(_SC_NPROCESSORS_ONLN),
              load_average().c_str());

  // --- configuration evaluation ---
  const double cold_us = chunk_us(kin, grid, false);
  const double warm_us = chunk_us(kin, grid, true);
  std::printf("stance IK + checks per configuration, 1 thread, one snake chunk (%u configs):\n",
              static_cast<unsigned>(snake_chunks(grid.n)[0].end));
  std::printf("  CPU time: baseline cold start %.1f us, snake warm start %.1f us: warm/cold %.2fx\n", cold_us,
              warm_us, warm_us / cold_us);
  // Baseline first: every configuration solved (EvalOptions::prefilter off), then the default.
  ConfigTable full = make_table(TableIdentity{robot.content_hash, grid});
  EvalOptions eo;
  eo.threads = threads;
  eo.prefilter = false;
  double cpu0 = cpu_s();
  auto t0 = Clock::now();
  const EvalStats st_full = evaluate_configs(&full, stance_solver_factory(kin), eo);
  const double wall_full = since(t0), cpu_full = cpu_s() - cpu0;
  ConfigTable t = make_table(TableIdentity{robot.content_hash, grid});
  eo.prefilter = true;
  cpu0 = cpu_s();
  t0 = Clock::now();
  const EvalStats st = evaluate_configs(&t, stance_solver_factory(kin), eo);
  const double wall = since(t0), cpu = cpu_s() - cpu0;
  std::printf("full %d^6 = %llu configuration evaluation, %d threads: %.2f s wall (goal <= 30 s: %s), %.2f s CPU, "
              "%.2fx parallel; thesis ~3 h = %.0fx slower\n",
              grid.n, static_cast<unsigned long long>(st.evaluated), threads, wall, verdict(wall <= 30.0), cpu,
              cpu / wall, 3 * 3600.0 / wall);
  std::printf("  on %d idle cores (process CPU time / %d): %.1f s (goal <= 30 s: %s)\n", threads, threads,
              cpu / threads, verdict(cpu / threads <= 30.0));
  std::printf("%d^6 grid: %.2f s (no prefilter) -> %.2f s (prefilter), goal <= 2.5 s: %s; on %d idle cores "
              "(CPU / %d) %.2f s -> %.2f s: %s\n",
              grid.n, wall_full, wall, verdict(wall <= 2.5), threads, threads, cpu_full / threads, cpu / threads,
              verdict(cpu / threads <= 2.5));
  uint64_t flag_diff = 0, byte_diff = 0;
  for (size_t i = 0; i < t.records.size(); ++i) {
    const ConfigRecord& a = full.records[i];
    const ConfigRecord& b = t.records[i];
    flag_diff += a.has(kFeasible) != b.has(kFeasible);
    // Every record the prefilter let through is solved exactly as without it.
    byte_diff += !b.has(kRejected) && std::memcmp(&a, &b, sizeof a) != 0;
  }
  std::printf("  prefilter rejected %llu of %llu configurations (%llu infeasible); feasibility flags differing "
              "from the unfiltered run: %llu, other bytes of solved records: %llu (both must be 0: %s)\n",
              static_cast<unsigned long long>(st.rejected), static_cast<unsigned long long>(st.evaluated),
              static_cast<unsigned long long>(st_full.evaluated - [&] {
                uint64_t f = 0;
                for (const ConfigRecord& r : full.records) f += r.has(kFeasible);
                return f;
              }()),
              static_cast<unsigned long long>(flag_diff), static_cast<unsigned long long>(byte_diff),
              verdict(flag_diff == 0 && byte_diff == 0));
  std::vector<float> err;
  uint64_t ik_ok = 0, feasible = 0;
  for (const ConfigRecord& r : full.records) {  // the unfiltered run: every IK outcome is known
    ik_ok += r.has(kIkOk);
    feasible += r.has(kFeasible);
    if (r.has(kIkOk) && r.has(kWithinLimits)) err.push_back(r.ik_residual_m);
  }
  std::sort(err.begin(), err.end());
  const float p99 = err.empty() ? 0.0f : err[static_cast<size_t>(0.99 * (err.size() - 1))];
  const float emax = err.empty() ? 0.0f : err.back();
  std::printf("  IK solved %llu, within limits %zu, feasible %llu\n", static_cast<unsigned long long>(ik_ok),
              err.size(), static_cast<unsigned long long>(feasible));
  std::printf("  foot error (FK of the solved motor angles vs targets) over the %zu in-limit configurations: "
              "max %.2e m, p99 %.2e m (goal <= 1e-6 m: %s)\n",
              err.size(), emax, p99, verdict(emax <= 1e-6f));
  const std::string path = "/tmp/bench_search_" + std::to_string(getpid()) + ".bin";
  auto t1 = Clock::now();
  save_table(t, path);
  const double save_s = since(t1);
  t1 = Clock::now();
  const ConfigTable loaded = load_table(path, LoadOptions{});
  const double load_s = since(t1);
  std::remove(path.c_str());
  std::printf("  table file %.1f MB: save (fsync) %.3f s, load (checksum) %.3f s\n",
              static_cast<double>(loaded.records.size() * sizeof(ConfigRecord)) / 1e6, save_s, load_s);

  // --- sample evaluation ---
  SampleOptions so;
  so.threads = threads;
  const SampleResult reduced = evaluate_samples(t, so);
  so.gaits = all_gait_sequences();
  const SampleResult all6 = evaluate_samples(t, so);
  const GaitSequence lateral{1, 3, 4, 2};
  t1 = Clock::now();
  const uint64_t literal = literal_alg2(t, lateral);
  const double literal_s = since(t1);
  uint64_t lateral_feasible = 0;
  const SampleCell* most = nullptr;
  const SampleCell* best = nullptr;
  for (const SampleCell& c : all6.cells) {
    if (c.gait == lateral) lateral_feasible += c.feasible;
    if (c.feasible && (!most || c.feasible > most->feasible)) most = &c;
    if (c.feasible && (!best || c.best_margin_m > best->best_margin_m)) best = &c;
  }
  std::printf("sample evaluation, all %zu step vectors, %d threads: reduced 3 gaits %.3f s, all 6 gaits %.3f s "
              "(goal <= 10 s: %s)\n",
              all_step_vectors(grid.n).size(), threads, reduced.wall_s, all6.wall_s, verdict(all6.wall_s <= 10.0));
  std::printf("  baseline literal Alg. 2 (every initial config per step vector, 1 thread), gait 1342 only: %.3f s; "
              "ratio %.1fx per gait (%llu feasible both ways: %s)\n",
              literal_s, literal_s / (all6.wall_s / 6.0), static_cast<unsigned long long>(literal),
              literal == lateral_feasible ? "same" : "DIFFERENT");
  if (most) {
    std::printf("  most feasible: gait %s a = (%.4f, %.4f) m: %llu of %llu searchable (reachable %llu, stable %llu)\n",
                gait_name(most->gait).c_str(), most->step.mx * grid.spacing_m, most->step.my * grid.spacing_m,
                static_cast<unsigned long long>(most->feasible), static_cast<unsigned long long>(most->searchable),
                static_cast<unsigned long long>(most->reachable), static_cast<unsigned long long>(most->stable));
    std::printf("  best transition-point margin: %.4f m, gait %s a = (%.4f, %.4f) m\n", best->best_margin_m,
                gait_name(best->gait).c_str(), best->step.mx * grid.spacing_m, best->step.my * grid.spacing_m);
  }

  // --- path evaluation ---
  // Nominal ranking (the thesis's order, no robustness) is the figure the path target was set on;
  // the robust ranking (the default) adds evaluate_robustness of every feasible path.
  PathOptions nominal_order;
  nominal_order.ranking = PathRanking::nominal;
  t1 = Clock::now();
  const auto paths = evaluate_paths(kin, t, lateral, StepVector{4, 0}, 50, nominal_order, threads);
  const double paths_s = since(t1);
  t1 = Clock::now();
  const auto robust_paths = evaluate_paths(kin, t, lateral, StepVector{4, 0}, 50, PathOptions{}, threads);
  const double robust_s = since(t1);
  int ok = 0;
  for (const PathResult& p : paths) ok += p.feasible;
  std::printf("path evaluation, gait 1342 a = (0.06, 0) m, 50 best candidates x %zu samples, %d threads: %.3f s; "
              "%d feasible",
              paths.empty() ? size_t{0} : paths[0].samples.size(), threads, paths_s, ok);
  if (!paths.empty() && paths[0].feasible) {
    std::printf(", best average margin %.4f m (tipping as zero %.4f m), closure %.1e rad", paths[0].avg_margin_m,
                paths[0].avg_margin_tip_zero_m, paths[0].closure_error_rad);
  }
  std::printf("\n");
  std::printf("  robust ranking (default): %.3f s (nominal ranking above: %.3f s, %.2fx)", robust_s, paths_s,
              paths_s > 0 ? robust_s / paths_s : 0.0);
  if (!robust_paths.empty() && robust_paths[0].robustness.evaluated)
    std::printf(", best: worst margin %.4f m under +-1 deg (nominal best's %.4f m), lift-off >= %.4f m under +-1 deg",
                robust_paths[0].robustness.robust_worst_margin_m,
                paths.empty() ? 0.0 : evaluate_robustness(kin, paths[0], RobustnessOptions{}).robust_worst_margin_m,
                robust_paths[0].robustness.robust_min_liftoff_margin_m);
  std::printf("\n");

  // --- spinning (5.1.2), 10 deg per step: the grid search, then the continuous refinement ---
  constexpr double kBetaRad = 10.0 * 3.14159265358979323846 / 180.0;
  GridCoords centre;
  centre.fill(grid.n / 2);
  SpinRefineOptions ro;
  ro.starts = 10;
  for (const auto& [name, seq, sign] : {std::tuple<const char*, GaitSequence, double>{"anticlockwise", {1, 2, 3, 4}, 1.0},
                                        std::tuple<const char*, GaitSequence, double>{"clockwise", {1, 4, 3, 2}, -1.0}}) {
    t1 = Clock::now();
    const SpinSearch sp = search_spin(kin, t, seq, {sign * kBetaRad}, {Vec2{0, 0}}, 20, PathOptions{}, threads);
    const double spin_s = since(t1);
    int feasible = 0;
    for (const PathResult& p : sp.paths) feasible += p.feasible;
    std::printf("spin %s [%s] 10 deg/step on the grid: %llu trials, %llu pass the transition criterion, %d of the best "
                "%zu feasible paths (%.2f s)",
                name, gait_name(seq).c_str(), static_cast<unsigned long long>(sp.trials),
                static_cast<unsigned long long>(sp.transition_feasible), feasible, sp.paths.size(), spin_s);
    if (!sp.paths.empty() && sp.paths[0].feasible)
      std::printf(": best min margin %.4f m, tipping %.0f%%", sp.paths[0].min_margin_m, 100 * sp.paths[0].tipping_fraction);
    std::printf("\n");
    t1 = Clock::now();
    const SpinRefinement r = refine_spin(kin, grid.feet_xy_m(centre), seq, sign * kBetaRad, ro, PathOptions{}, threads);
    std::printf("  refined off the grid (%d starts, %llu cycles, %.2f s): %s, worst margin %.4f m (lift-off %.4f, "
                "touch-down %.4f), tipping %.0f%%\n",
                ro.starts, static_cast<unsigned long long>(r.evaluations), since(t1), r.found ? "feasible" : "none",
                r.worst_margin_m, r.best.transition_margin_m, r.touchdown_margin_m, 100 * r.best.tipping_fraction);
  }
  return 0;
}
