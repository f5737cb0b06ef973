// Test harness around RtCore: wave fixture, PCA9685 rig, sim e-stop/power/LED lines, a Loop on the
// manual clock, and helpers to post a command and collect its reply.
//
// Includes CMocka (for its asserts) last: include this header after every other project header.
#pragma once

#include <cstdio>

#include "firmware/rt_core.h"
#include "hal/sim/sim_gpio.h"
#include "tests/firmware/core_fixture.h"
#include "tests/firmware/core_rig.h"
#include "tests/support/test_helpers.h"

namespace crawl6::test {

struct CoreHarness {
  WaveFixture f;
  CoreRig rig;
  hal::sim::SimGpioInput estop;
  hal::sim::SimGpioOutput power;
  hal::sim::SimGpioOutput led;
  firmware::CoreConfig cfg;
  firmware::RtCore core;
  firmware::Loop loop;
  std::int64_t extra_compute_ns = 0;  // simulated slow ticks

  struct Body final : firmware::LoopBody {
    CoreHarness& b;
    explicit Body(CoreHarness& harness) : b(harness) {}
    bool tick(const firmware::TickInfo& info) override {
      const bool go = b.core.tick(info);
      b.rig.clock.advance_ns(b.extra_compute_ns);
      return go;
    }
  } body{*this};

  explicit CoreHarness(firmware::CoreConfig c = {})
      : cfg(c), core(f.set, rig.cal, rig.driver, cfg, firmware::SafetyLines{&estop, &power, &led}),
        loop(rig.clock, firmware::LoopConfig{50.0}) {}

  std::int64_t run(std::int64_t ticks) { return loop.run(body, nullptr, ticks); }
  // Posts, runs one tick, returns the reply (asserting one arrived with the right seq).
  firmware::CoreReply call(const firmware::CoreCommand& c) {
    std::uint32_t seq = 0;
    char err[firmware::kErrorChars];
    firmware::CoreReply r;
    if (!core.post(c, &seq, err, sizeof err)) {
      r.ok = false;
      std::snprintf(r.message, sizeof r.message, "%s", err);
      return r;
    }
    run(1);
    assert_true(core.take_reply(&r));
    assert_int_equal(r.seq, seq);
    return r;
  }
  firmware::CoreStatus status() {
    firmware::CoreStatus s;
    core.read_status(&s);
    return s;
  }
  bool all_dark() const {
    for (unsigned ch = 0; ch < 16; ++ch) {
      if (!rig.chip.full_off(ch)) return false;
    }
    return true;
  }
  void walk_a_while(int ticks) {
    assert_true(call(firmware::CoreCommand::simple(firmware::CommandKind::stand)).ok);
    run(5);
    assert_true(call(firmware::CoreCommand::walk("wave", 2.0)).ok);
    run(ticks);
    assert_true(core.controller().state() == firmware::State::walking);
  }
};

}  // namespace crawl6::test
