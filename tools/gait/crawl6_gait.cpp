// crawl6-gait: command-line front end of the gait search (thesis chapter 3): configuration
// evaluation, sample evaluation and candidate listing. See gait/search/README.md for the workflow.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <iostream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "gait/robot_description.h"
#include "gait/search/config_table.h"
#include "gait/search/grid.h"
#include "gait/search/config_eval.h"
#include "gait/search/sample_eval.h"
#include "gait/search/stance_solver.h"
#include "tools/gait/commands.h"
#include "tools/gait/progress.h"

namespace search = crawl6::gait::search;

namespace crawl6::tools::gait {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) { g_stop = true; }

void install_stop_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

struct ConfigsArgs {
  std::string robot, out;
  int n = 9;
  double range_m = 0.0;
  int threads = 2;
  bool resume = false;
  bool quiet = false;
  bool no_prefilter = false;
};

struct SamplesArgs {
  std::string configs, robot, csv;
  int threads = 2;
  bool all_sequences = false;
};

struct CandidatesArgs {
  std::string configs, robot, gait = "1342", step = "4,0";
  int k = 50;
};

// Table of feasible counts over the step lattice for one gait (rows my descending, columns mx).
void print_count_map(const search::SampleResult& res, const search::GaitSequence& g, int n) {
  std::printf("feasible initial configurations, gait %s (rows: a_y steps, columns: a_x steps)\n",
              search::gait_name(g).c_str());
  std::printf("%6s", "my\\mx");
  for (int mx = -(n - 1); mx <= n - 1; ++mx) std::printf("%7d", mx);
  std::printf("\n");
  for (int my = n - 1; my >= -(n - 1); --my) {
    std::printf("%6d", my);
    for (int mx = -(n - 1); mx <= n - 1; ++mx) {
      for (const search::SampleCell& c : res.cells) {
        if (c.gait == g && c.step.mx == mx && c.step.my == my) {
          std::printf("%7llu", static_cast<unsigned long long>(c.feasible));
        }
      }
    }
    std::printf("\n");
  }
}

// Configuration evaluation (3.3.1). Ctrl-C saves the finished chunks as a partial table that
// `--resume` completes; the result is the same bytes as an uninterrupted run.
int run_configs(const ConfigsArgs& args) {
  const crawl6::gait::RobotDescription robot = crawl6::gait::load_robot_description(args.robot);
  search::GridParams gp;
  gp.n = args.n;
  gp.range_m = args.range_m;
  const search::GridDefinition grid = search::make_grid(robot, gp);
  search::ConfigTable t;
  if (args.resume && ::access(args.out.c_str(), F_OK) == 0) {
    search::LoadOptions lo;
    lo.allow_partial = true;
    lo.expect_robot_hash = robot.content_hash;
    lo.expect_grid = &grid;
    t = search::load_table(args.out, lo);
  } else {
    t = search::make_table(search::TableIdentity{robot.content_hash, grid});
  }
  const crawl6::gait::Kinematics kin(robot);
  install_stop_handler();
  ProgressLine line(args.quiet ? nullptr : stderr, "configs", t.pending_count(), ::isatty(2) == 1);
  search::EvalOptions eo;
  eo.threads = args.threads;
  eo.prefilter = !args.no_prefilter;
  eo.stop = &g_stop;
  uint64_t last_done = 0;
  eo.progress = [&](uint64_t done, uint64_t) {
    line.update(done);
    last_done = done;
  };
  const search::EvalStats st = search::evaluate_configs(&t, search::stance_solver_factory(kin), eo);
  line.finish(last_done);
  search::save_table(t, args.out);
  uint64_t feasible = 0, ik_ok = 0;
  float worst = 0.0f;
  for (const search::ConfigRecord& r : t.records) {
    feasible += r.has(search::kFeasible);
    if (r.has(search::kIkOk)) {
      ++ik_ok;
      worst = std::max(worst, r.ik_residual_m);
    }
  }
  std::printf("%s: %llu of %llu configurations evaluated (%llu this run, %.2f s, %d threads, %llu rejected by the "
              "prefilter); IK solved %llu, feasible %llu, max foot error %.3g m\n",
              args.out.c_str(), static_cast<unsigned long long>(t.evaluated_count()),
              static_cast<unsigned long long>(t.records.size()), static_cast<unsigned long long>(st.evaluated),
              st.wall_s, args.threads, static_cast<unsigned long long>(st.rejected), static_cast<unsigned long long>(ik_ok),
              static_cast<unsigned long long>(feasible), worst);
  if (st.interrupted) {
    std::fprintf(stderr, "crawl6-gait: interrupted; %s is a partial table, finish it with --resume\n",
                 args.out.c_str());
    return 130;
  }
  return 0;
}

