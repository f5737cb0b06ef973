// Simulated servo board for crawl6ctl --direct tests: SimI2cBus + PCA9685 register fake, and
// run_ctl wired to open direct mode on it.
#pragma once

#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/calibration_store.h"
#include "firmware/servo_map.h"
#include "hal/sim/manual_clock.h"
#include "hal/sim/pca9685_fake.h"
#include "hal/sim/sim_i2c_bus.h"
#include "tests/tools/fake_daemon.h"
#include "tools/ctl/ctl_direct.h"
#include "units/units.h"
#include "tests/tools/ctl_run.h"

namespace crawl6::test {

namespace sim = crawl6::hal::sim;
using crawl6::ctl::CtlEnv;
using crawl6::ctl::DirectExecutor;
using crawl6::ctl::DirectOptions;
using crawl6::ctl::run_ctl;

// One robot's worth of simulated hardware; each run_ctl is a separate "invocation" that opens
// the chip afresh, as separate crawl6ctl processes would.
struct DirectHarness {
  TempDir dir;
  sim::ManualClock clock;
  sim::SimI2cBus bus;
  sim::Pca9685Fake chip{crawl6::hal::pca9685::kNominalOscillatorHz, &clock};
  std::string calibration = dir.file("calibration.toml");
  CtlEnv env;

  DirectHarness() {
    bus.attach(0x40, &chip);
    env.open_direct = [this](const DirectOptions& o) {
      return std::make_unique<DirectExecutor>(bus, clock, crawl6::ctl::load_direct_setup(o));
    };
  }

  CtlRun ctl(std::vector<std::string> args) {
    args.insert(args.begin(), {"--direct", "--calibration", calibration, "--config", config_path(), "--socket",
                               dir.file("no-daemon.sock")});
    return run_crawl6ctl(std::move(args), "", env);
  }

  // A daemon config with only the required key, so PWM is the built-in 50 Hz at 25 MHz.
  std::string config_path() {
    const std::string p = dir.file("crawl6d.toml");
    std::ofstream(p) << "[robot]\ndescription_hash = \"9b95b06188daa610\"\n";
    return p;
  }

  // Pulse the servo's calibration asks for at angle_deg, after 12-bit quantisation.
  double expected_pulse_us(int servo, double angle_deg) const {
    const auto cal = crawl6::firmware::default_calibration().servos[servo - 1];
    const double period_us = chip.period_us();
    const auto counts =
        crawl6::firmware::pulse_us_to_counts(cal, crawl6::firmware::angle_to_pulse_us(cal, crawl6::units::rad_from_deg(angle_deg)), period_us);
    return crawl6::firmware::counts_to_pulse_us(counts, period_us);
  }
};

}  // namespace crawl6::test
