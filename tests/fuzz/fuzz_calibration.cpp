// libFuzzer harness: calibration loader. Accepted => validate_calibrations passes, the TOML
// and JSON forms and a save/load read back equal, and no count the output stage can emit is a
// pulse outside the servo's [min_pulse_us, max_pulse_us].
#include <stdlib.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "firmware/calibration_store.h"
#include "firmware/output_stage.h"
#include "tests/firmware/core_rig.h"
#include "tests/fuzz/fuzz_check.h"

using namespace crawl6;
using namespace crawl6::firmware;

namespace {

const char* kFile = "fuzz/calibration.toml";

bool same(const ServoCalibration& a, const ServoCalibration& b) {
  return a.servo == b.servo && a.channel == b.channel && a.direction == b.direction &&
         a.zero_pulse_us == b.zero_pulse_us && a.us_per_rad == b.us_per_rad && a.min_pulse_us == b.min_pulse_us &&
         a.max_pulse_us == b.max_pulse_us && a.min_angle_rad == b.min_angle_rad && a.max_angle_rad == b.max_angle_rad;
}

bool same(const CalibrationSet& a, const CalibrationSet& b) {
  for (int i = 0; i < kCalibratedServos; ++i) {
    if (!same(a.servos[i], b.servos[i])) return false;
  }
  return true;
}

CalibrationSet from_json(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  CalibrationSet set;
  for (int i = 0; i < kCalibratedServos; ++i) {
    const nlohmann::json& s = j.at("servos").at(i);
    ServoCalibration& c = set.servos[i];
    c.servo = s.at("servo").get<int>();
    c.channel = s.at("channel").get<unsigned>();
    c.direction = s.at("direction").get<int>();
    c.zero_pulse_us = s.at("zero_pulse_us").get<double>();
    c.us_per_rad = s.at("us_per_rad").get<double>();
    c.min_pulse_us = s.at("min_pulse_us").get<double>();
    c.max_pulse_us = s.at("max_pulse_us").get<double>();
    c.min_angle_rad = s.at("min_angle_rad").get<double>();
    c.max_angle_rad = s.at("max_angle_rad").get<double>();
  }
  return set;
}

// A private directory for save_calibration, on tmpfs when there is one: every save fsyncs.
const std::string& save_dir() {
  static const std::string dir = [] {
    struct stat st;
    std::string base = ::stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) ? "/dev/shm" : "/tmp";
    if (const char* t = std::getenv("TMPDIR")) base = t;
    std::string tmpl = base + "/crawl6-fuzz-XXXXXX";
    FUZZ_CHECK(::mkdtemp(tmpl.data()) != nullptr, "mkdtemp in " + base);
    return tmpl;
  }();
  return dir;
}

// The window rounds inward with 1e-9 counts of slack for the rounding of pulse / us_per_count.
void check_pulse(const ServoCalibration& c, double pulse_us, double us_per_count, const std::string& what) {
  const double slack_us = 1e-9 * us_per_count;
  FUZZ_CHECK(pulse_us >= c.min_pulse_us - slack_us && pulse_us <= c.max_pulse_us + slack_us,
             what + ": servo " + std::to_string(c.servo) + " pulse " + std::to_string(pulse_us) + " us outside [" +
                 std::to_string(c.min_pulse_us) + ", " + std::to_string(c.max_pulse_us) + "]");
}

void check_output_stage(const CalibrationSet& set, double pwm_freq_hz) {
  test::CoreRig rig(pwm_freq_hz);
  OutputStage out(rig.driver, set.servos.data(), DeadbandConfig{});
  const double upc = out.period_us() / hal::pca9685::kCountsPerPeriod;
  for (std::size_t i = 0; i < kServos; ++i) {
    const ServoCalibration& c = set.servos[i];
    for (unsigned n = out.min_counts(i); n <= out.max_counts(i); ++n) {
      check_pulse(c, counts_to_pulse_us(static_cast<std::uint16_t>(n), out.period_us()), upc, "window count");
    }
  }
  // What reaches the chip, for angles at, inside and beyond the joint limits.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double zero_rates[kServos] = {};
  for (int k = 0; k < 9; ++k) {
    double a[kServos];
    for (std::size_t i = 0; i < kServos; ++i) {
      const ServoCalibration& c = set.servos[i];
      const double picks[9] = {c.min_angle_rad, c.max_angle_rad, 0.0, 0.5 * (c.min_angle_rad + c.max_angle_rad),
                               c.min_angle_rad - 1, c.max_angle_rad + 1, nan, 1e300, -1e300};
      a[i] = picks[(k + i) % 9];
    }
    FUZZ_CHECK(out.write(a, zero_rates, 0.02) == hal::Status::ok, "write failed");
    for (std::size_t i = 0; i < kServos; ++i) {
      const ServoCalibration& c = set.servos[i];
      if (rig.chip.full_off(c.channel)) continue;
      check_pulse(c, rig.chip.pulse_us(c.channel), upc, "emitted");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  CalibrationSet set;
  try {
    set = parse_calibration(text, kFile);
  } catch (const ConfigError& e) {
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ":", 0) == 0, std::string("unnamed: ") + e.what());
    return 0;
  }
  std::string why;
  FUZZ_CHECK(validate_calibrations(set.servos.data(), &why), why);

  const std::string toml = format_calibration(set);
  FUZZ_CHECK(same(parse_calibration(toml, kFile), set), "TOML round trip:\n" + toml);
  FUZZ_CHECK(same(from_json(calibration_json(set)), set), "JSON round trip: " + calibration_json(set));
  const std::string path = save_dir() + "/calibration.toml";
  FUZZ_CHECK(save_calibration(path, set, &why), why);
  FUZZ_CHECK(same(load_calibration(path), set), "save/load round trip");

  check_output_stage(set, 50.0);
  check_output_stage(set, 333.0);
  return 0;
}