int run_samples(const SamplesArgs& args) {
  const search::ConfigTable t = load_checked(args.configs, args.robot);
  search::SampleOptions opt;
  opt.threads = args.threads;
  if (args.all_sequences) opt.gaits = search::all_gait_sequences();
  const search::SampleResult res = search::evaluate_samples(t, opt);
  const search::GridDefinition& g = t.id.grid;
  if (!args.csv.empty()) {
    std::ofstream out(args.csv);
    if (!out) throw std::runtime_error(args.csv + ": cannot write");
    out << "gait,walking_frame_type,mx,my,step_x_m,step_y_m,searchable,reachable,stable,feasible,"
           "best_margin_m,best_initial\n";
    for (const search::SampleCell& c : res.cells) {
      out << search::gait_name(c.gait) << ','
          << search::gait_name(search::walking_frame_type(c.gait, c.step.mx, c.step.my)) << ',' << c.step.mx
          << ',' << c.step.my << ',' << c.step.mx * g.spacing_m << ',' << c.step.my * g.spacing_m << ','
          << c.searchable << ',' << c.reachable << ',' << c.stable << ',' << c.feasible << ','
          << (c.feasible ? std::to_string(c.best_margin_m) : "") << ','
          << (c.feasible ? std::to_string(c.best_initial) : "") << '\n';
    }
    if (!out) throw std::runtime_error(args.csv + ": write failed");
  }
  const search::SampleCell* most = nullptr;
  const search::SampleCell* best = nullptr;
  uint64_t total = 0;
  for (const search::SampleCell& c : res.cells) {
    total += c.feasible;
    if (c.feasible && (!most || c.feasible > most->feasible)) most = &c;
    if (c.feasible && (!best || c.best_margin_m > best->best_margin_m)) best = &c;
  }
  std::printf("sample evaluation: %zu gait/step cells, %llu feasible samples, %.3f s on %d threads\n",
              res.cells.size(), static_cast<unsigned long long>(total), res.wall_s, args.threads);
  if (!most) {
    std::printf("no feasible sample\n");
    return 0;
  }
  std::printf("most feasible: gait %s step (%.4f, %.4f) m: %llu feasible of %llu searchable "
              "(reachable %llu, stable %llu)\n",
              search::gait_name(most->gait).c_str(), most->step.mx * g.spacing_m, most->step.my * g.spacing_m,
              static_cast<unsigned long long>(most->feasible), static_cast<unsigned long long>(most->searchable),
              static_cast<unsigned long long>(most->reachable), static_cast<unsigned long long>(most->stable));
  std::printf("best transition-point margin: %.4f m, gait %s step (%.4f, %.4f) m, initial %u: %s\n",
              best->best_margin_m, search::gait_name(best->gait).c_str(), best->step.mx * g.spacing_m,
              best->step.my * g.spacing_m, best->best_initial, feet_text(g, best->best_initial).c_str());
  print_count_map(res, most->gait, g.n);
  return 0;
}

int run_candidates(const CandidatesArgs& args) {
  const search::ConfigTable t = load_checked(args.configs, args.robot);
  const search::GaitSequence gait = search::parse_gait(args.gait);
  const search::StepVector a = parse_step(args.step);
  const auto cands = search::best_candidates(t, gait, a, args.k);
  std::printf("%zu best of gait %s, step (%d, %d) grid steps = (%.4f, %.4f) m\n", cands.size(),
              search::gait_name(gait).c_str(), a.mx, a.my, a.mx * t.id.grid.spacing_m, a.my * t.id.grid.spacing_m);
  for (size_t i = 0; i < cands.size(); ++i) {
    std::printf("%3zu  margin %.4f m  initial %7u  %s\n", i + 1, cands[i].margin_m, cands[i].initial,
                feet_text(t.id.grid, cands[i].initial).c_str());
  }
  return 0;
}

}  // namespace

search::StepVector parse_step(const std::string& text) {
  search::StepVector a;
  char comma = 0;
  std::istringstream in(text);
  if (!(in >> a.mx >> comma >> a.my) || comma != ',' || !in.eof()) {
    throw std::invalid_argument("--step '" + text + "': expected grid steps 'mx,my', e.g. 4,0");
  }
  return a;
}

