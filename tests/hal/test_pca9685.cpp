// PCA9685 driver against the register-level fake on the simulated bus.
#include <cmath>
#include <string>
#include <vector>

#include "hal/pca9685.h"
#include "hal/sim/manual_clock.h"
#include "hal/sim/pca9685_fake.h"
#include "hal/sim/sim_i2c_bus.h"
#include "tests/support/test_helpers.h"

using namespace crawl6::hal;
using namespace crawl6::hal::pca9685;
using crawl6::hal::sim::ManualClock;
using crawl6::hal::sim::Pca9685Fake;
using crawl6::hal::sim::SimI2cBus;
using crawl6::hal::sim::Transfer;

namespace {

struct Rig {
  ManualClock clock{1'000'000'000};
  SimI2cBus bus;
  Pca9685Fake chip{25e6, &clock};
  Driver driver;
  explicit Rig(Config c = Config{}) : driver(bus, clock, c) {
    bus.attach(0x40, &chip);
    bus.set_logging(true);
  }
};

void expect_transfer(const Transfer& t, bool read, std::uint8_t reg, std::vector<std::uint8_t> data) {
  assert_int_equal(t.read, read);
  assert_int_equal(t.addr7, 0x40);
  assert_int_equal(t.reg, reg);
  assert_int_equal(t.data.size(), data.size());
  for (std::size_t i = 0; i < data.size(); ++i) assert_int_equal(t.data[i], data[i]);
}

void init_writes_the_datasheet_sequence_at_50hz_with_25mhz(void**) {
  Rig r;
  assert_int_equal(r.driver.init(), Status::ok);
  const auto& log = r.bus.log();
  assert_int_equal(log.size(), 8);
  expect_transfer(log[0], false, MODE1, {0x30});      // SLEEP | AI
  expect_transfer(log[1], false, PRE_SCALE, {0x79});  // round(25e6 / (4096 * 50)) - 1 = 121
  expect_transfer(log[2], false, MODE2, {0x04});      // OUTDRV totem pole
  expect_transfer(log[3], false, ALL_LED_OFF_H, {0x10});
  expect_transfer(log[4], false, MODE1, {0x20});      // wake, AI
  expect_transfer(log[5], false, MODE1, {0xA0});      // RESTART | AI
  expect_transfer(log[6], true, MODE1, {0x20});
  expect_transfer(log[7], true, PRE_SCALE, {0x79});
  assert_true(r.driver.initialised());
  assert_int_equal(r.chip.prescale(), 0x79);
  assert_false(r.chip.sleeping());
}

void init_waits_at_least_500us_between_wake_and_restart(void**) {
  Rig r;
  const std::int64_t t0 = r.clock.now_ns();
  assert_int_equal(r.driver.init(), Status::ok);
  assert_true(r.clock.now_ns() - t0 >= kWakeDelayNs);
  assert_int_equal(r.chip.early_restarts(), 0);
  assert_int_equal(r.chip.restarts(), 1);
  assert_int_equal(r.chip.prescale_writes_ignored(), 0);
}

void prescale_matches_the_datasheet_formula(void**) {
  struct Case { double f; std::uint8_t p; } cases[] = {
      {50, 121}, {200, 30}, {333, 17}, {24, 253}, {1526, 3}, {60, 101}};
  for (const auto& c : cases) {
    std::uint8_t p = 0;
    std::string why;
    assert_true(prescale_for(25e6, c.f, &p, &why));
    assert_int_equal(p, c.p);
  }
  std::uint8_t p = 0;
  assert_true(prescale_for(26.5e6, 50, &p, nullptr));  // trimmed oscillator
  assert_int_equal(p, 128);
  assert_near(actual_freq_hz(25e6, 121), 50.0288, 1e-3);
}

void rejects_frequencies_outside_prescale_3_to_255(void**) {
  const double bad[] = {23.0, 1534.0, 0.0, -50.0, NAN, INFINITY, 10000.0};
  for (double f : bad) {
    std::uint8_t p = 0;
    std::string why;
    assert_false(prescale_for(25e6, f, &p, &why));
    assert_true(why.find("pwm_freq_hz") != std::string::npos);
  }
  std::string why;
  std::uint8_t p = 0;
  assert_false(prescale_for(5e6, 50, &p, &why));
  assert_true(why.find("oscillator_hz") != std::string::npos);
  Config c;
  c.pwm_freq_hz = 2000;
  assert_false(Driver::validate(c, &why));
  Rig r(c);
  assert_int_equal(r.driver.init(), Status::invalid_argument);
  assert_int_equal(r.bus.log().size(), 0);  // nothing reached the bus
}

void init_at_333hz_programs_prescale_17(void**) {
  Config c;
  c.pwm_freq_hz = 333;
  Rig r(c);
  assert_int_equal(r.driver.init(), Status::ok);
  assert_int_equal(r.chip.prescale(), 17);
  assert_near(r.driver.period_us(), 1e6 / (25e6 / (4096 * 18.0)), 1e-9);
}

void write_channels_is_one_auto_increment_burst(void**) {
  Rig r;
  assert_int_equal(r.driver.init(), Status::ok);
  r.bus.clear_log();
  ChannelCommand cmd[6];
  for (unsigned i = 0; i < 6; ++i) {
    cmd[i].full_off = false;
    cmd[i].off_count = static_cast<std::uint16_t>(205 + 20 * i);
  }
  cmd[4].full_off = true;
  assert_int_equal(r.driver.write_channels(0, cmd, 6), Status::ok);
  assert_int_equal(r.bus.log().size(), 1);
  const Transfer& t = r.bus.log()[0];
  assert_int_equal(t.reg, led_on_l(0));
  assert_int_equal(t.data.size(), 24);
  const std::uint8_t ch0[] = {0x00, 0x00, 205, 0x00};
  for (int i = 0; i < 4; ++i) assert_int_equal(t.data[i], ch0[i]);
  assert_int_equal(t.data[4 * 4 + 3], LED_FULL);
  for (unsigned i = 0; i < 6; ++i) {
    if (i == 4) {
      assert_true(r.chip.full_off(4));
      assert_true(r.chip.pulse_us(4) == 0.0);
      continue;
    }
    const double want = (205 + 20 * i) * r.driver.us_per_count();
    assert_near(r.chip.pulse_us(i), want, 1e-9);
  }
  assert_true(r.chip.full_off(6));  // untouched channels stay off
}

void write_channels_can_start_at_any_channel(void**) {
  Rig r;
  assert_int_equal(r.driver.init(), Status::ok);
  r.bus.clear_log();
  ChannelCommand cmd[2] = {{false, 300}, {false, 310}};
  assert_int_equal(r.driver.write_channels(14, cmd, 2), Status::ok);
  assert_int_equal(r.bus.log()[0].reg, led_on_l(14));
  assert_int_equal(r.chip.off_count(15), 310);
  assert_int_equal(r.driver.write_channels(15, cmd, 2), Status::invalid_argument);
  assert_int_equal(r.driver.write_channels(0, cmd, 0), Status::invalid_argument);
  assert_int_equal(r.bus.log().size(), 1);
}

void all_off_sets_full_off_on_every_channel(void**) {
  Rig r;
  assert_int_equal(r.driver.init(), Status::ok);
  ChannelCommand cmd[16];
  for (auto& c : cmd) c = {false, 307};
  assert_int_equal(r.driver.write_channels(0, cmd, 16), Status::ok);
  assert_true(r.chip.pulse_us(9) > 1000);
  r.bus.clear_log();
  assert_int_equal(r.driver.all_off(), Status::ok);
  assert_int_equal(r.bus.log().size(), 1);
  expect_transfer(r.bus.log()[0], false, ALL_LED_OFF_H, {0x10});
  for (unsigned ch = 0; ch < kChannels; ++ch) assert_true(r.chip.pulse_us(ch) == 0.0);
}

void nack_during_init_is_reported_with_the_failing_step(void**) {
  const char* steps[] = {"PCA9685 MODE1 (sleep) write failed",   "PCA9685 PRE_SCALE write failed",
                         "PCA9685 MODE2 write failed",           "PCA9685 ALL_LED_OFF_H write failed",
                         "PCA9685 MODE1 (wake) write failed",    "PCA9685 MODE1 (restart) write failed",
                         "PCA9685 MODE1 read-back failed",       "PCA9685 PRE_SCALE read-back failed"};
  for (std::size_t k = 0; k < 8; ++k) {
    Rig r;
    r.bus.fail_after(k, Status::nack);
    assert_int_equal(r.driver.init(), Status::nack);
    assert_false(r.driver.initialised());
    assert_string_equal(r.driver.last_error(), steps[k]);
  }
  // A missing chip: nobody at 0x40.
  Rig r;
  r.bus.detach(0x40);
  assert_int_equal(r.driver.init(), Status::nack);
  assert_false(r.driver.initialised());
  ChannelCommand cmd[1] = {{false, 300}};
  assert_int_equal(r.driver.write_channels(0, cmd, 1), Status::not_open);
}

// A device that keeps SLEEP stuck at 0 (a non-PCA9685 at 0x40, or a broken chip):
// PRE_SCALE writes are ignored, so the read-back must catch it.
class SleeplessChip final : public crawl6::hal::sim::I2cDevice {
 public:
  Pca9685Fake inner{25e6, nullptr};
  void on_write(std::uint8_t reg, const std::uint8_t* d, std::size_t n) override {
    std::vector<std::uint8_t> v(d, d + n);
    if (reg == MODE1 && n > 0) v[0] &= static_cast<std::uint8_t>(~MODE1_SLEEP);
    inner.on_write(reg, v.data(), n);
  }
  void on_read(std::uint8_t reg, std::uint8_t* d, std::size_t n) override { inner.on_read(reg, d, n); }
};

void prescale_read_back_mismatch_fails_init(void**) {
  ManualClock clock;
  SimI2cBus bus;
  SleeplessChip chip;
  std::uint8_t awake = MODE1_AI;
  chip.inner.on_write(MODE1, &awake, 1);
  bus.attach(0x40, &chip);
  Driver d(bus, clock, Config{});
  assert_int_equal(d.init(), Status::io_error);
  assert_false(d.initialised());
  assert_string_equal(d.last_error(), "PCA9685 PRE_SCALE read-back mismatch");
}

void nack_mid_burst_is_not_reported_as_success(void**) {
  Rig r;
  assert_int_equal(r.driver.init(), Status::ok);
  ChannelCommand cmd[6];
  for (auto& c : cmd) c = {false, 300};
  r.bus.nack_after_bytes(10);
  assert_int_equal(r.driver.write_channels(0, cmd, 6), Status::nack);
  assert_string_equal(r.driver.last_error(), "PCA9685 channel burst write failed");
  r.bus.fail_next(1, Status::io_error);
  assert_int_equal(r.driver.all_off(), Status::io_error);
  assert_int_equal(r.driver.write_channels(0, cmd, 6), Status::ok);  // bus recovered
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(init_writes_the_datasheet_sequence_at_50hz_with_25mhz),
      cmocka_unit_test(init_waits_at_least_500us_between_wake_and_restart),
      cmocka_unit_test(prescale_matches_the_datasheet_formula),
      cmocka_unit_test(rejects_frequencies_outside_prescale_3_to_255),
      cmocka_unit_test(init_at_333hz_programs_prescale_17),
      cmocka_unit_test(write_channels_is_one_auto_increment_burst),
      cmocka_unit_test(write_channels_can_start_at_any_channel),
      cmocka_unit_test(all_off_sets_full_off_on_every_channel),
      cmocka_unit_test(nack_during_init_is_reported_with_the_failing_step),
      cmocka_unit_test(prescale_read_back_mismatch_fails_init),
      cmocka_unit_test(nack_mid_burst_is_not_reported_as_success),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
