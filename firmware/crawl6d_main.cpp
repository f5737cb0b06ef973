// crawl6d: the one composition root. Loads config and calibration, picks the HAL backends
// (linux or sim), wires the real-time core to the control socket and systemd, runs the loop.
//
// Threads: the loop thread (SCHED_FIFO, only RtCore::tick), the socket thread (SCHED_OTHER,
// parses requests and posts them to the core's lock-free mailbox) and the main thread
// (signals via signalfd, status snapshots, watchdog pings). Only the main thread reads the
// core's status buffer; the socket thread sees a copy taken at most one poll period ago.
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "firmware/calibration_limits.h"
#include "firmware/calibration_store.h"
#include "firmware/command_handler.h"
#include "firmware/config.h"
#include "firmware/control_protocol.h"
#include "firmware/control_socket.h"
#include "firmware/core_config.h"
#include "firmware/loop.h"
#include "firmware/output_stage.h"
#include "firmware/rt_core.h"
#include "firmware/sd_notify.h"
#include "firmware/servo_map.h"
#include "hal/linux/bus_lock.h"
#include "hal/linux/linux_clock.h"
#include "hal/linux/linux_gpio.h"
#include "hal/linux/linux_i2c_bus.h"
#include "hal/pca9685.h"
#include "hal/sim/pca9685_fake.h"
#include "hal/sim/sim_gpio.h"
#include "hal/sim/sim_i2c_bus.h"
#include "tables/builtin_tables.h"

namespace fw = crawl6::firmware;
namespace ctl = crawl6::firmware::control;
namespace hal = crawl6::hal;

