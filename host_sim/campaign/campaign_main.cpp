// crawl6-campaign: Monte-Carlo robustness campaign of the compiled-in gaits on the host simulation,
// on Open MPI (mpirun -n N) or as one plain process. Rank 0 hands out runs on request (and runs
// some itself on a worker thread; only its main thread calls MPI), collects the rows, checkpoints
// each one and writes runs.csv, summary.txt and the histograms.
#include <mpi.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "host_sim/campaign/campaign.h"
#include "host_sim/output.h"
#include "tables/builtin_tables.h"

namespace {

using namespace crawl6;
using namespace crawl6::host_sim::campaign;

enum Tag : int { kReady = 1, kResult = 2, kWork = 3, kStop = 4, kSetup = 5 };

std::string source_dir() {
  const char* env = std::getenv("CRAWL6_SOURCE_DIR");
  return env ? env : CRAWL6_SOURCE_DIR_DEFAULT;
}

struct Args {
  std::string robot_path = source_dir() + "/gait/robots/reference.json";
  std::string perturbation_path = source_dir() + "/host_sim/campaign/realistic.toml";
  std::vector<std::string> gaits;
  std::int64_t runs = 10;
  std::int64_t cycles = 2;
  double period_s = 0.0;
  double timestep_s = 1e-4;
  std::uint64_t seed = 1;
  std::string out_dir = "build/campaign-out";
  bool resume = false;
  bool no_plots = false;
  bool quiet = false;
};

// Parses and checks everything; on rank 0 prints the errors. Returns the exit code or -1 to go on.
int parse(int argc, char** argv, bool print, Args* a, CampaignParams* p) {
  CLI::App app{"crawl6-campaign: Monte-Carlo campaign of the compiled-in gaits under perturbations drawn from a TOML "
               "file (mpirun -n N crawl6-campaign ... or one plain process)",
               "crawl6-campaign"};
  app.add_option("--perturbation", a->perturbation_path, "perturbation distributions (TOML)")->capture_default_str();
  app.add_option("--gaits", a->gaits, "gaits to run, comma-separated (default: every compiled-in gait)")->delimiter(',');
  app.add_option("--runs", a->runs, "runs per gait")->capture_default_str()->check(CLI::Range(1, 1000000));
  app.add_option("--cycles", a->cycles, "gait cycles per run")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--period", a->period_s, "cycle time in s (default: each gait's own)")->check(CLI::Range(0.1, 600.0));
  app.add_option("--timestep", a->timestep_s, "physics time step in s (must divide the 20 ms tick)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 2e-3));
  app.add_option("--seed", a->seed, "campaign seed (each run's draw is a function of seed, gait and run index)")
      ->capture_default_str();
  app.add_option("--out", a->out_dir, "output directory (checkpoint.csv, runs.csv, summary.txt, hist_<gait>.png)")
      ->capture_default_str();
  app.add_option("--robot", a->robot_path, "robot description JSON")->capture_default_str()->check(CLI::ExistingFile);
  app.add_flag("--resume", a->resume,
               "continue the campaign in --out (also done automatically when --out holds a checkpoint with the same "
               "parameters; with --resume a missing checkpoint is an error)");
  app.add_flag("--no-plots", a->no_plots, "skip the gnuplot histograms");
  app.add_flag("--quiet", a->quiet, "no progress line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (!print) return e.get_exit_code() == 0 ? 0 : 2;
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  const tables::TableSet& set = tables::builtin_table_set();
  if (a->gaits.empty()) {
    for (std::size_t i = 0; i < set.gait_count; ++i) a->gaits.push_back(set.gaits[i]->name);
  }
  if (a->gaits.empty()) {
    if (print) std::fprintf(stderr, "crawl6-campaign: no gait is compiled into this build (stand-only tables)\n");
    return 2;
  }
  for (const std::string& g : a->gaits) {
    const int i = tables::find_gait(set, g.c_str());
    if (i < 0) {
      if (print) {
        std::fprintf(stderr, "crawl6-campaign: --gaits: '%s' is not compiled in; compiled in:", g.c_str());
        for (std::size_t k = 0; k < set.gait_count; ++k) std::fprintf(stderr, " %s", set.gaits[k]->name);
        std::fprintf(stderr, "\n");
      }
      return 2;
    }
    const tables::GaitTable& gt = *set.gaits[i];
    if (a->period_s > 0 && (a->period_s < gt.min_period_s || a->period_s > gt.max_period_s)) {
      if (print) {
        std::fprintf(stderr, "crawl6-campaign: --period %g: gait %s allows [%g, %g] s\n", a->period_s, g.c_str(),
                     gt.min_period_s, gt.max_period_s);
      }
      return 2;
    }
  }
  try {
    p->perturbation = load_perturbation(a->perturbation_path);
  } catch (const PerturbationError& e) {
    if (print) std::fprintf(stderr, "crawl6-campaign: %s\n", e.what());
    return 2;
  }
  p->seed = a->seed;
  p->gaits = a->gaits;
  p->runs = a->runs;
  p->cycles = a->cycles;
  p->period_s = a->period_s;
  p->timestep_s = a->timestep_s;
  return -1;
}

// Rank 0: hands out tasks to the other ranks and to its own worker thread, checkpoints each result.
class Coordinator {
 public:
  Coordinator(const CampaignParams& p, const gait::RobotDescription& robot, const std::vector<Task>& todo,
              Checkpoint& ckpt, int ranks, bool progress)
      : p_(p), robot_(robot), todo_(todo.begin(), todo.end()), ckpt_(ckpt), ranks_(ranks),
        progress_(progress), tty_(isatty(2) == 1), start_(std::chrono::steady_clock::now()), last_(start_) {}

  void run() {
    const std::size_t total = todo_.size();
    std::thread worker([this] { work(); });
    int stopped = 0;
    std::size_t done = 0;
    while ((done < total || stopped < ranks_ - 1) && !failed_) {
      bool busy = false;
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (flag) {
        busy = true;
        int len = 0;
        MPI_Get_count(&st, MPI_CHAR, &len);
        std::string row(static_cast<std::size_t>(len), '\0');
        MPI_Recv(row.data(), len, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (st.MPI_TAG == kResult) {
          ckpt_.append(row);
          ++done;
        }
        Task t;
        if (take(&t)) {
          const long long msg[2] = {t.gait, static_cast<long long>(t.index)};
          MPI_Send(msg, 2, MPI_LONG_LONG, st.MPI_SOURCE, kWork, MPI_COMM_WORLD);
        } else {
          MPI_Send(nullptr, 0, MPI_LONG_LONG, st.MPI_SOURCE, kStop, MPI_COMM_WORLD);
          ++stopped;
        }
      }
      for (const std::string& row : drain()) {
        ckpt_.append(row);
        ++done;
        busy = true;
      }
      show_progress(done, total, false);
      if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    worker.join();
    if (error_) std::rethrow_exception(error_);
    show_progress(done, total, true);
  }

 private:
  // On stderr: rewritten in place on a terminal (4 a second), a line every 10 s otherwise (logs);
  // the rate and ETA count this session's runs only (a resumed campaign's earlier ones are not).
  void show_progress(std::size_t done, std::size_t total, bool final_line) {
    if (!progress_) return;
    const auto now = std::chrono::steady_clock::now();
    if (!final_line && std::chrono::duration<double>(now - last_).count() < (tty_ ? 0.25 : 10.0)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const std::string line = format_progress(done, total, s);
    if (final_line) {
      std::fprintf(stderr, tty_ ? "\r%s  in %.1f s\x1b[K\n" : "%s  in %.1f s\n", line.c_str(), s);
    } else {
      std::fprintf(stderr, tty_ ? "\r%s\x1b[K" : "%s\n", line.c_str());
    }
    std::fflush(stderr);
  }
  bool take(Task* t) {
    std::lock_guard<std::mutex> lock(mu_);
    if (todo_.empty()) return false;
    *t = todo_.front();
    todo_.pop_front();
    return true;
  }
  std::vector<std::string> drain() {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<std::string> out(results_.begin(), results_.end());
    results_.clear();
    return out;
  }
  void work() {
    const tables::TableSet& set = tables::builtin_table_set();
    Task t;
    try {
      while (take(&t)) {
        std::string row = run_row(p_, t, robot_, set);
        std::lock_guard<std::mutex> lock(mu_);
        results_.push_back(std::move(row));
      }
    } catch (...) {
      error_ = std::current_exception();  // e.g. out of memory; the main thread rethrows it (MPI_Abort)
      failed_ = true;
    }
  }

  const CampaignParams& p_;
  const gait::RobotDescription& robot_;
  std::mutex mu_;
  std::deque<Task> todo_;
  std::vector<std::string> results_;
  std::exception_ptr error_;
  std::atomic<bool> failed_{false};
  Checkpoint& ckpt_;
  int ranks_;
  bool progress_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
};

// Ranks > 0: ask for work, run it, send the row back, until told to stop.
void serve(const CampaignParams& p, const gait::RobotDescription& robot) {
  const tables::TableSet& set = tables::builtin_table_set();
  MPI_Send(nullptr, 0, MPI_CHAR, 0, kReady, MPI_COMM_WORLD);
  for (;;) {
    long long msg[2] = {0, 0};
    MPI_Status st;
    MPI_Recv(msg, 2, MPI_LONG_LONG, 0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    if (st.MPI_TAG == kStop) return;
    const std::string row = run_row(p, Task{static_cast<int>(msg[0]), static_cast<std::int64_t>(msg[1])}, robot, set);
    MPI_Send(row.data(), static_cast<int>(row.size()), MPI_CHAR, 0, kResult, MPI_COMM_WORLD);
  }
}

int campaign(int argc, char** argv, int rank, int ranks) {
  Args a;
  CampaignParams p;
  // Every rank parses the same command line; rank 0 alone also checks the output directory, then
  // tells the others whether to go on (so a bad checkpoint stops every rank cleanly).
  int rc = parse(argc, argv, rank == 0, &a, &p);
  const gait::RobotDescription robot = gait::load_robot_description(a.robot_path);
  const tables::TableSet& set = tables::builtin_table_set();
  const std::string canonical = p.canonical(robot, set);
  std::unique_ptr<Checkpoint> ckpt;
  std::vector<Task> todo;
  if (rank == 0 && rc < 0) {
    const std::string path = a.out_dir + "/checkpoint.csv";
    try {
      if (a.resume && !file_exists(path)) throw std::runtime_error("--resume: no checkpoint at " + path);
      host_sim::make_directories(a.out_dir);
      ckpt = std::make_unique<Checkpoint>(path, canonical);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "crawl6-campaign: %s\n", e.what());
      rc = 2;
    }
    if (ckpt) {
      for (const Task& t : all_tasks(p)) {
        if (!ckpt->rows().count({p.gaits[t.gait], t.index})) todo.push_back(t);
      }
      if (!a.quiet) {
        std::fprintf(stderr, "crawl6-campaign: %zu gaits x %lld runs on %d rank%s%s\n", p.gaits.size(),
                     static_cast<long long>(p.runs), ranks, ranks == 1 ? "" : "s",
                     ckpt->resumed() ? (", resuming: " + std::to_string(ckpt->rows().size()) + " runs done").c_str() : "");
      }
    }
  }
  int go = rc < 0 ? 1 : 0;
  MPI_Bcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!go) return rc < 0 ? 2 : rc;
  if (rc >= 0) {
    // Rank 0 accepted the command line but this rank did not (e.g. the perturbation file is not
    // readable on this node): say so and end the whole job.
    parse(argc, argv, true, &a, &p);
    throw std::runtime_error("this rank cannot run the campaign rank 0 accepted (files must be readable at the same "
                             "paths on every node)");
  }
  if (rank != 0) {
    serve(p, robot);
    return 0;
  }
  Coordinator(p, robot, todo, *ckpt, ranks, !a.quiet).run();
  std::vector<std::string> rows;
  for (const Task& t : all_tasks(p)) rows.push_back(ckpt->rows().at({p.gaits[t.gait], t.index}));
  std::string why;
  const std::string summary = write_outputs(a.out_dir, p, rows, a.no_plots, &why);
  std::printf("%s", summary.c_str());
  std::printf("outputs: %s/runs.csv, %s/summary.txt, %s/checkpoint.csv%s\n", a.out_dir.c_str(), a.out_dir.c_str(),
              a.out_dir.c_str(), a.no_plots ? "" : (", " + a.out_dir + "/hist_<gait>.png").c_str());
  if (!why.empty()) std::printf("plots: not written: %s\n", why.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Only the main thread calls MPI (rank 0's runs go on a worker thread): FUNNELED is enough. Without
  // mpirun this is Open MPI's singleton init: one rank.
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int rc = 1;
  try {
    rc = campaign(argc, argv, rank, ranks);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crawl6-campaign (rank %d): %s\n", rank, e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return rc;
}
