// --direct mode: crawl6ctl executes jog/set/off/calib itself on the PCA9685, for bring-up without crawl6d.
#pragma once

#include <array>
#include <string>

#include "firmware/calibration_store.h"
#include "firmware/control_protocol.h"
#include "hal/clock.h"
#include "hal/i2c_bus.h"
#include "hal/linux/bus_lock.h"
#include "hal/pca9685.h"
#include "tools/ctl/ctl_app.h"

namespace crawl6::ctl {

struct DirectSetup {
  hal::pca9685::Config chip;
  std::string calibration_path;
  firmware::CalibrationSet calibration;  // loaded from calibration_path, or the defaults
};

// Speaks the daemon's protocol lines (control_protocol.h) against the chip, so every
// subcommand works the same in both modes. There is no daemon memory between invocations,
// so the chip's registers are the state: the present pulse of a channel is read back from
// LEDn_OFF, and `calib zero` writes the calibration file at once (atomically).
// walk/stop/stand/gaits need the daemon's gait tables and answer ERR.
class DirectExecutor final : public Transport {
 public:
  // Reads the channels the chip already outputs (a previous invocation's), runs the
  // datasheet init, and restores them when the chip was running at the same prescale, so
  // `crawl6ctl --direct set 2 5` does not drop servo 1. Throws HardwareError.
  DirectExecutor(hal::I2cBus& bus, hal::Clock& clock, DirectSetup setup);

  Reply request(const std::string& line) override;

  const firmware::CalibrationSet& calibration() const { return setup_.calibration; }

 private:
  firmware::control::Reply execute(const firmware::control::Command& c);
  firmware::control::ProtocolLimits limits() const;
  // Present pulse of servo (1..6), false when its channel is full off.
  bool present_pulse_us(int servo, double* pulse_us) const;
  firmware::control::Reply write_angle(int servo, double angle_rad);
  std::string status_json() const;

  hal::pca9685::Driver driver_;
  DirectSetup setup_;
  std::array<hal::pca9685::ChannelCommand, hal::pca9685::kChannels> channels_{};
};

// The steps of opening direct mode on Linux, in the order open_linux_direct runs them.
// Each throws HardwareError with the fix in the message.
// 1. A daemon answering on `socket_path` owns the servos: refuse.
void refuse_if_daemon_answers(const std::string& socket_path);
// 2. flock(LOCK_EX | LOCK_NB) on the i2c-dev node (hal::BusLock); returns the held lock.
hal::BusLock lock_i2c_device(const std::string& device);
// 0. The bus and address: the command line's, else the daemon config's (when it exists).
DirectOptions with_config_bus(const DirectOptions& options);
// 3. PWM settings from the daemon config (when present or given) and the calibration file
// (defaults before the first save).
DirectSetup load_direct_setup(const DirectOptions& options);

}  // namespace crawl6::ctl
