// bench_daemon: tick compute time and instructions per tick, deadband tracking error naive vs
// shaped, real loop period error.
//
// Runs on the hand-made "wave" fixture (tests/firmware/core_fixture.h), not on generated gait
// tables (those come from the gait search later), against the simulated bus + PCA9685 fake.
// Usage: bench_daemon [--loop-seconds S]   (default 60; 0 skips the real-time loop part)
//        bench_daemon --ticks-only N        (N walking ticks, no output; for instruction counts)
// Instructions per tick: x86 this binary under callgrind; armhf the cross build's bench_daemon
// (path from CRAWL6_ARMHF_BUILD, the armhf build directory; `make bench` sets it) under qemu-arm
// with the qemu_insn_count plugin. Both run --ticks-only for two N and divide the difference.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <unistd.h>

#include "firmware/deadband.h"
#include "firmware/loop.h"
#include "firmware/rt_core.h"
#include "hal/linux/linux_clock.h"
#include "tests/firmware/core_fixture.h"
#include "tests/firmware/core_rig.h"

// Tool paths from tests/bench/CMakeLists.txt ("" = not found; the armhf build has none).
#ifndef CRAWL6_VALGRIND
#define CRAWL6_VALGRIND ""
#endif
#ifndef CRAWL6_QEMU_ARM
#define CRAWL6_QEMU_ARM ""
#endif
#ifndef CRAWL6_QEMU_INSN_PLUGIN
#define CRAWL6_QEMU_INSN_PLUGIN ""
#endif

using namespace crawl6;
using firmware::CoreCommand;
using firmware::CommandKind;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

void must(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "bench_daemon: %s failed\n", what);
    std::exit(1);
  }
}

struct Percentiles {
  double p50_us, p99_us, max_us, mean_us;
};
Percentiles percentiles(std::vector<double>& ns) {
  double sum = 0.0;
  for (double v : ns) sum += v;
  std::sort(ns.begin(), ns.end());
  auto at = [&](double q) { return ns[static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1))] / 1000.0; };
  return {at(0.5), at(0.99), ns.back() / 1000.0, sum / static_cast<double>(ns.size()) / 1000.0};
}

// Sends a command through the mailbox and runs one tick to apply it.
void command(firmware::RtCore& core, firmware::TickInfo& info, const CoreCommand& c) {
  std::uint32_t seq;
  char err[firmware::kErrorChars];
  must(core.post(c, &seq, err, sizeof err), err);
  core.tick(info);
  ++info.tick;
  firmware::CoreReply r;
  must(core.take_reply(&r) && r.ok, r.message);
}

// An RtCore walking the wave at 2 s on the simulated rig, driven tick by tick (no Loop).
struct WalkingCore {
  test::WaveFixture f;
  test::CoreRig rig;
  firmware::RtCore core{f.set, rig.cal, rig.driver, firmware::CoreConfig{}, firmware::SafetyLines{}};
  firmware::TimingHistogram pe, ct;
  firmware::TickInfo info;
  WalkingCore() {
    info.dt_s = 0.02;
    info.period_error = &pe;
    info.compute = &ct;
    command(core, info, CoreCommand::simple(CommandKind::stand));
    command(core, info, CoreCommand::walk("wave", 2.0));
  }
  void tick() {
    core.tick(info);
    ++info.tick;
  }
  void check_still_walking() { must(core.controller().state() == firmware::State::walking, "still walking"); }
};

// Only N walking ticks, nothing printed: for instruction counts per tick (see bench_insn_per_tick).
void ticks_only(int n) {
  WalkingCore w;
  for (int i = 0; i < n; ++i) w.tick();
  w.check_still_walking();
}

// Runs a shell command; returns its stdout, or "" with *ok = false if it did not exit 0.
std::string run(const std::string& cmd, bool* ok) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) {
    *ok = false;
    return out;
  }
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  *ok = pclose(p) == 0;
  return out;
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Instructions executed by `prog --ticks-only n` under a counting tool; -1 if it failed.
using InsnCounter = double (*)(const std::string& prog, int n);

