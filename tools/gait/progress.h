// Progress line with rate and ETA for the host tools' long runs (stderr): "\r"-rewritten on a
// terminal, one line every few seconds otherwise so logs stay readable. The search itself only
// reports counts (EvalOptions::progress); drawing them is the front end's job.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace crawl6::tools::gait {

// "configs  123456/531441  23.2%  45.1 k/s  ETA 0:09" (pure, for tests). The ETA is omitted
// until some work is done.
std::string format_progress(const std::string& what, uint64_t done, uint64_t total, double elapsed_s);

class ProgressLine {
 public:
  // `out` null disables the line. `is_tty` chooses "\r" rewriting (period 0.25 s) or plain
  // lines (period 5 s).
  ProgressLine(std::FILE* out, std::string what, uint64_t total, bool is_tty);
  // Call as often as you like; prints at most once per period.
  void update(uint64_t done);
  // Final line with the total time.
  void finish(uint64_t done);

 private:
  std::FILE* out_;
  std::string what_;
  uint64_t total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace crawl6::tools::gait
