// Snake-order, chunked, multi-threaded configuration evaluation.
#include "gait/search/config_eval.h"

#include <chrono>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace crawl6::gait::search {

EvalStats evaluate_configs(ConfigTable* t, const SolverFactory& make_solver, const EvalOptions& opt) {
  if (opt.threads < 1) throw std::invalid_argument("threads must be >= 1, got " + std::to_string(opt.threads));
  const GridDefinition& grid = t->id.grid;
  const int n = grid.n;
  std::vector<size_t> todo;
  EvalStats st;
  for (size_t c = 0; c < t->chunks.size(); ++c) {
    if (!t->chunk_done[c]) {
      todo.push_back(c);
      st.to_do += t->chunks[c].end - t->chunks[c].begin;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<size_t> next{0};
  std::atomic<uint64_t> done{0};  // for the progress line, includes chunks later abandoned
  std::atomic<uint64_t> kept{0};
  std::atomic<uint64_t> rejected{0};
  std::atomic<int> running{0};
  std::mutex err_mu;
  std::exception_ptr err;
  auto stopped = [&] { return opt.stop && opt.stop->load(std::memory_order_relaxed); };
  const std::function<void(uint64_t, uint64_t)>* inline_progress = nullptr;  // single-thread runs

  auto worker = [&] {
    try {
      std::unique_ptr<ConfigSolver> solver = make_solver();
      solver->set_prefilter(opt.prefilter);
      for (size_t i = next++; i < todo.size(); i = next++) {
        const Chunk& ch = t->chunks[todo[i]];
        bool abandoned = false;
        uint64_t chunk_rejected = 0;
        for (uint64_t k = ch.begin; k < ch.end; ++k) {
          if (stopped()) {
            abandoned = true;
            break;
          }
          const GridCoords c = snake_coords(k, n);
          const FeetXY feet = grid.feet_xy_m(c);
          ConfigRecord r;
          if (k == ch.begin) {
            r = solver->solve_cold(feet);
          } else if (opt.prefilter && solver->rejects(feet)) {
            r.flags = kRejected;
          } else {
            r = solver->solve_warm(feet);
          }
          r.flags = static_cast<uint8_t>(r.flags & (kIkOk | kWithinLimits | kClearanceOk | kRejected));
          if (r.has(kRejected)) {  // a solver's stray fields must not leak into a rejected record
            r = ConfigRecord{};
            r.flags = kRejected;
            ++chunk_rejected;
          }
          if (r.has(kIkOk) && r.has(kWithinLimits) && r.has(kClearanceOk)) r.flags |= kFeasible;
          r.flags |= kEvaluated;
          t->records[config_index(c, n)] = r;
          const uint64_t d = done.fetch_add(1, std::memory_order_relaxed) + 1;
          if (inline_progress && d % 1024 == 0) (*inline_progress)(d, st.to_do);
        }
        if (abandoned) {
          for (uint64_t k = ch.begin; k < ch.end; ++k) t->records[config_index(snake_coords(k, n), n)] = ConfigRecord{};
          break;
        }
        t->chunk_done[todo[i]] = 1;
        kept += ch.end - ch.begin;
        rejected += chunk_rejected;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(err_mu);
      if (!err) err = std::current_exception();
      next = todo.size();  // the others finish their chunk and stop
    }
    --running;
  };

  const int nthreads = std::max(1, std::min<int>(opt.threads, static_cast<int>(std::max<size_t>(1, todo.size()))));
  running = nthreads;
  if (nthreads == 1) {
    // No thread at all: the caller's thread does the work (and targets without working threads,
    // such as this project's qemu-arm test runs, can use the driver).
    inline_progress = opt.progress ? &opt.progress : nullptr;
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int i = 0; i < nthreads; ++i) pool.emplace_back(worker);
    while (running.load() > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (opt.progress) opt.progress(done.load(), st.to_do);
    }
    for (std::thread& th : pool) th.join();
  }
  if (opt.progress) opt.progress(done.load(), st.to_do);
  if (err) std::rethrow_exception(err);
  st.evaluated = kept.load();
  st.rejected = rejected.load();
  st.interrupted = stopped() && !t->complete();
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace crawl6::gait::search