// x86: callgrind's "Collected : <Ir>" line (stderr; the profile itself is thrown away).
double callgrind_insns(const std::string& prog, int n) {
  bool ok;
  const std::string out = run(quoted(CRAWL6_VALGRIND) + " --tool=callgrind --callgrind-out-file=/dev/null " +
                                  quoted(prog) + " --ticks-only " + std::to_string(n) + " 2>&1",
                              &ok);
  const std::size_t at = out.find("Collected :");
  return ok && at != std::string::npos ? std::atof(out.c_str() + at + 11) : -1.0;
}

// armhf: guest instructions counted by the qemu_insn_count TCG plugin, qemu-arm -L / as the
// armhf tests run (toolchain.cmake says why / and not the cross sysroot).
double qemu_insns(const std::string& prog, int n) {
  char path[] = "/tmp/crawl6-insn-XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) return -1.0;
  close(fd);
  bool ok;
  run(quoted(CRAWL6_QEMU_ARM) + " -L / -plugin " + quoted(std::string(CRAWL6_QEMU_INSN_PLUGIN) + ",out=" + path) +
          " " + quoted(prog) + " --ticks-only " + std::to_string(n) + " 2>&1",
      &ok);
  double count = -1.0;
  if (FILE* f = std::fopen(path, "r")) {
    if (std::fscanf(f, "%lf", &count) != 1) count = -1.0;
    std::fclose(f);
  }
  std::remove(path);
  return ok ? count : -1.0;
}

void bench_insn_per_tick() {
  // Both N whole wave cycles (100 ticks at 2 s) so the difference is whole cycles too.
  const int kFew = 100, kMany = 1100;
  std::printf("instructions per walking tick, (I(%d ticks) - I(%d ticks)) / %d, start-up cancelled:\n", kMany, kFew,
              kMany - kFew);
  auto line = [&](const char* what, const char* tool, InsnCounter count, const std::string& prog,
                  const char* missing) {
    if (missing != nullptr) {
      std::printf("  %-24s not measured: %s\n", what, missing);
      return;
    }
    const double few = count(prog, kFew), many = count(prog, kMany);
    if (few < 0 || many < 0) {
      std::printf("  %-24s not measured: %s on %s failed\n", what, tool, prog.c_str());
      return;
    }
    std::printf("  %-24s %9.0f instructions/tick  (%s; start-up %.0f)\n", what, (many - few) / (kMany - kFew), tool,
                few - kFew * (many - few) / (kMany - kFew));
  };
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  const std::string self_path = len > 0 ? std::string(self, static_cast<std::size_t>(len)) : std::string();
  line("x86-64 (this build)", "callgrind Ir", callgrind_insns, self_path,
       CRAWL6_VALGRIND[0] == '\0' ? "valgrind not found (apt-get install valgrind) or sanitized build"
       : self_path.empty()       ? "cannot read /proc/self/exe"
                                 : nullptr);
  const char* armhf_dir = std::getenv("CRAWL6_ARMHF_BUILD");
  const std::string armhf = armhf_dir != nullptr ? std::string(armhf_dir) + "/tests/bench/bench_daemon" : "";
  line("armhf Thumb-2 (guest)", "qemu-arm + qemu_insn_count plugin", qemu_insns, armhf,
       CRAWL6_QEMU_INSN_PLUGIN[0] == '\0' ? "qemu-arm not found or sanitized build (no plugin)"
       : armhf_dir == nullptr            ? "CRAWL6_ARMHF_BUILD (armhf build dir) not set; make bench sets it"
       : access(armhf.c_str(), X_OK) != 0 ? "armhf bench_daemon not built (make cross)"
                                          : nullptr);
}

