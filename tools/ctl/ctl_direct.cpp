// --direct: protocol lines executed on the PCA9685; Linux opening refuses while crawl6d holds the bus.
#include "tools/ctl/ctl_direct.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

#include "firmware/config.h"
#include "hal/linux/linux_clock.h"
#include "hal/linux/linux_i2c_bus.h"
#include "units/units.h"

namespace crawl6::ctl {

namespace {

namespace pca = hal::pca9685;
using firmware::control::Command;
using firmware::control::CommandKind;

using crawl6::units::kDegPerRad;
constexpr double kMaxJogDeg = 10.0;  // same largest single jog as the daemon's protocol default
constexpr const char* kNeedsDaemon = "needs crawl6d (--direct only does status, set, jog, relax, off and calib)";

// Routes handle_request's callbacks to the executor's private members.
class Handler final : public firmware::control::CommandHandler {
 public:
  Handler(std::function<firmware::control::ProtocolLimits()> limits, std::function<firmware::control::Reply(const Command&)> execute)
      : limits_(std::move(limits)), execute_(std::move(execute)) {}
  firmware::control::ProtocolLimits limits() override { return limits_(); }
  firmware::control::Reply execute(const Command& c) override { return execute_(c); }

 private:
  std::function<firmware::control::ProtocolLimits()> limits_;
  std::function<firmware::control::Reply(const Command&)> execute_;
};

firmware::control::Reply refuse(std::string text) { return {false, std::move(text)}; }

// Degrees for messages, rounded to 0.01 (limits are stored in radians).
std::string deg2(double deg) { return firmware::control::format_value(std::round(deg * 100) / 100); }

std::string hex_address(unsigned a) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02x", a);
  return buf;
}

}  // namespace

DirectExecutor::DirectExecutor(hal::I2cBus& bus, hal::Clock& clock, DirectSetup setup)
    : driver_(bus, clock, setup.chip), setup_(std::move(setup)) {
  std::string why;
  if (!pca::Driver::validate(setup_.chip, &why)) throw HardwareError("PCA9685 settings: " + why);
  const std::uint8_t a = setup_.chip.address;
  std::uint8_t mode1 = 0, pre = 0;
  if (!hal::ok(bus.read_registers(a, pca::MODE1, &mode1, 1)) || !hal::ok(bus.read_registers(a, pca::PRE_SCALE, &pre, 1))) {
    throw HardwareError("no PCA9685 answers at address " + hex_address(a) +
                        " (is the Servo pHAT seated and powered?)");
  }
  std::uint8_t expected_pre = 0;
  pca::prescale_for(setup_.chip.oscillator_hz, setup_.chip.pwm_freq_hz, &expected_pre, nullptr);
  // Only a chip that is awake, auto-incrementing and at our prescale was left by us; any other
  // register contents (power-on, another program) mean nothing and stay off.
  const bool ours = (mode1 & (pca::MODE1_SLEEP | pca::MODE1_AI)) == pca::MODE1_AI && pre == expected_pre;
  if (ours) {
    std::uint8_t regs[4 * pca::kChannels];
    if (!hal::ok(bus.read_registers(a, pca::led_on_l(0), regs, sizeof regs))) {
      throw HardwareError("PCA9685 LEDn read failed");
    }
    for (unsigned ch = 0; ch < pca::kChannels; ++ch) {
      const std::uint8_t* r = regs + 4 * ch;
      const unsigned on = r[0] | ((r[1] & 0x0f) << 8);
      const unsigned off = r[2] | ((r[3] & 0x0f) << 8);
      const bool full = (r[3] & pca::LED_FULL) || (r[1] & pca::LED_FULL);
      channels_[ch].full_off = full || off == on;
      channels_[ch].off_count = static_cast<std::uint16_t>((off - on) & pca::kMaxCount);
    }
  }
  if (!hal::ok(driver_.init())) throw HardwareError(driver_.last_error());
  for (unsigned ch = 0; ch < pca::kChannels; ++ch) {
    if (channels_[ch].full_off) continue;
    if (!hal::ok(driver_.write_channels(ch, &channels_[ch], 1))) throw HardwareError(driver_.last_error());
  }
}

