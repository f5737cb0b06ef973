// crawl6ctl as a function: parses arguments, talks to crawl6d (or the PCA9685 in --direct mode).
#pragma once

#include <functional>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/ctl/ctl_client.h"

namespace crawl6::ctl {

// Exit codes, also printed by --help and listed in docs/calibration.md.
constexpr int kExitOk = 0;
constexpr int kExitDaemonErr = 1;    // the daemon (or direct mode) replied ERR
constexpr int kExitUsage = 2;        // bad command line
constexpr int kExitUnreachable = 3;  // cannot reach the daemon (not running, permission, timeout)
constexpr int kExitHardware = 4;     // --direct: bus/chip/lock/calibration file error

// Direct mode cannot use the hardware; maps to kExitHardware.
class HardwareError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where protocol lines go: the daemon's socket, or the in-process direct-mode executor.
class Transport {
 public:
  virtual ~Transport() = default;
  virtual Reply request(const std::string& line) = 0;
};

// What --direct needs to open the chip (filled from the command line).
struct DirectOptions {
  std::string i2c_device = "/dev/i2c-2";
  unsigned address = 0x40;
  // --i2c / --address on the command line; otherwise the daemon config's i2c.device and
  // i2c.address apply when that file exists (so the unit's ExecStopPost hits the same chip).
  bool i2c_given = false;
  bool address_given = false;
  std::string config_path = "/etc/crawl6/crawl6d.toml";  // PWM frequency and oscillator trim
  bool config_given = false;  // --config on the command line: a missing file is then an error
  std::string calibration_path = "/var/lib/crawl6/calibration.toml";
  std::string socket_path;  // a live daemon here makes direct mode refuse
};

// Replaceable pieces, so tests can run direct mode on the simulated bus.
struct CtlEnv {
  // Opens direct mode; throws HardwareError. Empty = the Linux i2c-dev implementation.
  std::function<std::unique_ptr<Transport>(const DirectOptions&)> open_direct;
  // Input fd of interactive mode (a terminal).
  int terminal_fd = 0;
  // How calib check holds each position (seconds); empty = really sleep. Tests that run the
  // documented commands skip the wait, not the moves.
  std::function<void(double seconds)> dwell;
};

// argv without the program name. Never throws; returns one of the exit codes above.
int run_ctl(const std::vector<std::string>& args, std::ostream& out, std::ostream& err, const CtlEnv& env = {});

}  // namespace crawl6::ctl
