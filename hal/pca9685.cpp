// PCA9685 driver: datasheet init sequence, prescale arithmetic, one-burst channel updates.
#include "hal/pca9685.h"

#include <cmath>
#include <cstdio>

namespace crawl6::hal::pca9685 {

namespace {
constexpr double kRangeSlack = 0.005;

std::string fmt(const char* f, double a, double b, double c) {
  char buf[192];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}
}  // namespace

bool prescale_for(double oscillator_hz, double pwm_freq_hz, std::uint8_t* prescale, std::string* why) {
  if (!(oscillator_hz >= kMinOscillatorHz && oscillator_hz <= kMaxOscillatorHz)) {
    if (why) *why = fmt("oscillator_hz %.0f is outside [%.0f, %.0f]", oscillator_hz, kMinOscillatorHz, kMaxOscillatorHz);
    return false;
  }
  const double f_min = oscillator_hz / (kCountsPerPeriod * (kMaxPrescale + 1.0));
  const double f_max = oscillator_hz / (kCountsPerPeriod * (kMinPrescale + 1.0));
  if (!(pwm_freq_hz >= f_min * (1 - kRangeSlack) && pwm_freq_hz <= f_max * (1 + kRangeSlack))) {
    if (why)
      *why = fmt("pwm_freq_hz %.3f is outside [%.2f, %.2f] (prescale 3..255 at this oscillator)",
                 pwm_freq_hz, f_min, f_max);
    return false;
  }
  long p = std::lround(oscillator_hz / (kCountsPerPeriod * pwm_freq_hz)) - 1;
  if (p < kMinPrescale) p = kMinPrescale;
  if (p > kMaxPrescale) p = kMaxPrescale;
  *prescale = static_cast<std::uint8_t>(p);
  return true;
}

double actual_freq_hz(double oscillator_hz, std::uint8_t prescale) {
  return oscillator_hz / (kCountsPerPeriod * (prescale + 1.0));
}

Driver::Driver(I2cBus& bus, Clock& clock, const Config& config)
    : bus_(bus), clock_(clock), config_(config) {}

bool Driver::validate(const Config& config, std::string* why) {
  if (config.address > 0x7f) {
    if (why) *why = "address " + std::to_string(config.address) + " is not a 7-bit I2C address (0..127)";
    return false;
  }
  std::uint8_t p = 0;
  return prescale_for(config.oscillator_hz, config.pwm_freq_hz, &p, why);
}

Status Driver::fail(Status s, const char* what) {
  last_error_ = what;
  return s;
}

double Driver::actual_freq_hz() const {
  return pca9685::actual_freq_hz(config_.oscillator_hz, prescale_ ? prescale_ : kMinPrescale);
}

Status Driver::init() {
  initialised_ = false;
  std::uint8_t p = 0;
  if (!prescale_for(config_.oscillator_hz, config_.pwm_freq_hz, &p, nullptr))
    return fail(Status::invalid_argument, "PCA9685 config out of range (oscillator or PWM frequency)");
  const std::uint8_t a = config_.address;
  Status s;
  // Sleep first: PRE_SCALE only takes writes while SLEEP = 1 (7.3.5). ALLCALL is dropped so
  // the chip answers only at its own address.
  const std::uint8_t sleep = MODE1_SLEEP | MODE1_AI;
  if (!ok(s = bus_.write_registers(a, MODE1, &sleep, 1))) return fail(s, "PCA9685 MODE1 (sleep) write failed");
  if (!ok(s = bus_.write_registers(a, PRE_SCALE, &p, 1))) return fail(s, "PCA9685 PRE_SCALE write failed");
  // Totem-pole outputs, not inverted, outputs change on STOP so a burst latches together.
  const std::uint8_t mode2 = MODE2_OUTDRV;
  if (!ok(s = bus_.write_registers(a, MODE2, &mode2, 1))) return fail(s, "PCA9685 MODE2 write failed");
  // Full off before waking, so no channel emits a stale pulse when the oscillator starts.
  const std::uint8_t full_off = LED_FULL;
  if (!ok(s = bus_.write_registers(a, ALL_LED_OFF_H, &full_off, 1)))
    return fail(s, "PCA9685 ALL_LED_OFF_H write failed");
  const std::uint8_t wake = MODE1_AI;
  if (!ok(s = bus_.write_registers(a, MODE1, &wake, 1))) return fail(s, "PCA9685 MODE1 (wake) write failed");
  // 7.3.1.1: oscillator needs 500 us after SLEEP is cleared before RESTART may be written.
  if (!ok(s = clock_.sleep_until_ns(clock_.now_ns() + kWakeDelayNs))) return fail(s, "clock sleep failed");
  const std::uint8_t restart = MODE1_RESTART | MODE1_AI;
  if (!ok(s = bus_.write_registers(a, MODE1, &restart, 1))) return fail(s, "PCA9685 MODE1 (restart) write failed");

  // Read back: a wrong device at 0x40, or a chip that ignored PRE_SCALE, must not pass.
  std::uint8_t mode1 = 0, pre = 0;
  if (!ok(s = bus_.read_registers(a, MODE1, &mode1, 1))) return fail(s, "PCA9685 MODE1 read-back failed");
  if (!ok(s = bus_.read_registers(a, PRE_SCALE, &pre, 1))) return fail(s, "PCA9685 PRE_SCALE read-back failed");
  // RESTART reads 0 once the restart happened; SLEEP must be clear, AI set.
  if ((mode1 & (MODE1_RESTART | MODE1_SLEEP | MODE1_AI | MODE1_EXTCLK)) != MODE1_AI)
    return fail(Status::io_error, "PCA9685 MODE1 read-back mismatch (expected awake, auto-increment)");
  if (pre != p) return fail(Status::io_error, "PCA9685 PRE_SCALE read-back mismatch");
  prescale_ = p;
  initialised_ = true;
  last_error_ = "";
  return Status::ok;
}

Status Driver::write_channels(unsigned first_channel, const ChannelCommand* commands, std::size_t n) {
  if (!initialised_) return fail(Status::not_open, "PCA9685 not initialised");
  if (n == 0 || first_channel >= kChannels || n > kChannels - first_channel)
    return fail(Status::invalid_argument, "PCA9685 channel range out of 0..15");
  std::uint8_t buf[4 * kChannels];
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* b = buf + 4 * i;
    const ChannelCommand& c = commands[i];
    const std::uint16_t off = c.off_count > kMaxCount ? kMaxCount : c.off_count;
    // ON at count 0; OFF at off_count. Full off (bit 4 of OFF_H) overrides everything.
    b[0] = 0;
    b[1] = 0;
    b[2] = static_cast<std::uint8_t>(off & 0xff);
    b[3] = static_cast<std::uint8_t>((off >> 8) & 0x0f);
    if (c.full_off || off == 0) b[3] = LED_FULL;
  }
  const Status s = bus_.write_registers(config_.address, led_on_l(first_channel), buf, 4 * n);
  if (!ok(s)) return fail(s, "PCA9685 channel burst write failed");
  return Status::ok;
}

Status Driver::all_off() {
  const std::uint8_t full_off = LED_FULL;
  const Status s = bus_.write_registers(config_.address, ALL_LED_OFF_H, &full_off, 1);
  if (!ok(s)) return fail(s, "PCA9685 ALL_LED_OFF_H (all off) write failed");
  return Status::ok;
}

}  // namespace crawl6::hal::pca9685
