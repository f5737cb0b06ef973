// crawl6-design: geometry co-design of the crawl6 robot (thesis 6.1, 6.3): optimises a robot
// description for the combined workspace with NLopt, candidates evaluated over Open MPI ranks.
// Rank 0 runs the optimiser; every evaluation is broadcast and computed by all ranks together.
#include <mpi.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "tools/design/evaluate.h"
#include "tools/design/geometry.h"
#include "tools/design/optimize.h"
#include "tools/design/settings.h"

namespace design = crawl6::tools::design;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

enum Op : int { kStop = 0, kEval = 1 };

design::Metrics candidate(const nlohmann::json& tmpl, const design::Settings& s, const std::vector<double>& p, int n,
                          const design::Collective& c, int threads) {
  nlohmann::json d;
  try {
    d = design::build_description(tmpl, p);
  } catch (const std::exception& e) {
    design::Metrics m;
    m.status = 1;
    m.problem = e.what();
    m.n = n;
    m.objective = design::objective_value(m, s.weights, s.spin);
    return m;
  }
  return design::evaluate_description(d, s, n, c, threads);
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);

  CLI::App app{"crawl6-design: geometry co-design for the combined workspace (NLopt; run under mpirun for more ranks)"};
  std::string robot = "gait/robots/reference.json", bounds = "tools/design/default.toml";
  design::RunOptions o;
  int threads = 1;
  bool list = false;
  app.add_option("--robot", robot, "template robot description (start point; masses etc. kept)");
  app.add_option("--bounds", bounds, "bounds/weights TOML file");
  app.add_option("--journal", o.journal_path, "journal of evaluations (required; replayed with --resume)");
  app.add_flag("--resume", o.resume, "continue the run recorded in --journal");
  app.add_option("--out", o.out_json, "write the best description here (JSON)");
  app.add_option("--report", o.report, "write the comparison report here (Markdown)");
  app.add_option("--name", o.name, "name field of the written description");
  app.add_option("--global", o.global_algorithm, "NLopt global method (GN_CRS2_LM, GN_ISRES, GN_DIRECT_L, GN_DIRECT_L_RAND, GN_ESCH)");
  app.add_option("--global-evals", o.global_evals, "evaluations of the global stage on the screen grid")->check(CLI::Range(0, 1000000));
  app.add_option("--population", o.population, "population of the global method (0: NLopt's default)")->check(CLI::Range(0, 100000));
  app.add_option("--survivors", o.survivors, "best screen candidates re-evaluated on the full grid")->check(CLI::Range(0, 1000));
  app.add_option("--local", o.local_algorithm, "NLopt local method (LN_COBYLA, LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD)");
  app.add_option("--local-evals", o.local_evals, "evaluations of the local stage on the full grid")->check(CLI::Range(0, 1000000));
  app.add_option("--local-n", o.local_n, "grid of the local stage (default: the full grid; a coarser one is cheaper, "
                 "its best point is then evaluated on the full grid)")->check(CLI::Range(0, 11));
  app.add_option("--local-step", o.local_step, "initial step of the local method, fraction of each range")->check(CLI::Range(1e-4, 0.5));
  app.add_option("--seed", o.seed, "NLopt random seed");
  app.add_option("--threads", threads, "threads per rank")->check(CLI::Range(1, 64));
  app.add_option("--stop-after", o.stop_after, "stop after this many new evaluations (exit 3; for tests of --resume)")
      ->check(CLI::Range(0, 1000000));
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no progress line");
  app.add_flag("--list-params", list, "list every design parameter with the template's value and its buildable range, and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = rank == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 2);
    MPI_Finalize();
    return code;
  }
  if (list) {
    int rc = 0;
    if (rank == 0) {
      try {
        const std::vector<double> ref = design::extract_params(read_json(robot));
        std::printf("%-24s %12s  %-16s  %s\n", "parameter", robot.c_str(), "buildable range", "meaning");
        for (size_t i = 0; i < ref.size(); ++i) {
          const auto& p = design::param_specs()[i];
          char range[64];
          std::snprintf(range, sizeof range, "[%g, %g]", p.hard_min, p.hard_max);
          std::printf("%-24s %12.6g  %-16s  %s\n", p.name, ref[i], range, p.meaning);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "crawl6-design: %s\n", e.what());
        rc = 1;
      }
    }
    MPI_Finalize();
    return rc;
  }
  if (o.journal_path.empty()) {
    if (rank == 0) std::fprintf(stderr, "crawl6-design: --journal is required (the record of evaluations that --resume replays)\n");
    MPI_Finalize();
    return 2;
  }
  o.progress = !quiet;
  o.template_name = robot;
  int code = 0;
  try {
    // Every rank loads the same files: a bad file fails on every rank before any collective.
    const nlohmann::json tmpl = read_json(robot);
    const std::vector<double> ref = design::extract_params(tmpl);
    const design::Settings s = design::load_settings(bounds, ref);
    const std::vector<double> round_trip = design::extract_params(design::build_description(tmpl, ref));
    design::Collective c;
    c.rank = rank;
    c.size = size;
    if (size > 1) {
      c.or_bytes = [](void* b, size_t n) { MPI_Allreduce(MPI_IN_PLACE, b, static_cast<int>(n), MPI_UNSIGNED_CHAR, MPI_BOR, MPI_COMM_WORLD); };
      c.sum = [](double* v, size_t n) { MPI_Allreduce(MPI_IN_PLACE, v, static_cast<int>(n), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD); };
    }
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    const int count = static_cast<int>(ref.size());
    if (rank != 0) {
      for (;;) {
        int hdr[2] = {0, 0};
        MPI_Bcast(hdr, 2, MPI_INT, 0, MPI_COMM_WORLD);
        if (hdr[0] == kStop) break;
        std::vector<double> p(count);
        MPI_Bcast(p.data(), count, MPI_DOUBLE, 0, MPI_COMM_WORLD);
        candidate(tmpl, s, p, hdr[1], c, threads);
      }
    } else {
      o.stop = &g_stop;
      design::RunResult r;
      try {
        r = design::run_design(s, tmpl, o, [&](const std::vector<double>& p, int n) {
          int hdr[2] = {kEval, n};
          if (size > 1) {
            MPI_Bcast(hdr, 2, MPI_INT, 0, MPI_COMM_WORLD);
            MPI_Bcast(const_cast<double*>(p.data()), count, MPI_DOUBLE, 0, MPI_COMM_WORLD);
          }
          return candidate(tmpl, s, p, n, c, threads);
        });
      } catch (...) {
        int hdr[2] = {kStop, 0};
        if (size > 1) MPI_Bcast(hdr, 2, MPI_INT, 0, MPI_COMM_WORLD);
        throw;
      }
      int hdr[2] = {kStop, 0};
      if (size > 1) MPI_Bcast(hdr, 2, MPI_INT, 0, MPI_COMM_WORLD);
      std::printf("%d new evaluations, %d replayed from %s, %d rank(s)\n", r.new_evaluations, r.replayed, o.journal_path.c_str(), size);
      code = r.exit_code;
      if (code == 0) {
        std::printf("best: objective %.3f (reference %.3f); transition margin %.2f mm (reference %.2f), spins %.2f / %.2f mm "
                    "(reference %.2f / %.2f)\n",
                    r.best_full.objective, r.reference_full.objective, 1000 * r.best_full.transition_margin_m,
                    1000 * r.reference_full.transition_margin_m, 1000 * r.best_full.spin_margin_m[0], 1000 * r.best_full.spin_margin_m[1],
                    1000 * r.reference_full.spin_margin_m[0], 1000 * r.reference_full.spin_margin_m[1]);
        if (!o.out_json.empty()) std::printf("description: %s\n", o.out_json.c_str());
        if (!o.report.empty()) std::printf("report: %s\n", o.report.c_str());
      } else {
        std::fprintf(stderr, "crawl6-design: stopped (%s); continue with --resume\n", code == 3 ? "--stop-after" : "signal");
      }
    }
    (void)round_trip;
  } catch (const std::exception& e) {
    if (rank == 0) std::fprintf(stderr, "crawl6-design: %s\n", e.what());
    code = 1;
  }
  MPI_Finalize();
  return code;
}