namespace {

constexpr int kExitConfig = 78;  // EX_CONFIG: the unit's RestartPreventExitStatus
constexpr int kMainPollMs = 20;

void log_line(const std::string& s) { std::fprintf(stderr, "crawl6d: %s\n", s.c_str()); }

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Start-up failure that is the operator's input (config, calibration, tables): exit 78.
struct StartupConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Backends, picked once here. Every object owning a device stays alive until main returns.
struct Backends {
  std::unique_ptr<hal::BusLock> bus_lock;
  std::unique_ptr<hal::Clock> clock;
  std::unique_ptr<hal::I2cBus> bus;
  std::unique_ptr<hal::sim::Pca9685Fake> fake;  // sim only: the chip behind the bus
  hal::sim::SimI2cBus* sim_bus = nullptr;        // sim only: for fault knobs
  std::unique_ptr<hal::GpioInput> estop;
  std::unique_ptr<hal::GpioOutput> power;
  std::unique_ptr<hal::GpioOutput> led;
};

hal::GpioLineRef line_ref(const fw::GpioLineConfig& g) {
  const bool numeric = !g.line.empty() && g.line.find_first_not_of("0123456789") == std::string::npos;
  hal::GpioLineRef r;
  r.chip_by = hal::GpioLineRef::ChipBy::name_or_path;
  r.chip = g.chip;
  if (numeric) {
    r.offset = static_cast<unsigned>(std::stoul(g.line));
  } else {
    r.line_name = g.line;
  }
  return r;
}

Backends make_backends(const std::string& kind, const fw::DaemonConfig& cfg) {
  Backends b;
  // Both backends run on the real monotonic clock: --hal sim swaps the bus and the GPIO
  // lines, not time, so a client sees the same 50 Hz daemon.
  b.clock = std::make_unique<hal::LinuxClock>();
  auto polarity = [](const fw::GpioLineConfig& g) {
    return g.active_low ? hal::GpioPolarity::active_low : hal::GpioPolarity::active_high;
  };
  if (kind == "linux") {
    b.bus_lock = std::make_unique<hal::BusLock>(hal::BusLock::acquire(cfg.i2c.device));
    // A device that cannot be opened is reported by LinuxI2cBus::open below, with its fix.
    if (b.bus_lock->result() == hal::BusLock::Result::busy) {
      throw std::runtime_error(cfg.i2c.device + " is locked by another process (crawl6ctl --direct or another crawl6d); "
                               "stop it first");
    }
    if (b.bus_lock->result() == hal::BusLock::Result::lock_failed) {
      throw std::runtime_error("cannot lock " + cfg.i2c.device + ": " + std::strerror(b.bus_lock->error_number()));
    }
    b.bus = std::make_unique<hal::LinuxI2cBus>(hal::LinuxI2cBus::open(cfg.i2c.device));
    if (cfg.estop.enabled) {
      const std::string& bias = cfg.estop.bias;
      const hal::GpioBias mode = bias == "pull-up"     ? hal::GpioBias::pull_up
                                 : bias == "pull-down" ? hal::GpioBias::pull_down
                                 : bias == "disabled"  ? hal::GpioBias::disabled
                                                       : hal::GpioBias::as_is;
      b.estop = std::make_unique<hal::LinuxGpioInput>(line_ref(cfg.estop), polarity(cfg.estop), mode);
    }
    // Outputs start inactive: servo power off and LED dark until the core says otherwise.
    if (cfg.power_enable.enabled) {
      b.power = std::make_unique<hal::LinuxGpioOutput>(line_ref(cfg.power_enable), polarity(cfg.power_enable), false);
    }
    if (cfg.status_led.enabled) {
      b.led = std::make_unique<hal::LinuxGpioOutput>(line_ref(cfg.status_led), polarity(cfg.status_led), false);
    }
  } else {
    auto bus = std::make_unique<hal::sim::SimI2cBus>();
    b.fake = std::make_unique<hal::sim::Pca9685Fake>(cfg.pwm.oscillator_hz, b.clock.get());
    bus->attach(cfg.i2c.address, b.fake.get());
    b.sim_bus = bus.get();
    b.bus = std::move(bus);
    if (cfg.estop.enabled) b.estop = std::make_unique<hal::sim::SimGpioInput>(false);
    if (cfg.power_enable.enabled) b.power = std::make_unique<hal::sim::SimGpioOutput>(false);
    if (cfg.status_led.enabled) b.led = std::make_unique<hal::sim::SimGpioOutput>(false);
  }
  return b;
}

// ---------------------------------------------------------------------------------------
struct Inputs {
  fw::DaemonConfig config;
  fw::CalibrationSet calibration;
  fw::CoreConfig core;
  std::string calibration_note;
};

// Everything --check-config checks; throws StartupConfigError with the file/key message.
Inputs load_inputs(const std::string& config_path, const std::string& calibration_path,
                   const crawl6::tables::TableSet& tables) {
  Inputs in;
  try {
    in.config = fw::load_daemon_config(config_path);
    if (::access(calibration_path.c_str(), F_OK) != 0 && errno == ENOENT) {
      in.calibration = fw::default_calibration();
      in.calibration_note = calibration_path + " does not exist yet: using the uncalibrated defaults (calib save writes it)";
    } else {
      in.calibration = fw::load_calibration(calibration_path);
      in.calibration_note = "calibration " + calibration_path;
    }
  } catch (const fw::ConfigError& e) {
    throw StartupConfigError(e.what());
  }
  std::string why;
  if (!crawl6::tables::validate(tables, &why)) throw StartupConfigError("compiled gait tables: " + why);
  if (in.config.robot.description_hash != tables.robot_hash) {
    throw StartupConfigError(config_path + ": robot.description_hash: \"" + in.config.robot.description_hash +
                             "\" does not match the compiled gait tables (built for robot " + tables.robot_hash +
                             "); rebuild crawl6d with tables for this robot or fix the hash");
  }
  if (!fw::validate_calibrations(in.calibration.servos.data(), &why)) {
    throw StartupConfigError(calibration_path + ": " + why);
  }
  const fw::DaemonConfig& c = in.config;
  in.core = fw::core_config(c);
  if (!fw::validate(in.core.deadband, &why) || !fw::validate(in.core.safety, &why)) {
    throw StartupConfigError(config_path + ": " + why);
  }
  hal::pca9685::Config pc{c.i2c.address, c.pwm.oscillator_hz, c.pwm.freq_hz};
  if (!hal::pca9685::Driver::validate(pc, &why)) throw StartupConfigError(config_path + ": pwm: " + why);
  // The period the driver will run at: count windows and reachable angles depend on it.
  const double period_us = fw::driver_period_us(c.pwm.oscillator_hz, c.pwm.freq_hz, &why);
  if (!fw::check_calibration_limits(tables, in.calibration.servos.data(), period_us, &why)) {
    throw StartupConfigError(calibration_path + ": " + why);
  }
  return in;
}

// Every signal whose default action would end the daemon without a park: SIGTERM's path for
// all of them (park at the next transition point, outputs off, socket removed), so no signal
// leaves the chip driving. SIGHUP is taken too, but only logged: crawl6d rereads nothing on it
// (`calib load` over the socket reloads the calibration; a config change needs a restart).
// Crash signals (SEGV, BUS, ILL, FPE, ABRT) are not caught here: the unit's ExecStopPost turns
// the outputs off after any death.
constexpr int kParkSignals[] = {SIGTERM, SIGINT,    SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM,  SIGVTALRM,
                                SIGPROF, SIGXCPU,   SIGXFSZ, SIGPWR,  SIGIO,   SIGSTKFLT};

// Blocks them (before any thread exists, so all threads inherit the mask) and returns the
// signalfd that delivers them to the main loop. SIGPIPE (a client gone mid-reply) and the
// terminal stop signals are ignored: the socket code handles EPIPE, a daemon has no terminal.
int take_signals() {
  sigset_t sigs;
  sigemptyset(&sigs);
  for (int s : kParkSignals) sigaddset(&sigs, s);
  sigaddset(&sigs, SIGHUP);
  for (int s = SIGRTMIN; s <= SIGRTMAX; ++s) sigaddset(&sigs, s);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  for (int s : {SIGPIPE, SIGTSTP, SIGTTIN, SIGTTOU}) std::signal(s, SIG_IGN);
  const int fd = signalfd(-1, &sigs, SFD_CLOEXEC | SFD_NONBLOCK);
  if (fd < 0) throw std::runtime_error(std::string("signalfd: ") + std::strerror(errno));
  return fd;
}

// What the loop thread leaves for the main thread: done flag, realtime outcome, tick count.
struct LoopRun {
  std::atomic<bool> done{false};
  std::string realtime_text;
  std::int64_t ticks = 0;
};

// Fault knobs of the sim backend, from the command line (tests of the shutdown path).
struct SimFaults {
  long nack_after_transfers = -1;  // < 0: none
};

// A calib save killed half-way (kill -9, power cut) left its temp file beside the file.
void remove_stale_calibration_temps(const std::string& calibration_path) {
  std::string why;
  for (const std::string& f : fw::remove_stale_temp_files(calibration_path, &why)) {
    log_line("removed " + f + ", left by an interrupted calib save");
  }
  if (!why.empty()) log_line("looking for stale calibration temp files: " + why);
}

// Datasheet init with read-back; throws naming chip, bus and the failed step.
void init_chip(hal::pca9685::Driver& driver, const fw::DaemonConfig& cfg, const std::string& hal_kind) {
  const hal::Status init = driver.init();
  if (!hal::ok(init)) {
    char addr[8];
    std::snprintf(addr, sizeof addr, "%02x", cfg.i2c.address);
    throw std::runtime_error(std::string("PCA9685 at 0x") + addr + " on " +
                             (hal_kind == "linux" ? cfg.i2c.device : std::string("the simulated bus")) +
                             ": init failed (" + hal::to_string(init) + "): " + driver.last_error());
  }
  log_line("PCA9685 ready: " + ctl::format_value(driver.actual_freq_hz()) + " Hz, " +
           ctl::format_value(driver.us_per_count()) + " us per count (" + hal_kind + " HAL)");
}

ctl::ControlSocketOptions socket_options(const fw::DaemonConfig& cfg) {
  ctl::ControlSocketOptions so;
  so.path = cfg.control.socket_path;
  so.group = cfg.control.socket_group;
  so.max_line_bytes = cfg.control.max_line_bytes;
  so.max_clients = cfg.control.max_clients;
  so.reserved_clients = cfg.control.reserved_clients;
  so.half_line_timeout_s = cfg.control.half_line_timeout_s;
  so.idle_timeout_s = cfg.control.idle_timeout_s;
  so.evict_idle_s = cfg.control.evict_idle_s;
  so.log = log_line;
  return so;
}

// The main thread while the loop runs: signals, the status cache, readiness (the socket is
// served only once status is real), watchdog pings while ticks advance, state changes logged.
class Supervisor {
 public:
  Supervisor(fw::RtCore& core, fw::StatusCache& cache, ctl::ControlServer& server, int sig_fd, std::string ready_note)
      : core_(core), cache_(cache), server_(server), sig_fd_(sig_fd), ready_note_(std::move(ready_note)) {}

