// Fixed-rate loop on absolute deadlines through hal::Clock, measuring its own period error.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "firmware/timing_stats.h"
#include "hal/clock.h"
#include "hal/status.h"

namespace crawl6::firmware {

struct LoopConfig {
  double rate_hz = 50.0;  // 1..1000
};
bool validate(const LoopConfig& config, std::string* why);

// What one tick is told about time. Period error = wake - deadline (how late the tick began).
struct TickInfo {
  std::int64_t tick = 0;          // 0, 1, 2, ... ticks run so far
  std::int64_t deadline_ns = 0;   // the absolute deadline this tick was scheduled for
  std::int64_t wake_ns = 0;       // when it really began
  double dt_s = 0.0;              // nominal time since the previous tick (more after skipped deadlines)
  double period_s = 0.0;          // the loop's nominal period: what one tick may advance motion by
  std::int64_t missed_streak = 0; // consecutive ticks that ended after the next deadline
  std::int64_t overruns = 0;      // all such ticks since start
  hal::Status sleep_status = hal::Status::ok;  // what the clock's sleep returned
  const TimingHistogram* period_error = nullptr;
  const TimingHistogram* compute = nullptr;
};

class LoopBody {
 public:
  virtual ~LoopBody() = default;
  // One tick of work. Return false to end the loop (e.g. after a SIGTERM shutdown).
  virtual bool tick(const TickInfo& info) = 0;
};

// deadline += period after every tick; never a relative sleep, so the rate does not drift.
// A tick that ends after the next deadline is an overrun: the loop then skips to the first
// deadline still in the future (no burst of catch-up ticks) and hands the skipped time to the
// next tick in dt_s.
class Loop {
 public:
  Loop(hal::Clock& clock, const LoopConfig& config);
  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;

  // Runs until body.tick returns false, *stop becomes true, or max_ticks ticks (< 0: no limit).
  // Returns the number of ticks run by this call.
  std::int64_t run(LoopBody& body, const std::atomic<bool>* stop = nullptr, std::int64_t max_ticks = -1);

  std::int64_t period_ns() const { return period_ns_; }
  const TimingHistogram& period_error() const { return period_error_; }
  const TimingHistogram& compute() const { return compute_; }
  std::int64_t overruns() const { return overruns_; }
  std::int64_t missed_streak() const { return missed_streak_; }
  std::int64_t ticks() const { return ticks_; }

 private:
  hal::Clock& clock_;
  std::int64_t period_ns_;
  bool started_ = false;
  std::int64_t deadline_ns_ = 0;
  std::int64_t ticks_ = 0;
  std::int64_t overruns_ = 0;
  std::int64_t missed_streak_ = 0;
  std::int64_t pending_periods_ = 1;  // periods the next tick covers
  TimingHistogram period_error_;
  TimingHistogram compute_;
};

// Outcome of asking the kernel for real-time treatment; never fatal.
struct RealtimeReport {
  bool fifo = false;    // SCHED_FIFO granted
  bool locked = false;  // mlockall(MCL_CURRENT | MCL_FUTURE) granted
  std::string text;     // one line for the log / sd_notify STATUS
};
// Start-up only (Linux syscalls; keep out of the tick): SCHED_FIFO at `priority` (1..99) for
// the calling thread and, when lock_memory, mlockall. Reports what was refused and why (errno
// text) instead of failing, so the daemon still runs unprivileged on a development host.
RealtimeReport request_realtime(int priority, bool lock_memory = true);

}  // namespace crawl6::firmware
