// bench_campaign: throughput of crawl6-campaign (runs per minute, wall clock) on 1 rank (a plain
// process) and on 2 MPI ranks, the same runs side by side, and their ratio against the goal
// (>= 1.8x on 2 cores). The two campaigns' runs.csv must be the same bytes (checked). Wall time on
// a shared machine includes other processes: compare the two lines of one run, not across runs.
// Usage: bench_campaign [--runs N] (default 6 runs of crawl_forward, 1 cycle at 8 s, time step 1e-4 s;
// an even N splits evenly over 2 ranks)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace {

constexpr double kGoalRatio = 1.8;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

double children_cpu_s() {
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// Wall seconds of one campaign into `out` (*cpu_s: CPU seconds of all its processes); < 0 when it
// failed.
double timed(const std::string& launcher, const std::string& out, int runs, double* cpu_s) {
  const std::string src = std::getenv("CRAWL6_SOURCE_DIR") ? std::getenv("CRAWL6_SOURCE_DIR") : CRAWL6_SOURCE_DIR_DEFAULT;
  const std::string cmd = launcher + CRAWL6_CAMPAIGN_EXE + " --gaits crawl_forward --runs " + std::to_string(runs) +
                          " --cycles 1 --period 8 --quiet --no-plots --perturbation " + src +
                          "/host_sim/campaign/realistic.toml --out " + out + " > " + out + ".log 2>&1";
  const double cpu0_s = children_cpu_s();
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  *cpu_s = children_cpu_s() - cpu0_s;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (rc != 0) {
    std::printf("  FAILED (exit %d): %s\n", WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, cmd.c_str());
    return -1.0;
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 6;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_campaign [--runs N]\n");
      return 2;
    }
  }
  if (runs < 2) {
    std::fprintf(stderr, "bench_campaign: --runs must be >= 2\n");
    return 2;
  }
  const std::string mpirun = CRAWL6_MPIEXEC;
  if (mpirun.empty() || mpirun.find("NOTFOUND") != std::string::npos) {
    std::printf("bench_campaign: no mpirun found at configure time: skipped\n");
    return 0;
  }
  char tmpl[] = "/tmp/crawl6-bench-campaign-XXXXXX";
  if (!::mkdtemp(tmpl)) {
    std::perror("mkdtemp");
    return 1;
  }
  const std::string dir = tmpl;
  std::printf("crawl6-campaign throughput: %d runs of crawl_forward (realistic.toml, 1 cycle at 8 s, 1e-4 s), wall clock\n",
              runs);
  double one_cpu_s = 0.0, two_cpu_s = 0.0;
  const double one_s = timed("", dir + "/n1", runs, &one_cpu_s);
  const double two_s = timed(mpirun + " --allow-run-as-root --bind-to none -n 2 ", dir + "/n2", runs, &two_cpu_s);
  int rc = 0;
  if (one_s > 0 && two_s > 0) {
    const bool same = read_file(dir + "/n1/runs.csv") == read_file(dir + "/n2/runs.csv");
    const double r1 = 60.0 * runs / one_s, r2 = 60.0 * runs / two_s;
    // CPU per run shows what MPI and the idle ranks cost; wall / CPU how much of the cores the
    // campaign got (another process's load lowers it for either line).
    std::printf("  1 rank (plain process): %6.1f s  %5.2f runs/min  (%.1f s CPU per run, %.2f cores busy)\n", one_s, r1,
                one_cpu_s / runs, one_cpu_s / one_s);
    std::printf("  2 ranks (mpirun -n 2):  %6.1f s  %5.2f runs/min  (%.1f s CPU per run, %.2f cores busy)\n", two_s, r2,
                two_cpu_s / runs, two_cpu_s / two_s);
    std::printf("  speed-up %.2fx (goal >= %.1fx on 2 cores) -> %s; runs.csv %s\n", r2 / r1, kGoalRatio,
                r2 / r1 >= kGoalRatio ? "met" : "NOT met", same ? "identical" : "DIFFERENT");
    if (!same) rc = 1;
  } else {
    rc = 1;
  }
  std::system(("rm -rf '" + dir + "'").c_str());
  return rc;
}