firmware::control::ProtocolLimits DirectExecutor::limits() const {
  firmware::control::ProtocolLimits l;
  for (int i = 0; i < firmware::control::kProtocolServos; ++i) {
    l.min_angle_deg[i] = setup_.calibration.servos[i].min_angle_rad * kDegPerRad;
    l.max_angle_deg[i] = setup_.calibration.servos[i].max_angle_rad * kDegPerRad;
  }
  l.max_jog_deg = kMaxJogDeg;
  return l;
}

bool DirectExecutor::present_pulse_us(int servo, double* pulse_us) const {
  const pca::ChannelCommand& c = channels_[setup_.calibration.servos[servo - 1].channel];
  if (c.full_off) return false;
  *pulse_us = firmware::counts_to_pulse_us(c.off_count, driver_.period_us());
  return true;
}

firmware::control::Reply DirectExecutor::write_angle(int servo, double angle_rad) {
  const firmware::ServoCalibration& cal = setup_.calibration.servos[servo - 1];
  const double pulse_us = firmware::angle_to_pulse_us(cal, angle_rad);
  pca::ChannelCommand c;
  c.full_off = false;
  c.off_count = firmware::pulse_us_to_counts(cal, pulse_us, driver_.period_us());
  if (!hal::ok(driver_.write_channels(cal.channel, &c, 1))) throw HardwareError(driver_.last_error());
  channels_[cal.channel] = c;
  const double out_us = firmware::counts_to_pulse_us(c.off_count, driver_.period_us());
  return {true, "servo " + std::to_string(servo) + " at " +
                    firmware::control::format_value(std::round(firmware::pulse_us_to_angle_rad(cal, out_us) * kDegPerRad * 100) / 100) +
                    " deg (pulse " + firmware::control::format_value(std::round(out_us * 10) / 10) + " us, channel " +
                    std::to_string(cal.channel) + ")"};
}

std::string DirectExecutor::status_json() const {
  firmware::control::StatusSnapshot s;
  std::string limp;
  for (int servo = 1; servo <= firmware::control::kProtocolServos; ++servo) {
    double pulse_us = 0;
    if (present_pulse_us(servo, &pulse_us)) {
      s.outputs_on = true;
      s.commanded_deg[servo - 1] =
          firmware::pulse_us_to_angle_rad(setup_.calibration.servos[servo - 1], pulse_us) * kDegPerRad;
    } else {
      limp += " " + std::to_string(servo);
    }
  }
  s.state = limp.empty() ? "direct" : "direct, limp servos:" + limp;
  return firmware::control::format_status_json(s);
}

