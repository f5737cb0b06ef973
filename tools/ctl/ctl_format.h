// Human-readable views of the daemon's JSON replies (status, gaits, calib show) and request lines.
#pragma once

#include <array>
#include <optional>
#include <string>

namespace crawl6::ctl {

// Each throws ClientError(protocol) naming the missing or mistyped key when the JSON is not
// what control_protocol.h / calibration_store.h promise.
std::string format_status_human(const std::string& status_json);
std::string format_gaits_human(const std::string& gaits_json);
std::string format_calibration_human(const std::string& calib_json);

// commanded_deg of a status reply, servo i at [i-1].
std::array<double, 6> commanded_deg(const std::string& status_json);
// relaxed of a status reply, servo i at [i-1]; all false from a daemon without the key.
std::array<bool, 6> relaxed_servos(const std::string& status_json);

// What a shutdown reason (firmware/safety.cpp's texts) asks the operator to do, or "" for
// reasons that are not faults (SIGTERM) or unknown.
std::string fault_hint(const std::string& reason);

// One servo's calibration line from a calib show reply, for converting microseconds to degrees.
struct PulseLine {
  int direction = 1;
  double us_per_rad = 0;
};
PulseLine pulse_line(const std::string& calib_json, int servo);

// "%g"-style number for request lines: no exponent for ordinary values, no trailing zeros.
std::string format_number(double v);

// The protocol line for walk (control_protocol.h: walk GAIT [period S] [cycles N]).
std::string walk_line(const std::string& gait, std::optional<double> period_s, std::optional<unsigned> cycles);

}  // namespace crawl6::ctl
