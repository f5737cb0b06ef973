// The PCA9685 fake honours the datasheet rules the driver tests rely on.
#include <cmath>

#include "hal/sim/manual_clock.h"
#include "hal/sim/pca9685_fake.h"
#include "tests/support/test_helpers.h"

using namespace crawl6::hal;
using namespace crawl6::hal::pca9685;
using crawl6::hal::sim::ManualClock;
using crawl6::hal::sim::Pca9685Fake;

namespace {

void w(Pca9685Fake& f, std::uint8_t reg, std::initializer_list<std::uint8_t> bytes) {
  f.on_write(reg, bytes.begin(), bytes.size());
}
std::uint8_t r1(Pca9685Fake& f, std::uint8_t reg) {
  std::uint8_t v = 0;
  f.on_read(reg, &v, 1);
  return v;
}

void powers_on_asleep_with_all_channels_full_off(void**) {
  Pca9685Fake f;
  assert_true(f.sleeping());
  assert_int_equal(r1(f, MODE1), 0x11);
  assert_int_equal(r1(f, MODE2), 0x04);
  assert_int_equal(f.prescale(), 0x1E);
  for (unsigned ch = 0; ch < kChannels; ++ch) assert_true(f.full_off(ch));
}

void rejects_prescale_write_while_awake(void**) {
  Pca9685Fake f;
  w(f, MODE1, {0x20});
  w(f, PRE_SCALE, {0x79});
  assert_int_equal(f.prescale(), 0x1E);
  assert_int_equal(f.prescale_writes_ignored(), 1);
  w(f, MODE1, {0x30});
  w(f, PRE_SCALE, {0x79});
  assert_int_equal(f.prescale(), 0x79);
}

void prescale_is_floored_at_3(void**) {
  Pca9685Fake f;
  w(f, PRE_SCALE, {0x01});
  assert_int_equal(f.prescale(), 3);
}

void auto_increment_wraps_from_led15_off_h_to_mode1(void**) {
  Pca9685Fake f;
  w(f, MODE1, {0x30});  // asleep, AI
  // LED15_ON_L..LED15_OFF_H then MODE1, MODE2.
  w(f, led_on_l(15), {0x00, 0x00, 0x34, 0x01, 0x31, 0x0C});
  assert_int_equal(f.off_count(15), 0x134);
  assert_int_equal(r1(f, MODE1), 0x31);
  assert_int_equal(r1(f, MODE2), 0x0C);
}

void auto_increment_wraps_from_pre_scale_to_mode1(void**) {
  Pca9685Fake f;
  w(f, MODE1, {0x30});
  w(f, ALL_LED_ON_L, {0x00, 0x00, 0x00, 0x00, 0x65, 0x30});
  assert_int_equal(f.prescale(), 0x65);
  assert_int_equal(r1(f, MODE1), 0x30);
}

void without_auto_increment_bytes_land_on_one_register(void**) {
  Pca9685Fake f;
  w(f, MODE1, {0x00});  // awake, AI off
  w(f, led_off_l(2), {0x10, 0x20, 0x30});
  assert_int_equal(f.reg(led_off_l(2)), 0x30);
  assert_int_equal(f.reg(led_off_h(2)), LED_FULL);  // untouched
}

void all_led_writes_reach_every_channel_and_read_back_zero(void**) {
  Pca9685Fake f;
  w(f, MODE1, {0x20});
  w(f, ALL_LED_OFF_L, {0x33, 0x01});
  for (unsigned ch = 0; ch < kChannels; ++ch) assert_int_equal(f.off_count(ch), 0x133);
  assert_int_equal(r1(f, ALL_LED_OFF_L), 0);
  w(f, ALL_LED_OFF_H, {LED_FULL});
  for (unsigned ch = 0; ch < kChannels; ++ch) assert_true(f.pulse_us(ch) == 0.0);
}

void reports_pulse_width_from_registers_and_prescale(void**) {
  Pca9685Fake f;
  w(f, MODE1, {0x30});
  w(f, PRE_SCALE, {121});
  w(f, MODE1, {0x20});
  w(f, led_on_l(0), {0x00, 0x00, 0x33, 0x01});  // 307 counts
  const double period_us = 1e6 / (25e6 / (4096.0 * 122));
  assert_near(f.pulse_us(0), 307 * period_us / 4096, 1e-9);
  w(f, led_on_l(1), {0x00, 0x0F, 0x10, 0x00});  // ON 3840, OFF 16: wraps around the period
  assert_near(f.pulse_us(1), 272 * period_us / 4096, 1e-9);
  w(f, led_on_l(2), {0x00, 0x10, 0x00, 0x00});  // full on
  assert_near(f.pulse_us(2), period_us, 1e-9);
  w(f, led_on_l(3), {0x00, 0x10, 0x00, 0x10});  // full on and full off: off wins
  assert_true(f.pulse_us(3) == 0.0);
  w(f, MODE1, {0x30});
  assert_true(f.pulse_us(0) == 0.0);  // oscillator stopped
}

void restart_bit_is_set_by_sleep_with_running_pwm_and_cleared_by_writing_one(void**) {
  ManualClock clock(0);
  Pca9685Fake f(25e6, &clock);
  w(f, MODE1, {0x20});
  w(f, led_on_l(0), {0x00, 0x00, 0x33, 0x01});
  w(f, MODE1, {0x30});
  assert_true(r1(f, MODE1) & MODE1_RESTART);
  w(f, MODE1, {0x20});
  clock.advance_ns(100'000);
  w(f, MODE1, {0xA0});
  assert_int_equal(f.early_restarts(), 1);  // 100 us < 500 us
  assert_false(r1(f, MODE1) & MODE1_RESTART);
  w(f, MODE1, {0x30});
  w(f, MODE1, {0x20});
  clock.advance_ns(500'000);
  w(f, MODE1, {0xA0});
  assert_int_equal(f.early_restarts(), 1);
  assert_int_equal(f.restarts(), 2);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(powers_on_asleep_with_all_channels_full_off),
      cmocka_unit_test(rejects_prescale_write_while_awake),
      cmocka_unit_test(prescale_is_floored_at_3),
      cmocka_unit_test(auto_increment_wraps_from_led15_off_h_to_mode1),
      cmocka_unit_test(auto_increment_wraps_from_pre_scale_to_mode1),
      cmocka_unit_test(without_auto_increment_bytes_land_on_one_register),
      cmocka_unit_test(all_led_writes_reach_every_channel_and_read_back_zero),
      cmocka_unit_test(reports_pulse_width_from_registers_and_prescale),
      cmocka_unit_test(restart_bit_is_set_by_sleep_with_running_pwm_and_cleared_by_writing_one),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