firmware::control::Reply DirectExecutor::execute(const Command& c) {
  switch (c.kind) {
    case CommandKind::status: return {true, status_json()};
    case CommandKind::off:
      if (!hal::ok(driver_.all_off())) throw HardwareError(driver_.last_error());
      for (pca::ChannelCommand& ch : channels_) ch = pca::ChannelCommand{};
      return {true, "all outputs full off"};
    case CommandKind::set: return write_angle(c.servo, c.angle_deg / kDegPerRad);
    case CommandKind::relax: {
      const unsigned ch = setup_.calibration.servos[c.servo - 1].channel;
      pca::ChannelCommand off;  // full off by default
      if (!hal::ok(driver_.write_channels(ch, &off, 1))) throw HardwareError(driver_.last_error());
      channels_[ch] = off;
      return {true, "servo " + std::to_string(c.servo) + " relaxed (channel " + std::to_string(ch) +
                        " full off; set " + std::to_string(c.servo) + " DEG drives it again)"};
    }
    case CommandKind::jog: {
      double pulse_us = 0;
      if (!present_pulse_us(c.servo, &pulse_us)) {
        return refuse("servo " + std::to_string(c.servo) + " is limp (full off); give it a pulse first: set " +
                      std::to_string(c.servo) + " 0");
      }
      const firmware::ServoCalibration& cal = setup_.calibration.servos[c.servo - 1];
      const double target_rad = firmware::pulse_us_to_angle_rad(cal, pulse_us) + c.angle_deg / kDegPerRad;
      if (target_rad < cal.min_angle_rad - 1e-9 || target_rad > cal.max_angle_rad + 1e-9) {
        return refuse("servo " + std::to_string(c.servo) + " would go to " +
                      deg2(target_rad * kDegPerRad) + " deg, outside [" + deg2(cal.min_angle_rad * kDegPerRad) + ", " +
                      deg2(cal.max_angle_rad * kDegPerRad) + "] deg");
      }
      return write_angle(c.servo, target_rad);
    }
    case CommandKind::calib_zero: {
      double pulse_us = 0;
      if (!present_pulse_us(c.servo, &pulse_us)) {
        return refuse("servo " + std::to_string(c.servo) + " is limp; jog it to its zero position first");
      }
      firmware::CalibrationSet next = setup_.calibration;
      next.servos[c.servo - 1].zero_pulse_us = pulse_us;
      std::string why;
      // No daemon keeps the change in memory between invocations, so it is saved at once.
      if (!firmware::save_calibration(setup_.calibration_path, next, &why)) return refuse(why);
      setup_.calibration = next;
      return {true, "servo " + std::to_string(c.servo) + " zero_pulse_us = " + firmware::control::format_value(pulse_us) +
                        " (saved to " + setup_.calibration_path + ")"};
    }
    case CommandKind::calib_show: return {true, firmware::calibration_json(setup_.calibration)};
    case CommandKind::calib_save: {
      std::string why;
      if (!firmware::save_calibration(setup_.calibration_path, setup_.calibration, &why)) return refuse(why);
      return {true, "saved to " + setup_.calibration_path};
    }
    case CommandKind::calib_load:
      try {
        setup_.calibration = firmware::load_calibration(setup_.calibration_path);
      } catch (const firmware::ConfigError& e) {
        return refuse(e.what());
      }
      return {true, "loaded " + setup_.calibration_path};
    default: break;
  }
  return refuse(kNeedsDaemon);
}

Reply DirectExecutor::request(const std::string& line) {
  // Gait commands are refused before parsing: the parser would only say "unknown gait".
  const std::size_t start = line.find_first_not_of(" \t");
  const std::string word = start == std::string::npos ? "" : line.substr(start, line.find_first_of(" \t", start) - start);
  for (const char* gait_word : {"walk", "stop", "stand", "gaits", "period", "hold"}) {
    if (word == gait_word) return {false, word + ": " + kNeedsDaemon};
  }
  Handler h([this] { return limits(); }, [this](const Command& c) { return execute(c); });
  return parse_reply(firmware::control::handle_request(line, h));
}

namespace {

// Owns what direct mode opened on Linux; members are destroyed in reverse, lock last.
class LinuxDirect final : public Transport {
 public:
  LinuxDirect(hal::BusLock lock, hal::LinuxI2cBus bus, DirectSetup setup)
      : lock_(std::move(lock)), bus_(std::move(bus)), executor_(bus_, clock_, std::move(setup)) {}
  Reply request(const std::string& line) override { return executor_.request(line); }

 private:
  hal::BusLock lock_;
  hal::LinuxI2cBus bus_;
  hal::LinuxClock clock_;
  DirectExecutor executor_;
};

}  // namespace

