// Fault campaign over the sim HAL: NACK/io-error bursts around the retry budget, the bus gone and
// back, e-stop taps and loop stalls, each while standing, walking or jogging, each followed by
// reset/off and a return to that motion. Every write that reaches the PCA9685 fake and every tick
// is checked against the calibration windows and against what status reports. Every case runs
// in every build (host, ASan, armhf under qemu-arm): the whole campaign is simulated time only.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <vector>

#include "tests/firmware/core_harness.h"
#include "tests/support/cmocka_cpp.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using firmware::CoreCommand;
using firmware::CommandKind;
using firmware::State;
using firmware::CoreStatus;
using test::CoreHarness;

namespace {

struct Counts {
  long faults_injected = 0;
  long faults_recovered = 0;
  long ticks = 0;
  long writes_checked = 0;   // writes that reached the chip, each followed by a check of all 16 channels
  long pulses_checked = 0;   // (tick, servo channel carrying a pulse) pairs checked against the window
  long steps_checked = 0;    // (tick, servo) pairs whose pulse step was checked against the slew bound
  // Ticks with a failed transfer where status counts != chip, not violations: the trip tick,
  // where the shutdown's all-off darkened the chip and status still says live (read back next tick).
  long count_lag_ticks = 0;
  long violations = 0;
  double worst_step_ratio = 0;  // largest step / its bound seen
};
Counts g_counts;

void violation(const char* fmt, ...) {
  ++g_counts.violations;
  if (g_counts.violations > 20) return;  // the count says how many; the first few say what
  char msg[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  print_error("violation: %s\n", msg);
}

// Sits between the sim bus and the PCA9685 fake: every write that reaches the chip is applied,
// then all 16 channels are checked. A servo channel is full off or carries a pulse of whole
// counts inside that servo's OutputStage window (its calibration window, what the core promises
// never to leave); a channel no servo uses is full off.
class CheckedChip final : public hal::sim::I2cDevice {
 public:
  explicit CheckedChip(CoreHarness& b) : b_(b) {}
  void on_write(std::uint8_t reg, const std::uint8_t* data, std::size_t len) override {
    b_.rig.chip.on_write(reg, data, len);
    ++writes_;
    ++g_counts.writes_checked;
    check_channels("after a write", nullptr);
  }
  void on_read(std::uint8_t reg, std::uint8_t* data, std::size_t len) override { b_.rig.chip.on_read(reg, data, len); }
  unsigned writes() const { return writes_; }

  // Pulse width of channel ch in whole counts (0 = full off), as the chip's outputs drive it.
  long pulse_counts(unsigned ch) const {
    const hal::sim::Pca9685Fake& chip = b_.rig.chip;
    if (chip.full_off(ch)) return 0;
    return std::lround(chip.pulse_us(ch) * hal::pca9685::kCountsPerPeriod / chip.period_us());
  }
  // Checks every channel; *pulses (may be null) gets the servo channels carrying a pulse.
  void check_channels(const char* when, int* pulses) const {
    const firmware::OutputStage& out = b_.core.output();
    bool servo_channel[hal::pca9685::kChannels] = {};
    for (std::size_t i = 0; i < firmware::kServos; ++i) {
      const unsigned ch = out.calibration(i).channel;
      servo_channel[ch] = true;
      if (b_.rig.chip.full_off(ch)) continue;
      if (b_.rig.chip.sleeping()) violation("%s: chip asleep with channel %u not full off", when, ch);
      const long n = pulse_counts(ch);
      if (pulses) ++*pulses;
      if (n < out.min_counts(i) || n > out.max_counts(i)) {
        violation("%s: servo %zu (channel %u) pulse %ld counts outside its window [%u, %u]", when, i + 1, ch, n,
                  out.min_counts(i), out.max_counts(i));
      }
    }
    for (unsigned ch = 0; ch < hal::pca9685::kChannels; ++ch) {
      if (!servo_channel[ch] && !b_.rig.chip.full_off(ch)) violation("%s: unused channel %u not full off", when, ch);
    }
  }

 private:
  CoreHarness& b_;
  unsigned writes_ = 0;
};

enum class Mode { standing, walking, jogging };
const char* to_string(Mode m) {
  switch (m) {
    case Mode::standing: return "standing";
    case Mode::walking: return "walking";
    case Mode::jogging: return "jogging";
  }
  return "?";
}
State state_of(Mode m) {
  switch (m) {
    case Mode::standing: return State::standing;
    case Mode::walking: return State::walking;
    case Mode::jogging: return State::jog;
  }
  return State::off;
}

// One scenario: a fresh core on a checked chip, ticked one at a time with every check after
// each tick.
struct Scenario {
  CoreHarness b;
  CheckedChip chip{b};
  char name[96];
  long prev_pulse[firmware::kServos] = {};  // chip pulse per servo after the previous tick (0 = off)
  int undelivered = 0;                      // ticks in a row whose burst did not reach the chip
  double step_bound[firmware::kServos] = {};

  explicit Scenario(const char* fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(name, sizeof name, fmt, ap);
    va_end(ap);
    b.rig.bus.attach(hal::pca9685::kDefaultAddress, &chip);
    // Largest pulse change one tick may make. The command moves at most the slew limit over
    // one nominal period (sl counts); the deadband shaper sends a count within half of
    // max(dead zone, sl) plus rounding of the target, or one dead-zone step from its setpoint.
    // So two ticks' counts differ by at most sl + max(dead zone, sl) + 1. A stall that let the
    // command scale with the gap (50 nominal ticks in 1 s) breaks this at once.
    const firmware::OutputStage& out = b.core.output();
    const double us_per_count = out.period_us() / hal::pca9685::kCountsPerPeriod;
    const double dead_rad = b.cfg.deadband.deadband_rad + b.cfg.deadband.margin_rad;
    const double period_s = 1.0 / 50.0;  // CoreHarness's loop rate
    for (std::size_t i = 0; i < firmware::kServos; ++i) {
      const double counts_per_rad = out.calibration(i).us_per_rad / us_per_count;
      const double slew_counts = b.cfg.controller.max_slew_rad_per_s * period_s * counts_per_rad;
      step_bound[i] = slew_counts + std::max(dead_rad * counts_per_rad, slew_counts) + 1;
    }
  }

  CoreStatus status() { return b.status(); }

  // Status against the chip: outputs_live false => every channel full off (equivalently: a
  // pulse on the chip => outputs_live); each driven servo's counts == the chip's OFF count.
  // strict: count mismatches are violations; else (a transfer failed this tick, the chip may
  // lag what was commanded) they are only counted.
  void compare_status(const CoreStatus& s, bool strict, const char* when) {
    if (!s.outputs_live) {
      for (unsigned ch = 0; ch < hal::pca9685::kChannels; ++ch) {
        if (!b.rig.chip.full_off(ch)) violation("%s, %s: status says outputs off, channel %u not full off", name, when, ch);
      }
      return;
    }
    bool lag = false;
    for (std::size_t i = 0; i < firmware::kServos; ++i) {
      if (s.relaxed[i]) continue;
      const unsigned ch = b.core.output().calibration(i).channel;
      const long on_chip = chip.pulse_counts(ch);
      if (on_chip == s.counts[i]) continue;
      if (strict) {
        violation("%s, %s (state %s): status counts[%zu] = %u, chip channel %u drives %ld", name, when,
                  firmware::to_string(s.state), i, s.counts[i], ch, on_chip);
      } else {
        lag = true;
      }
    }
    if (lag) ++g_counts.count_lag_ticks;
  }

  // One tick, then every per-tick check.
  void tick() {
    const std::size_t failed_before = b.rig.bus.failed_transfers();
    const unsigned writes_before = chip.writes();
    const bool enabled_before = b.core.controller().outputs_enabled();
    b.run(1);
    ++g_counts.ticks;
    const bool clean = b.rig.bus.failed_transfers() == failed_before;
    int pulses = 0;
    chip.check_channels(name, &pulses);
    g_counts.pulses_checked += pulses;
    compare_status(status(), clean, "after a tick");
    // Per-tick step: a servo that carried a pulse before and after may move at most one
    // tick's bound per tick the chip was not written (a stall counts as one tick).
    const bool delivered = chip.writes() != writes_before;
    for (std::size_t i = 0; i < firmware::kServos; ++i) {
      const long now = chip.pulse_counts(b.core.output().calibration(i).channel);
      if (now != 0 && prev_pulse[i] != 0) {
        const double allowed = step_bound[i] * (1 + undelivered);
        const double step = std::fabs(static_cast<double>(now - prev_pulse[i]));
        ++g_counts.steps_checked;
        g_counts.worst_step_ratio = std::max(g_counts.worst_step_ratio, step / allowed);
        if (step > allowed) {
          violation("%s: servo %zu stepped %.0f counts in one tick (bound %.0f, %d undelivered ticks before)", name,
                    i + 1, step, allowed, undelivered);
        }
      }
      prev_pulse[i] = now;
    }
    undelivered = delivered || !enabled_before ? 0 : undelivered + 1;
  }
  void ticks(int n) {
    for (int k = 0; k < n; ++k) tick();
  }
  // Posts c, ticks once, returns the reply.
  firmware::CoreReply call(const CoreCommand& c) {
    std::uint32_t seq = 0;
    char err[firmware::kErrorChars];
    firmware::CoreReply r;
    if (!b.core.post(c, &seq, err, sizeof err)) {
      std::snprintf(r.message, sizeof r.message, "%s", err);
      return r;
    }
    tick();
    if (!b.core.take_reply(&r) || r.seq != seq) violation("%s: no reply to %s", name, firmware::to_string(c.kind));
    return r;
  }
  void expect_ok(const CoreCommand& c) {
    const firmware::CoreReply r = call(c);
    if (!r.ok) violation("%s: %s refused: %s", name, firmware::to_string(c.kind), r.message);
  }

  // From off: into the mode, moving (walking: mid-cycle; jogging: servo 3 on its way).
  void enter(Mode m) {
    expect_ok(CoreCommand::simple(CommandKind::stand));
    ticks(m == Mode::standing ? 40 : 5);
    if (m == Mode::walking) {
      expect_ok(CoreCommand::walk("wave", 2.0));
      ticks(60);
    } else if (m == Mode::jogging) {
      const double stand_rad = b.core.controller().angle_rad()[2];
      expect_ok(CoreCommand::jog(3, stand_rad > 0 ? stand_rad - 0.4 : stand_rad + 0.4));  // ~0.8 s at jog speed
      ticks(5);
    }
    if (b.core.controller().state() != state_of(m)) {
      violation("%s: could not get %s (state %s)", name, to_string(m), firmware::to_string(b.core.controller().state()));
    }
  }

  // After the fault: wait (bounded) until the chip is confirmed dark, reset if latched, else
  // off, then back into the mode; a fault counts as recovered when the mode is reached again
  // and status matches the chip there.
  void recover(Mode m) {
    for (int k = 0; k < 100 && status().outputs_live && !b.core.controller().outputs_enabled(); ++k) tick();
    const bool latched = b.core.controller().state() == State::fault;
    expect_ok(CoreCommand::simple(latched ? CommandKind::reset : CommandKind::off));
    ticks(2);
    CoreStatus s = status();
    if (s.outputs_live || s.state != State::off) {
      violation("%s: after %s: state %s, outputs_live %d", name, latched ? "reset" : "off", firmware::to_string(s.state),
                s.outputs_live);
    }
    compare_status(s, true, "after reset/off");
    const long before = g_counts.violations;
    enter(m);
    ticks(20);
    s = status();
    compare_status(s, true, "after recovery");
    if (s.state == state_of(m) && s.outputs_live && s.fault_reason[0] == '\0' && g_counts.violations == before) {
      ++g_counts.faults_recovered;
    }
  }

  void expect_state(State want, const char* when) {
    const State st = b.core.controller().state();
    if (st != want) {
      violation("%s, %s: state %s, expected %s (reason \"%s\")", name, when, firmware::to_string(st),
                firmware::to_string(want), b.core.safety().reason());
    }
  }
  void expect_reason(const char* part) {
    if (std::strstr(b.core.safety().reason(), part) == nullptr) {
      violation("%s: reason \"%s\" does not contain \"%s\"", name, b.core.safety().reason(), part);
    }
  }
};

const Mode kModes[] = {Mode::standing, Mode::walking, Mode::jogging};
const int kBudget = firmware::SafetyConfig{}.i2c_retry_budget;  // crawl6d.toml's default

// NACK (and i/o error) bursts of 1..budget+5 consecutive failed transfers: up to the budget
// the core rides through; one more shuts down. The shutdown's all-off (3 attempts) darkens the
// chip at once up to budget+3; longer bursts eat it too, and the per-tick all-off darkens the
// chip once the burst is over.
void nack_bursts_around_the_retry_budget(void**) {
  const long violations_before = g_counts.violations;
  std::vector<int> lengths;
  for (int n = 1; n <= kBudget + 5; ++n) lengths.push_back(n);
  for (hal::Status st : {hal::Status::nack, hal::Status::io_error}) {
    for (Mode m : kModes) {
      for (int n : lengths) {
        Scenario sc("%s burst of %d while %s", hal::to_string(st), n, to_string(m));
        sc.enter(m);
        sc.b.rig.bus.fail_next(static_cast<std::size_t>(n), st);
        ++g_counts.faults_injected;
        sc.ticks(n + 3);
        if (n <= kBudget) {
          sc.expect_state(state_of(m), "after the burst");
        } else {
          sc.expect_state(State::fault, "after the burst");
          sc.expect_reason("burst failed");
        }
        sc.compare_status(sc.status(), true, "after the fault");
        sc.recover(m);
      }
    }
  }
  assert_int_equal(g_counts.violations - violations_before, 0);
}

// Every transfer fails for 0.1..3 s, then the bus is back. The shutdown's all-off is lost with
// it: the chip keeps its last pulses and status must say so (outputs_live) until the core's
// per-tick all-off is read back. Every other case sends off during the outage: it is taken, but
// its all-off fails too, so the still-dead bus trips the fault again.
void the_bus_gone_and_back(void**) {
  const long violations_before = g_counts.violations;
  const std::vector<double> outage_s = {0.1, 0.25, 0.5, 1.0, 2.0, 3.0};
  int k = 0;
  for (Mode m : kModes) {
    for (double d : outage_s) {
      const hal::Status st = (k % 2) ? hal::Status::io_error : hal::Status::nack;
      const bool off_during = (k++ % 2) == 1;
      Scenario sc("bus gone (%s) %.2f s while %s%s", hal::to_string(st), d, to_string(m), off_during ? ", off sent" : "");
      sc.enter(m);
      sc.b.rig.bus.fail_always(st);
      ++g_counts.faults_injected;
      const int outage_ticks = static_cast<int>(std::lround(d * 50));
      for (int t = 0; t < outage_ticks; ++t) {
        if (off_during && t == outage_ticks / 2) {
          sc.call(CoreCommand::simple(CommandKind::off));
        } else {
          sc.tick();
        }
      }
      if (outage_ticks > kBudget) {
        sc.expect_state(State::fault, "during the outage");
        if (!sc.status().outputs_live) violation("%s: status says outputs off while the bus is dead", sc.name);
      }
      sc.compare_status(sc.status(), true, "after the fault (bus still gone)");
      sc.b.rig.bus.clear_faults();
      sc.ticks(2);  // the per-tick all-off reaches the chip and is read back
      if (sc.status().outputs_live) violation("%s: chip not confirmed off 2 ticks after the bus came back", sc.name);
      sc.compare_status(sc.status(), true, "after the bus came back");
      sc.recover(m);
    }
  }
  assert_int_equal(g_counts.violations - violations_before, 0);
}

// The e-stop pressed for 1 tick to 5 s: shutdown at the first tick it is seen, reset refused
// while it is held, accepted once released.
void estop_taps(void**) {
  const long violations_before = g_counts.violations;
  const std::vector<int> press_ticks = {1, 2, 5, 25, 100, 250};
  for (Mode m : kModes) {
    for (int n : press_ticks) {
      Scenario sc("e-stop %d ticks while %s", n, to_string(m));
      sc.enter(m);
      sc.b.estop.set(true);
      ++g_counts.faults_injected;
      sc.tick();
      sc.expect_state(State::fault, "one tick after the press");
      sc.expect_reason("e-stop input active");
      if (sc.status().outputs_live) violation("%s: outputs not confirmed off one tick after the press", sc.name);
      sc.compare_status(sc.status(), true, "after the press");
      if (n > 1) {
        const firmware::CoreReply r = sc.call(CoreCommand::simple(CommandKind::reset));
        if (r.ok || std::strstr(r.message, "e-stop is still active") == nullptr) {
          violation("%s: reset while held: ok %d, \"%s\"", sc.name, r.ok, r.message);
        }
        sc.ticks(std::max(0, n - 2));
      }
      sc.b.estop.set(false);
      sc.tick();
      sc.recover(m);
    }
  }
  assert_int_equal(g_counts.violations - violations_before, 0);
}

// One tick takes 0.1..3 s (SIGSTOP, a slow transfer): a single overrun is tolerated, and the
// pulses after it move no more than one nominal tick allows (checked every tick).
void stalls_while_moving(void**) {
  const long violations_before = g_counts.violations;
  const std::vector<double> stall_s = {0.1, 0.5, 1.0, 2.0, 3.0};
  for (Mode m : {Mode::walking, Mode::jogging}) {
    for (double d : stall_s) {
      Scenario sc("stall of %.1f s while %s", d, to_string(m));
      sc.enter(m);
      sc.b.extra_compute_ns = static_cast<std::int64_t>(d * 1e9);
      ++g_counts.faults_injected;
      sc.tick();
      sc.b.extra_compute_ns = 0;
      sc.ticks(10);
      sc.expect_state(state_of(m), "after the stall");
      if (sc.status().overruns != 1) violation("%s: %lld overruns, expected 1", sc.name, (long long)sc.status().overruns);
      sc.compare_status(sc.status(), true, "after the stall");
      sc.recover(m);
    }
  }
  assert_int_equal(g_counts.violations - violations_before, 0);
}

void the_campaign_found_no_violation(void**) {
  const Counts& c = g_counts;
  print_message("fault campaign: %ld faults injected, %ld recovered; %ld ticks, %ld chip writes checked, %ld pulses "
                "checked, %ld pulse steps checked (worst %.0f%% of its bound); %ld trip ticks where the chip was dark "
                "before status confirmed it; %ld violations\n",
                c.faults_injected, c.faults_recovered, c.ticks, c.writes_checked, c.pulses_checked, c.steps_checked,
                100 * c.worst_step_ratio, c.count_lag_ticks, c.violations);
  assert_true(c.faults_injected > 0);
  assert_int_equal(c.violations, 0);
  assert_int_equal(c.faults_recovered, c.faults_injected);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(nack_bursts_around_the_retry_budget),
      cmocka_unit_test(the_bus_gone_and_back),
      cmocka_unit_test(estop_taps),
      cmocka_unit_test(stalls_while_moving),
      cmocka_unit_test(the_campaign_found_no_violation),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
