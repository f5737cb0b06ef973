// NXP PCA9685 16-channel 12-bit PWM driver over the I2cBus contract (datasheet Rev. 4, 2015).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hal/clock.h"
#include "hal/i2c_bus.h"
#include "hal/status.h"

namespace crawl6::hal::pca9685 {

// Register map, names as in datasheet section 7.3 (Table 4).
constexpr std::uint8_t MODE1 = 0x00;
constexpr std::uint8_t MODE2 = 0x01;
constexpr std::uint8_t LED0_ON_L = 0x06;
constexpr std::uint8_t ALL_LED_ON_L = 0xFA;
constexpr std::uint8_t ALL_LED_ON_H = 0xFB;
constexpr std::uint8_t ALL_LED_OFF_L = 0xFC;
constexpr std::uint8_t ALL_LED_OFF_H = 0xFD;
constexpr std::uint8_t PRE_SCALE = 0xFE;
constexpr std::uint8_t TestMode = 0xFF;
constexpr std::uint8_t led_on_l(unsigned ch) { return static_cast<std::uint8_t>(LED0_ON_L + 4 * ch); }
constexpr std::uint8_t led_on_h(unsigned ch) { return static_cast<std::uint8_t>(led_on_l(ch) + 1); }
constexpr std::uint8_t led_off_l(unsigned ch) { return static_cast<std::uint8_t>(led_on_l(ch) + 2); }
constexpr std::uint8_t led_off_h(unsigned ch) { return static_cast<std::uint8_t>(led_on_l(ch) + 3); }

// MODE1 bits (Table 5).
constexpr std::uint8_t MODE1_RESTART = 0x80;
constexpr std::uint8_t MODE1_EXTCLK = 0x40;
constexpr std::uint8_t MODE1_AI = 0x20;
constexpr std::uint8_t MODE1_SLEEP = 0x10;
constexpr std::uint8_t MODE1_ALLCALL = 0x01;
// MODE2 bits (Table 6). OUTDRV = totem-pole outputs; OCH = 0 latches outputs on STOP.
constexpr std::uint8_t MODE2_INVRT = 0x10;
constexpr std::uint8_t MODE2_OCH = 0x08;
constexpr std::uint8_t MODE2_OUTDRV = 0x04;
// Bit 4 of LEDn_ON_H / LEDn_OFF_H: full on / full off (section 7.3.3); full off wins.
constexpr std::uint8_t LED_FULL = 0x10;

constexpr unsigned kChannels = 16;
constexpr unsigned kCountsPerPeriod = 4096;  // 12-bit counter, one constant everywhere
constexpr std::uint16_t kMaxCount = kCountsPerPeriod - 1;
constexpr std::uint8_t kDefaultAddress = 0x40;  // SparkFun Servo pHAT hard-wires A0..A5 low
constexpr std::uint8_t kMinPrescale = 3;  // hardware forces PRE_SCALE >= 3 (section 7.3.5)
constexpr std::uint8_t kMaxPrescale = 255;
constexpr double kNominalOscillatorHz = 25e6;
// Oscillator sanity range: the internal RC runs 23..27 MHz on real parts. init() runs the chip
// on it (EXTCLK stays clear and is checked on read-back), so the external-clock range up to
// 50 MHz (datasheet 7.3.1.1) does not apply; anything outside is a config typo.
constexpr double kMinOscillatorHz = 20e6;
constexpr double kMaxOscillatorHz = 30e6;
// Datasheet 7.3.1.1: SLEEP must be 0 for at least 500 us before RESTART is written.
constexpr std::int64_t kWakeDelayNs = 500'000;

struct Config {
  std::uint8_t address = kDefaultAddress;
  double oscillator_hz = kNominalOscillatorHz;  // internal RC: 23..27 MHz on real parts; trim it
  double pwm_freq_hz = 50.0;
};

// Prescale for a frequency: round(osc / (4096 * f)) - 1 (datasheet eq. 1). The accepted
// range is the hardware's, osc/(4096*256) .. osc/(4096*4), widened by 0.5% so the
// datasheet's rounded 24 Hz and 1526 Hz limits at 25 MHz are accepted.
// Returns false and fills *why when the frequency or oscillator is out of range.
bool prescale_for(double oscillator_hz, double pwm_freq_hz, std::uint8_t* prescale, std::string* why);
// PWM frequency the chip really produces with that prescale.
double actual_freq_hz(double oscillator_hz, std::uint8_t prescale);

// What one channel should output this update.
struct ChannelCommand {
  bool full_off = true;           // output held low (servo receives no pulses)
  std::uint16_t off_count = 0;    // pulse end within the 4096-count period (ON at count 0)
};

class Driver {
 public:
  Driver(I2cBus& bus, Clock& clock, const Config& config);
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  // Validates the config (fills why). Start-up only.
  static bool validate(const Config& config, std::string* why);

  // Datasheet init: SLEEP, PRE_SCALE, MODE2 totem-pole, all outputs full off, wake,
  // wait >= 500 us, RESTART with auto-increment, then read back MODE1 and PRE_SCALE.
  Status init();
  bool initialised() const { return initialised_; }

  // One auto-increment burst LEDn_ON_L(first)..LEDn_OFF_H(first+n-1): 4 bytes a channel,
  // all latched together at the STOP condition. No allocation.
  Status write_channels(unsigned first_channel, const ChannelCommand* commands, std::size_t n);

  // Every output low through ALL_LED_OFF_H full-off. The pHAT ties OE low, so this
  // register write is the only way to stop the pulses.
  Status all_off();

  std::uint8_t prescale() const { return prescale_; }
  double actual_freq_hz() const;
  double period_us() const { return 1e6 / actual_freq_hz(); }
  double us_per_count() const { return period_us() / kCountsPerPeriod; }

  // Static text of the last failure ("PCA9685 MODE1 read-back mismatch", ...).
  const char* last_error() const { return last_error_; }

 private:
  Status fail(Status s, const char* what);

  I2cBus& bus_;
  Clock& clock_;
  Config config_;
  std::uint8_t prescale_ = 0;
  bool initialised_ = false;
  const char* last_error_ = "";
};

}  // namespace crawl6::hal::pca9685
