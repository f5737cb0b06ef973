// Progress line formatting and rate limiting.
#include "tools/gait/progress.h"

#include <cmath>

namespace crawl6::tools::gait {

std::string format_progress(const std::string& what, uint64_t done, uint64_t total, double elapsed_s) {
  char buf[160];
  const double pct = total ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0;
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  int n = std::snprintf(buf, sizeof buf, "%s %llu/%llu %5.1f%%", what.c_str(),
                        static_cast<unsigned long long>(done), static_cast<unsigned long long>(total), pct);
  if (rate >= 1000.0) {
    n += std::snprintf(buf + n, sizeof buf - n, "  %.1f k/s", rate / 1000.0);
  } else {
    n += std::snprintf(buf + n, sizeof buf - n, "  %.1f /s", rate);
  }
  if (done > 0 && done < total && rate > 0) {
    const long long eta = std::llround(static_cast<double>(total - done) / rate);
    std::snprintf(buf + n, sizeof buf - n, "  ETA %lld:%02lld", eta / 60, eta % 60);
  }
  return buf;
}

ProgressLine::ProgressLine(std::FILE* out, std::string what, uint64_t total, bool is_tty)
    : out_(out), what_(std::move(what)), total_(total), tty_(is_tty),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

void ProgressLine::update(uint64_t done) {
  if (!out_) return;
  const auto now = std::chrono::steady_clock::now();
  const double period_s = tty_ ? 0.25 : 5.0;
  if (std::chrono::duration<double>(now - last_).count() < period_s) return;
  last_ = now;
  const std::string line =
      format_progress(what_, done, total_, std::chrono::duration<double>(now - start_).count());
  std::fprintf(out_, tty_ ? "\r%s\x1b[K" : "%s\n", line.c_str());
  std::fflush(out_);
}

void ProgressLine::finish(uint64_t done) {
  if (!out_) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::string line = format_progress(what_, done, total_, s);
  std::fprintf(out_, tty_ ? "\r%s  in %.1f s\x1b[K\n" : "%s  in %.1f s\n", line.c_str(), s);
  std::fflush(out_);
}

}  // namespace crawl6::tools::gait