void bench_tick_compute() {
  WalkingCore w;
  test::CoreRig& rig = w.rig;
  const int kTicks = 20000;
  std::vector<double> tick_ns, burst_ns;
  tick_ns.reserve(kTicks);
  burst_ns.reserve(kTicks);
  for (int i = 0; i < kTicks; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    w.tick();
    const auto t1 = std::chrono::steady_clock::now();
    tick_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  w.check_still_walking();
  // Baseline: the bare bus burst of the same 8 channels, the one thing a tick must do anyway.
  hal::pca9685::ChannelCommand cmds[8];
  for (auto& c : cmds) c = {false, 307};
  for (int i = 0; i < kTicks; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    rig.driver.write_channels(2, cmds, 8);
    const auto t1 = std::chrono::steady_clock::now();
    burst_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  const Percentiles t = percentiles(tick_ns);
  const Percentiles b = percentiles(burst_ns);
  std::printf("tick compute (host, walking, sim bus + PCA9685 fake), %d ticks:\n", kTicks);
  std::printf("  full tick       median %7.2f us  p99 %7.2f us  max %8.2f us  mean %.2f us\n", t.p50_us, t.p99_us,
              t.max_us, t.mean_us);
  std::printf("  baseline burst  median %7.2f us  p99 %7.2f us  (driver.write_channels alone)\n", b.p50_us, b.p99_us);
  std::printf("  ratio tick/burst median %.2fx; tick median = %.4f%% of the 20 ms period\n", t.p50_us / b.p50_us,
              100.0 * t.p50_us / 20000.0);
}

struct Tracking {
  double mean_deg = 0, mean_abs_deg = 0, max_abs_deg = 0;
  double lead_deg = 0;     // mean error along the direction of motion: < 0 lags, > 0 leads
  unsigned accepted = 0;   // setpoint changes the servos took
  unsigned rest_moves = 0; // setpoint changes during 10 s of standing still
};

// Walks the wave for `cycles` cycles at period_s with a deadband servo model on every channel,
// comparing the servo's setpoint angle with the continuous commanded trajectory.
Tracking track(bool shaping, firmware::DeadbandSteps steps, double pwm_hz, double period_s, int cycles) {
  test::WaveFixture f;
  test::CoreRig rig(pwm_hz);
  // The rig's tight pulse limits on servos 3 and 6 would clip the wave; here only the deadband
  // may cause error, so every servo gets the wide window.
  for (auto& c : rig.cal) {
    c.min_pulse_us = 900;
    c.max_pulse_us = 2100;
  }
  firmware::CoreConfig cfg;
  cfg.deadband.shaping = shaping;
  cfg.deadband.steps = steps;
  firmware::RtCore core(f.set, rig.cal, rig.driver, cfg, firmware::SafetyLines{});
  const double upc = rig.driver.period_us() / hal::pca9685::kCountsPerPeriod;
  std::vector<firmware::DeadbandServoModel> servo;
  for (int i = 0; i < 6; ++i) servo.emplace_back(cfg.deadband.deadband_rad * rig.cal[i].us_per_rad / upc);
  firmware::TickInfo info;
  info.dt_s = 0.02;
  command(core, info, CoreCommand::simple(CommandKind::stand));
  for (int i = 0; i < 20; ++i, ++info.tick) core.tick(info);
  command(core, info, CoreCommand::walk("wave", period_s, cycles));

  Tracking tr;
  double sum = 0, sum_abs = 0, sum_lead = 0;
  long n = 0, n_moving = 0;
  double prev_cmd[6];
  std::memcpy(prev_cmd, core.controller().angle_rad(), sizeof prev_cmd);
  auto feed = [&](bool measure) {
    core.tick(info);
    ++info.tick;
    const double* cmd = core.controller().angle_rad();
    for (int i = 0; i < 6; ++i) {
      const bool moved = servo[i].command(rig.chip.off_count(rig.cal[i].channel));
      if (moved && measure) ++tr.accepted;
      if (moved && !measure) ++tr.rest_moves;
      const double servo_rad = firmware::pulse_us_to_angle_rad(rig.cal[i], servo[i].setpoint_counts() * upc);
      // The servo holds its setpoint for the whole tick while the trajectory moves on.
      for (int s = 0; s < 10 && measure; ++s) {
        const double u = (s + 0.5) / 10.0;
        const double want = cmd[i] + u * (cmd[i] - prev_cmd[i]);
        const double e = (servo_rad - want) * kDegPerRad;
        sum += e;
        sum_abs += std::fabs(e);
        if (cmd[i] != prev_cmd[i]) {
          sum_lead += (cmd[i] > prev_cmd[i]) ? e : -e;
          ++n_moving;
        }
        tr.max_abs_deg = std::fmax(tr.max_abs_deg, std::fabs(e));
        ++n;
      }
      prev_cmd[i] = cmd[i];
    }
  };
  while (core.controller().state() != firmware::State::standing) feed(true);
  for (int i = 0; i < 500; ++i) feed(false);  // 10 s standing: any move is hunting
  tr.mean_deg = sum / static_cast<double>(n);
  tr.mean_abs_deg = sum_abs / static_cast<double>(n);
  tr.lead_deg = sum_lead / static_cast<double>(n_moving);
  return tr;
}

void bench_deadband() {
  std::printf("deadband 0.5 deg servo model, wave fixture, 2 cycles at 20 s (thesis pace), error = servo\n"
              "setpoint - commanded trajectory, sampled 10x per tick over all six servos; shaped = the\n"
              "servos' staircases on their own (independent) or stepping in the same ticks (synchronous):\n");
  using firmware::DeadbandSteps;
  for (double pwm : {50.0, 300.0}) {
    const Tracking nv = track(false, DeadbandSteps::independent, pwm, 20.0, 2);
    const Tracking in = track(true, DeadbandSteps::independent, pwm, 20.0, 2);
    const Tracking sy = track(true, DeadbandSteps::synchronous, pwm, 20.0, 2);
    for (const auto& [name, t] : {std::pair<const char*, const Tracking&>{"naive      ", nv},
                                  {"independent", in},
                                  {"synchronous", sy}}) {
      std::printf("  PWM %3.0f Hz  %s: mean %+.4f  along motion %+.4f  mean|e| %.4f  max %.4f deg  steps %4u  rest moves %u\n",
                  pwm, name, t.mean_deg, t.lead_deg, t.mean_abs_deg, t.max_abs_deg, t.accepted, t.rest_moves);
    }
    for (const auto& [name, t] : {std::pair<const char*, const Tracking&>{"independent", in}, {"synchronous", sy}}) {
      std::printf("  PWM %3.0f Hz  %s/naive: mean|e| %.2fx, max %.2fx\n", pwm, name, t.mean_abs_deg / nv.mean_abs_deg,
                  t.max_abs_deg / nv.max_abs_deg);
    }
  }
}

void bench_loop(double seconds) {
  if (seconds <= 0) return;
  test::WaveFixture f;
  test::CoreRig rig;
  firmware::CoreConfig cfg;
  cfg.safety.missed_deadline_limit = 1000;  // measure, do not shut down, on a loaded host
  cfg.safety.overrun_window_limit = 1000;
  firmware::RtCore core(f.set, rig.cal, rig.driver, cfg, firmware::SafetyLines{});
  const firmware::RealtimeReport rt = firmware::request_realtime(50, true);
  hal::LinuxClock clock;
  firmware::Loop loop(clock, firmware::LoopConfig{50.0});
  std::uint32_t seq;
  char err[firmware::kErrorChars];
  must(core.post(CoreCommand::simple(CommandKind::stand), &seq, err, sizeof err), err);
  loop.run(core, nullptr, 10);
  must(core.post(CoreCommand::walk("wave", 2.0), &seq, err, sizeof err), err);
  const auto ticks = static_cast<std::int64_t>(seconds * 50.0);
  loop.run(core, nullptr, ticks);
  const firmware::TimingSummary s = loop.period_error().summary();
  const firmware::TimingSummary c = loop.compute().summary();
  std::printf("real loop, LinuxClock clock_nanosleep TIMER_ABSTIME, 50 Hz, %.0f s (%s):\n", seconds, rt.text.c_str());
  std::printf("  period error p50 %.1f us  p99 %.1f us  max %.1f us  overruns %lld  (%llu ticks)\n", s.p50_ns / 1e3,
              s.p99_ns / 1e3, s.max_ns / 1e3, static_cast<long long>(loop.overruns()),
              static_cast<unsigned long long>(s.samples));
  std::printf("  tick compute p50 %.1f us  p99 %.1f us  max %.1f us (histogram bin edges)\n", c.p50_ns / 1e3,
              c.p99_ns / 1e3, c.max_ns / 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  double loop_s = 60.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--loop-seconds") == 0 && i + 1 < argc) {
      loop_s = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--deadband-only") == 0) {
      bench_deadband();
      return 0;
    } else if (std::strcmp(argv[i], "--ticks-only") == 0 && i + 1 < argc) {
      ticks_only(std::atoi(argv[++i]));
      return 0;
    } else {
      std::fprintf(stderr, "usage: bench_daemon [--loop-seconds S] | --ticks-only N | --deadband-only\n");
      return 2;
    }
  }
  bench_tick_compute();
  bench_insn_per_tick();
  bench_deadband();
  bench_loop(loop_s);
  return 0;
}