  // Until the loop thread says it is done.
  void run(const LoopRun& loop) {
    while (!loop.done.load(std::memory_order_acquire)) {
      pollfd p{sig_fd_, POLLIN, 0};
      ::poll(&p, 1, kMainPollMs);
      if (p.revents & POLLIN) read_signals();
      on_status(loop);
    }
  }
  bool terminating() const { return terminating_; }
  const fw::CoreStatus& last() const { return snap_; }

 private:
  void read_signals() {
    signalfd_siginfo si{};
    while (::read(sig_fd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
      const std::string name = strsignal(static_cast<int>(si.ssi_signo));
      if (si.ssi_signo == SIGHUP) {
        log_line("Hangup: ignored (crawl6d rereads nothing on SIGHUP; send calib load to reload the calibration, "
                 "restart for a config change)");
      } else if (terminating_) {
        log_line(name + ": already stopping");
      } else {
        terminating_ = true;
        log_line(name + ": stopping at the next transition point, then outputs off");
        notifier_.stopping("stopping: parking at the next transition point");
        core_.request_terminate(static_cast<int>(si.ssi_signo));
      }
    }
  }

  void on_status(const LoopRun& loop) {
    const bool fresh = core_.read_status(&snap_);
    if (fresh) cache_.update(snap_);
    if (!ready_ && fresh) {
      // Earlier clients wait in the listen backlog.
      server_.start();
      ready_ = true;
      log_line("ready: " + loop.realtime_text + "; " + ready_note_ + "; socket " + server_.path());
      notifier_.ready(std::string("ready, ") + fw::to_string(snap_.state));
    }
    // Healthy = the loop published a newer tick since the last look (also while parking).
    const bool progressed = snap_.tick > last_tick_seen_;
    if (progressed) last_tick_seen_ = snap_.tick;
    notifier_.watchdog(monotonic_ns(), progressed);
    if (snap_.deadman_stops > deadman_stops_seen_) {
      deadman_stops_seen_ = snap_.deadman_stops;
      log_line("drive: not re-sent within drive.deadman_s, stopping at the next transition point (" +
               std::to_string(deadman_stops_seen_) + " deadman stops since start)");
    }
    std::string state = fw::to_string(snap_.state);
    if (snap_.fault_reason[0]) state += std::string(" (") + snap_.fault_reason + ")";
    if (state != last_state_) {
      last_state_ = state;
      log_line("state " + state);
      if (ready_) notifier_.status(state);
    }
  }

  fw::RtCore& core_;
  fw::StatusCache& cache_;
  ctl::ControlServer& server_;
  int sig_fd_;
  std::string ready_note_;
  fw::SystemdNotifier notifier_;
  bool ready_ = false;
  bool terminating_ = false;
  std::int64_t last_tick_seen_ = -1;
  std::int64_t deadman_stops_seen_ = 0;
  std::string last_state_;
  fw::CoreStatus snap_;
};

int run_daemon(const Inputs& in, const std::string& hal_kind, const std::string& calibration_path, bool realtime,
               const SimFaults& faults) {
  const fw::DaemonConfig& cfg = in.config;
  const crawl6::tables::TableSet& tables = crawl6::tables::builtin_table_set();

  const int sig_fd = take_signals();
  // systemd's CPUSchedulingPolicy=fifo applies to the whole process; only the loop thread
  // should keep it, so the others drop to SCHED_OTHER (always permitted) and the loop thread
  // asks for FIFO again (permitted by LimitRTPRIO).
  sched_param other{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &other);
  remove_stale_calibration_temps(calibration_path);

  Backends hw = make_backends(hal_kind, cfg);
  hal::pca9685::Driver driver(*hw.bus, *hw.clock, {cfg.i2c.address, cfg.pwm.oscillator_hz, cfg.pwm.freq_hz});
  init_chip(driver, cfg, hal_kind);
  if (hw.sim_bus && faults.nack_after_transfers >= 0) {
    hw.sim_bus->fail_after(static_cast<std::size_t>(faults.nack_after_transfers), hal::Status::nack);
    log_line("sim: every I2C transfer after the next " + std::to_string(faults.nack_after_transfers) + " NACKs");
  }

  // The core's joint limits are the angles the chip really drives (firmware/calibration_limits.h).
  fw::ServoCalibration effective[fw::kServos];
  fw::effective_calibrations(in.calibration.servos.data(), driver.period_us(), effective);
  fw::RtCore core(tables, effective, driver, in.core, fw::SafetyLines{hw.estop.get(), hw.power.get(), hw.led.get()});
  fw::Loop loop(*hw.clock, fw::LoopConfig{cfg.loop.rate_hz});

  fw::StatusCache cache;
  fw::CoreCommandHandler handler(core, tables, in.calibration, calibration_path, cfg.loop.rate_hz, cache);
  fw::ProtocolLines protocol(handler);
  ctl::ControlServer server(socket_options(cfg), protocol);
  if (!server.warning().empty()) log_line(server.warning());

  LoopRun lr;
  std::thread loop_thread([&] {
    lr.realtime_text = realtime ? fw::request_realtime(cfg.loop.rt_priority, true).text
                                : std::string("real-time scheduling not requested (--no-realtime)");
    lr.ticks = loop.run(core);
    lr.done.store(true, std::memory_order_release);
  });
  Supervisor supervisor(core, cache, server, sig_fd, in.calibration_note);
  supervisor.run(lr);

  loop_thread.join();
  server.stop();
  fw::CoreStatus snap = supervisor.last();
  if (core.read_status(&snap)) cache.update(snap);
  ::close(sig_fd);
  log_line("loop ended after " + std::to_string(lr.ticks) + " ticks; " +
           (snap.outputs_live ? "outputs NOT confirmed off: the PCA9685 may still drive the servos"
                              : "outputs off") +
           (snap.fault_reason[0] ? std::string(" (") + snap.fault_reason + ")" : std::string()));
  return supervisor.terminating() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crawl6d: plays the compiled-in gait tables on the crawl6 robot's servos at a fixed rate, "
               "controlled over a Unix socket (see crawl6ctl)."};
  std::string config_path = fw::kDefaultConfigPath;
  std::string calibration_path = fw::kDefaultCalibrationPath;
  std::string hal_kind = "linux";
  std::string socket_path;
  bool check_only = false;
  bool no_realtime = false;
  SimFaults sim_faults;
  app.add_option("--config", config_path, "daemon configuration (TOML)")->capture_default_str();
  app.add_option("--calibration", calibration_path, "servo calibration (TOML), rewritten by calib save")
      ->capture_default_str();
  app.add_option("--hal", hal_kind, "backends: linux (i2c-dev, libgpiod) or sim (PCA9685 register fake)")
      ->check(CLI::IsMember({"linux", "sim"}))
      ->capture_default_str();
  app.add_option("--socket", socket_path, "control socket path (overrides control.socket_path)");
  app.add_flag("--no-realtime", no_realtime,
               "skip SCHED_FIFO and mlockall (development hosts, sanitizer builds, tests)");
  app.add_option("--sim-nack-after", sim_faults.nack_after_transfers,
                 "sim HAL only: after N more I2C transfers every transfer NACKs (fault injection)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--check-config", check_only, "validate config, calibration and tables, print a summary, exit");
  bool config_reference = false;
  app.add_flag("--config-reference", config_reference,
               "print every config key with its type, default, range and unit (Markdown), exit");
  CLI11_PARSE(app, argc, argv);

