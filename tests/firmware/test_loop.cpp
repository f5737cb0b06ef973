// Tests of firmware/loop and timing_stats: absolute deadlines, overruns, self-measurement.
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <vector>

#include "firmware/loop.h"
#include "firmware/timing_stats.h"
#include "hal/sim/manual_clock.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using firmware::TickInfo;

namespace {

// Records every tick; optionally burns simulated compute time.
struct Recorder final : firmware::LoopBody {
  hal::sim::ManualClock& clock;
  std::vector<TickInfo> ticks;
  std::int64_t compute_ns = 0;
  std::int64_t slow_tick = -1;
  std::int64_t slow_ns = 0;
  std::int64_t stop_after = -1;
  explicit Recorder(hal::sim::ManualClock& c) : clock(c) {}
  bool tick(const TickInfo& info) override {
    ticks.push_back(info);
    clock.advance_ns(info.tick == slow_tick ? slow_ns : compute_ns);
    return stop_after < 0 || info.tick + 1 < stop_after;
  }
};

constexpr std::int64_t kPeriod = 20'000'000;

}  // namespace

static void histogram_percentiles_are_exact_to_the_bin(void**) {
  firmware::TimingHistogram h;
  for (int us = 100; us >= 1; --us) h.add(us * 1000);
  const firmware::TimingSummary s = h.summary();
  assert_int_equal(s.samples, 100);
  assert_int_equal(s.p50_ns, 51'000);  // 50 us lies in bin [50, 51) us
  assert_int_equal(s.p99_ns, 100'000);
  assert_int_equal(s.max_ns, 100'000);
  h.add(-5);
  assert_int_equal(h.summary().negative, 1);
  h.reset();
  assert_int_equal(h.summary().samples, 0);
}

static void histogram_bins_widen_with_latency(void**) {
  using H = firmware::TimingHistogram;
  assert_int_equal(H::bin_of(999'999), 999);
  assert_int_equal(H::bin_of(1'000'000), 1000);
  assert_int_equal(H::bin_upper_ns(1000), 1'010'000);
  assert_int_equal(H::bin_of(10'000'000), 1900);
  assert_int_equal(H::bin_upper_ns(1900), 10'100'000);
  assert_int_equal(H::bin_of(5'000'000'000), H::kBins - 1);
  // A 50 ms outlier among 1 us samples: p99 stays small, max tells the truth.
  H h;
  for (int i = 0; i < 999; ++i) h.add(1'000);
  h.add(50'000'000);
  assert_int_equal(h.summary().p99_ns, 2'000);
  assert_int_equal(h.summary().max_ns, 50'000'000);
}

static void deadlines_are_absolute_despite_compute_time(void**) {
  hal::sim::ManualClock clock(1'000);
  firmware::Loop loop(clock, firmware::LoopConfig{50.0});
  Recorder r(clock);
  r.compute_ns = 3'000'000;  // 3 ms per tick must not push later deadlines
  assert_int_equal(loop.run(r, nullptr, 100), 100);
  for (std::size_t k = 0; k < r.ticks.size(); ++k) {
    assert_int_equal(r.ticks[k].deadline_ns, 1'000 + static_cast<std::int64_t>(k + 1) * kPeriod);
    assert_int_equal(r.ticks[k].wake_ns, r.ticks[k].deadline_ns);
    assert_true(r.ticks[k].dt_s == 0.02);
  }
  assert_int_equal(loop.overruns(), 0);
  assert_int_equal(loop.period_error().summary().max_ns, 0);
  assert_int_equal(loop.compute().summary().max_ns, 3'000'000);
  // A second run continues the same deadline grid.
  loop.run(r, nullptr, 1);
  assert_int_equal(r.ticks.back().deadline_ns, 1'000 + 101 * kPeriod);
}

static void late_wakeups_are_measured_not_accumulated(void**) {
  hal::sim::ManualClock clock(0);
  clock.set_on_sleep([&](std::int64_t, std::int64_t) { clock.jump_ns(150'000); });  // scheduler latency
  firmware::Loop loop(clock, firmware::LoopConfig{50.0});
  Recorder r(clock);
  loop.run(r, nullptr, 50);
  const firmware::TimingSummary s = loop.period_error().summary();
  assert_int_equal(s.samples, 50);
  assert_int_equal(s.max_ns, 150'000);
  assert_int_equal(s.p50_ns, 150'000);  // clamped to the exact max within the bin
  assert_int_equal(r.ticks[49].deadline_ns, 50 * kPeriod);
}

static void an_overrun_skips_missed_deadlines_and_hands_the_time_to_dt(void**) {
  hal::sim::ManualClock clock(0);
  firmware::Loop loop(clock, firmware::LoopConfig{50.0});
  Recorder r(clock);
  r.slow_tick = 5;
  r.slow_ns = 45'000'000;  // past two further deadlines
  loop.run(r, nullptr, 10);
  assert_int_equal(loop.overruns(), 1);
  assert_int_equal(r.ticks[5].missed_streak, 0);
  assert_int_equal(r.ticks[6].missed_streak, 1);
  assert_int_equal(r.ticks[6].overruns, 1);
  assert_int_equal(r.ticks[6].deadline_ns, r.ticks[5].deadline_ns + 3 * kPeriod);
  assert_near(r.ticks[6].dt_s, 0.06, 1e-12);
  assert_int_equal(r.ticks[7].missed_streak, 0);  // one good tick clears the streak
  assert_true(r.ticks[7].dt_s == 0.02);
}

static void a_streak_of_overruns_is_counted(void**) {
  hal::sim::ManualClock clock(0);
  firmware::Loop loop(clock, firmware::LoopConfig{100.0});
  Recorder r(clock);
  r.compute_ns = 11'000'000;  // every tick longer than the 10 ms period
  loop.run(r, nullptr, 6);
  assert_int_equal(loop.overruns(), 6);
  assert_int_equal(r.ticks[5].missed_streak, 5);
  assert_int_equal(loop.missed_streak(), 6);
}

static void the_body_or_a_stop_flag_ends_the_loop(void**) {
  hal::sim::ManualClock clock(0);
  firmware::Loop loop(clock, firmware::LoopConfig{50.0});
  Recorder r(clock);
  r.stop_after = 3;
  assert_int_equal(loop.run(r), 3);
  std::atomic<bool> stop{true};
  assert_int_equal(loop.run(r, &stop), 0);
}

static void a_failed_sleep_is_reported_to_the_tick(void**) {
  hal::sim::ManualClock clock(0);
  firmware::Loop loop(clock, firmware::LoopConfig{50.0});
  Recorder r(clock);
  clock.fail_next_sleep(hal::Status::io_error);
  loop.run(r, nullptr, 2);
  assert_true(r.ticks[0].sleep_status == hal::Status::io_error);
  assert_true(r.ticks[1].sleep_status == hal::Status::ok);
}

static void rate_outside_range_is_refused_with_its_value(void**) {
  std::string why;
  assert_false(firmware::validate(firmware::LoopConfig{0.5}, &why));
  assert_non_null(std::strstr(why.c_str(), "rate_hz (0.5)"));
  assert_true(firmware::validate(firmware::LoopConfig{200.0}, &why));
}

// mlockall is not exercised here: as root under ASan it would try to pin the shadow memory.
static void realtime_request_reports_instead_of_failing(void**) {
  const firmware::RealtimeReport rep = firmware::request_realtime(10, false);
  assert_non_null(std::strstr(rep.text.c_str(), rep.fifo ? "SCHED_FIFO priority 10" : "SCHED_FIFO refused"));
  assert_false(rep.locked);
  assert_non_null(std::strstr(rep.text.c_str(), "memory not locked"));
  sched_param sp{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  // An impossible priority is refused with the kernel's reason, not a crash.
  const firmware::RealtimeReport bad = firmware::request_realtime(1000, false);
  assert_false(bad.fifo);
  assert_non_null(std::strstr(bad.text.c_str(), "SCHED_FIFO refused ("));
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(histogram_percentiles_are_exact_to_the_bin),
      cmocka_unit_test(histogram_bins_widen_with_latency),
      cmocka_unit_test(deadlines_are_absolute_despite_compute_time),
      cmocka_unit_test(late_wakeups_are_measured_not_accumulated),
      cmocka_unit_test(an_overrun_skips_missed_deadlines_and_hands_the_time_to_dt),
      cmocka_unit_test(a_streak_of_overruns_is_counted),
      cmocka_unit_test(the_body_or_a_stop_flag_ends_the_loop),
      cmocka_unit_test(a_failed_sleep_is_reported_to_the_tick),
      cmocka_unit_test(rate_outside_range_is_refused_with_its_value),
      cmocka_unit_test(realtime_request_reports_instead_of_failing),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