hal::BusLock lock_i2c_device(const std::string& device) {
  hal::BusLock lock = hal::BusLock::acquire(device);
  const int e = lock.error_number();
  switch (lock.result()) {
    case hal::BusLock::Result::held: return lock;
    case hal::BusLock::Result::open_failed:
      if (e == ENOENT) {
        throw HardwareError("no I2C device " + device + " (is the bus enabled in the device tree? see docs/calibration.md)");
      }
      if (e == EACCES) {
        throw HardwareError("permission denied on " + device +
                            ": join group i2c (sudo usermod -aG i2c $USER, then log in again)");
      }
      throw HardwareError("cannot open " + device + ": " + std::strerror(e));
    case hal::BusLock::Result::busy:
      throw HardwareError(device + " is locked by another process (crawl6d or another crawl6ctl --direct); "
                          "stop it first: systemctl stop crawl6");
    case hal::BusLock::Result::lock_failed: break;
  }
  throw HardwareError("cannot lock " + device + ": " + std::strerror(e));
}

void refuse_if_daemon_answers(const std::string& socket_path) {
  if (socket_path.empty()) return;
  bool daemon_up = false;
  try {
    Connection probe(socket_path, 1000);
    daemon_up = true;
  } catch (const ClientError&) {
  }
  if (daemon_up) {
    throw HardwareError("crawl6d is running (" + socket_path +
                        " answers); stop it first (systemctl stop crawl6) or use crawl6ctl without --direct");
  }
}

DirectOptions with_config_bus(const DirectOptions& o) {
  DirectOptions out = o;
  if (o.i2c_given && o.address_given) return out;
  struct stat st {};
  if (!o.config_given && ::stat(o.config_path.c_str(), &st) != 0) return out;
  try {
    const firmware::DaemonConfig cfg = firmware::load_daemon_config(o.config_path);
    if (!o.i2c_given) out.i2c_device = cfg.i2c.device;
    if (!o.address_given) out.address = cfg.i2c.address;
  } catch (const firmware::ConfigError& e) {
    throw HardwareError(e.what());
  }
  return out;
}

DirectSetup load_direct_setup(const DirectOptions& o) {
  DirectSetup setup;
  setup.chip.address = static_cast<std::uint8_t>(o.address);
  setup.calibration_path = o.calibration_path;
  try {
    struct stat st {};
    if (o.config_given || ::stat(o.config_path.c_str(), &st) == 0) {
      const firmware::DaemonConfig cfg = firmware::load_daemon_config(o.config_path);
      setup.chip.oscillator_hz = cfg.pwm.oscillator_hz;
      setup.chip.pwm_freq_hz = cfg.pwm.freq_hz;
    }
    // Before the first `calib zero` there is no file: start from the defaults (servo i on
    // channel i-1); a file that exists must be valid.
    setup.calibration = ::stat(o.calibration_path.c_str(), &st) == 0 ? firmware::load_calibration(o.calibration_path)
                                                                     : firmware::default_calibration();
  } catch (const firmware::ConfigError& e) {
    throw HardwareError(e.what());
  }
  return setup;
}

std::unique_ptr<Transport> open_linux_direct(const DirectOptions& given) {
  const DirectOptions o = with_config_bus(given);
  // A daemon that answers on its socket owns the servos even if it has not locked the bus.
  refuse_if_daemon_answers(o.socket_path);
  hal::BusLock lock = lock_i2c_device(o.i2c_device);
  try {
    DirectSetup setup = load_direct_setup(o);
    hal::LinuxI2cBus bus = hal::LinuxI2cBus::open(o.i2c_device);
    if (bus.probe(setup.chip.address) == hal::Status::busy) {
      throw HardwareError("a kernel driver owns address " + hex_address(o.address) + " on " + o.i2c_device +
                          " (pwm-pca9685 overlay?); remove it so crawl6 can drive the chip");
    }
    return std::make_unique<LinuxDirect>(std::move(lock), std::move(bus), std::move(setup));
  } catch (const hal::LinuxHalError& e) {
    throw HardwareError(e.what());
  }
}

}  // namespace crawl6::ctl