  if (config_reference) {
    std::fputs(fw::config_reference_markdown().c_str(), stdout);
    return 0;
  }
  const crawl6::tables::TableSet& tables = crawl6::tables::builtin_table_set();
  Inputs in;
  try {
    in = load_inputs(config_path, calibration_path, tables);
  } catch (const StartupConfigError& e) {
    std::fprintf(stderr, "crawl6d: %s\n", e.what());
    return kExitConfig;
  }
  if (!socket_path.empty()) in.config.control.socket_path = socket_path;
  if (sim_faults.nack_after_transfers >= 0 && hal_kind != "sim") {
    std::fprintf(stderr, "crawl6d: --sim-nack-after needs --hal sim\n");
    return kExitConfig;
  }
  if (check_only) {
    std::printf("crawl6d: %s: OK: %s\n", config_path.c_str(), fw::summarize(in.config).c_str());
    std::printf("crawl6d: %s\n", in.calibration_note.c_str());
    std::printf("crawl6d: gait tables for robot %s: %zu gaits\n", tables.robot_hash, tables.gait_count);
    return 0;
  }
  log_line(fw::summarize(in.config));
  try {
    return run_daemon(in, hal_kind, calibration_path, !no_realtime, sim_faults);
  } catch (const ctl::ControlSocketSetupError& e) {
    log_line(e.what());
    return kExitConfig;
  } catch (const std::exception& e) {
    log_line(e.what());
    return 1;
  }
}