std::string feet_text(const search::GridDefinition& g, uint32_t index) {
  const auto f = g.feet_xy_m(search::grid_coords(index, g.n));
  char buf[200];
  std::snprintf(buf, sizeof buf, "f1 (%.4f, %.4f)  f2 (%.4f, %.4f)  f3 (%.4f, %.4f)  f4 (%.4f, %.4f)", f[0].x,
                f[0].y, f[1].x, f[1].y, f[2].x, f[2].y, f[3].x, f[3].y);
  return buf;
}

search::ConfigTable load_checked(const std::string& path, const std::string& robot_path) {
  search::LoadOptions opt;
  if (!robot_path.empty()) opt.expect_robot_hash = crawl6::gait::load_robot_description(robot_path).content_hash;
  return search::load_table(path, opt);
}

}  // namespace crawl6::tools::gait

int main(int argc, char** argv) {
  using namespace crawl6::tools::gait;
  CLI::App app{"crawl6-gait: parameter-space gait search (thesis chapter 3)"};
  app.require_subcommand(1);

  ConfigsArgs cfa;
  CLI::App* configs = app.add_subcommand("configs", "configuration evaluation (3.3.1): IK over the whole grid");
  configs->add_option("--robot", cfa.robot, "robot description JSON")->required();
  configs->add_option("--out", cfa.out, "configuration table to write")->required();
  configs->add_option("--n", cfa.n, "grid points per dimension")->check(CLI::Range(2, 15));
  configs->add_option("--range", cfa.range_m, "grid range d in m (default: 12/22 of the average width)");
  configs->add_option("--threads", cfa.threads, "threads")->check(CLI::Range(1, 64));
  configs->add_flag("--resume", cfa.resume, "finish a partial table left by Ctrl-C");
  configs->add_flag("--quiet", cfa.quiet, "no progress line");
  configs->add_flag("--no-prefilter", cfa.no_prefilter,
                    "solve every configuration to the end: without it, ones a Newton-step prediction puts far "
                    "beyond a servo limit, and ones whose IK stalls (halves a step after the second), are "
                    "stored as rejected (same feasible records; IK outcome and CoM unknown)");

  SamplesArgs sa;
  CLI::App* samples = app.add_subcommand("samples", "sample evaluation (3.3.2): counts per gait and step vector");
  samples->add_option("--configs", sa.configs, "configuration table (from `configs`)")->required();
  samples->add_option("--robot", sa.robot, "robot description; the table must have been made for it");
  samples->add_option("--threads", sa.threads, "threads")->check(CLI::Range(1, 64));
  samples->add_flag("--all-sequences", sa.all_sequences, "all six McGhee sequences instead of the reduced three");
  samples->add_option("--csv", sa.csv, "write every cell to this CSV file");

  CandidatesArgs ca;
  CLI::App* cand = app.add_subcommand("candidates", "best initial configurations for one gait and step vector");
  cand->add_option("--configs", ca.configs, "configuration table")->required();
  cand->add_option("--robot", ca.robot, "robot description; the table must have been made for it");
  cand->add_option("--gait", ca.gait, "gait sequence, e.g. 1342")->required();
  cand->add_option("--step", ca.step, "step vector in grid steps 'mx,my', e.g. 4,0")->required();
  cand->add_option("--k", ca.k, "how many")->check(CLI::Range(1, 1000000));

  PathsArgs pa;
  CLI::App* paths = app.add_subcommand("paths", "path evaluation (3.3.3) of the best candidates");
  add_path_options(paths, &pa);
  SpinArgs spa;
  CLI::App* spin = app.add_subcommand("spin", "spinning gaits (5.1.2), both directions");
  add_spin_options(spin, &spa);
  ArcArgs aa;
  CLI::App* arc = app.add_subcommand("arc", "turning crawl gaits along arcs, left and right, on and off the grid");
  add_arc_options(arc, &aa);
  RobustnessArgs ra;
  CLI::App* robust = app.add_subcommand(
      "robustness", "the margin of each gait of a selection file under servo-angle errors (default +-1 deg on all six)");
  add_robustness_options(robust, &ra);
  PlotArgs pla;
  CLI::App* plot = app.add_subcommand("plot", "PNG figures with gnuplot");
  add_plot_options(plot, &pla);

  CLI11_PARSE(app, argc, argv);
  try {
    if (configs->parsed()) return run_configs(cfa);
    if (samples->parsed()) return run_samples(sa);
    if (cand->parsed()) return run_candidates(ca);
    if (paths->parsed()) return run_paths(pa);
    if (spin->parsed()) return run_spin(spa);
    if (arc->parsed()) return run_arc(aa);
    if (plot->parsed()) return run_plot(pla);
    if (robust->parsed()) return run_robustness(ra);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crawl6-gait: %s\n", e.what());
    return 1;
  }
}
