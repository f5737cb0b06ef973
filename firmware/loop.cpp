// Absolute-deadline fixed-rate loop and the start-up real-time request helper.
#include "firmware/loop.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

namespace crawl6::firmware {

bool validate(const LoopConfig& config, std::string* why) {
  if (!(config.rate_hz >= 1.0 && config.rate_hz <= 1000.0)) {
    if (why) {
      std::ostringstream os;
      os << "loop rate_hz (" << config.rate_hz << ") must be within [1, 1000]";
      *why = os.str();
    }
    return false;
  }
  return true;
}

Loop::Loop(hal::Clock& clock, const LoopConfig& config)
    : clock_(clock), period_ns_(static_cast<std::int64_t>(std::llround(1e9 / config.rate_hz))) {}

std::int64_t Loop::run(LoopBody& body, const std::atomic<bool>* stop, std::int64_t max_ticks) {
  if (!started_) {
    deadline_ns_ = clock_.now_ns() + period_ns_;
    started_ = true;
  }
  std::int64_t ran = 0;
  while (max_ticks < 0 || ran < max_ticks) {
    if (stop && stop->load(std::memory_order_acquire)) break;
    const hal::Status slept = clock_.sleep_until_ns(deadline_ns_);
    const std::int64_t wake_ns = clock_.now_ns();
    period_error_.add(wake_ns - deadline_ns_);

    TickInfo info;
    info.tick = ticks_;
    info.deadline_ns = deadline_ns_;
    info.wake_ns = wake_ns;
    info.dt_s = static_cast<double>(pending_periods_ * period_ns_) * 1e-9;
    info.period_s = static_cast<double>(period_ns_) * 1e-9;
    info.missed_streak = missed_streak_;
    info.overruns = overruns_;
    info.sleep_status = slept;
    info.period_error = &period_error_;
    info.compute = &compute_;
    const bool go_on = body.tick(info);
    ++ticks_;
    ++ran;

    const std::int64_t done_ns = clock_.now_ns();
    compute_.add(done_ns - wake_ns);
    deadline_ns_ += period_ns_;
    pending_periods_ = 1;
    if (done_ns > deadline_ns_) {
      ++overruns_;
      ++missed_streak_;
      // Skip every deadline already past; the skipped time goes to the next tick's dt.
      const std::int64_t behind = (done_ns - deadline_ns_) / period_ns_ + 1;
      deadline_ns_ += behind * period_ns_;
      pending_periods_ += behind;
    } else {
      missed_streak_ = 0;
    }
    if (!go_on) break;
  }
  return ran;
}

RealtimeReport request_realtime(int priority, bool lock_memory) {
  RealtimeReport r;
  std::ostringstream os;
  sched_param sp{};
  sp.sched_priority = priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  r.fifo = (err == 0);
  if (r.fifo) {
    os << "SCHED_FIFO priority " << priority;
  } else {
    os << "SCHED_FIFO refused (" << std::strerror(err) << ")";
  }
  if (!lock_memory) {
    os << ", memory not locked (not requested)";
    r.text = os.str();
    return r;
  }
  r.locked = (mlockall(MCL_CURRENT | MCL_FUTURE) == 0);
  if (r.locked) {
    os << ", memory locked";
  } else {
    os << ", mlockall refused (" << std::strerror(errno) << ")";
  }
  r.text = os.str();
  return r;
}

}  // namespace crawl6::firmware
