// Formats status/gaits/calibration JSON as aligned text; JSON shape errors name the key.
#include "tools/ctl/ctl_format.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tools/ctl/ctl_client.h"
#include "units/units.h"

namespace crawl6::ctl {

namespace {

using nlohmann::json;

using crawl6::units::kDegPerRad;

// Parses `text` and runs `f` on it; any JSON error becomes one protocol error naming `what`.
template <typename F>
auto with_json(const std::string& text, const char* what, F f) -> decltype(f(json())) {
  try {
    return f(json::parse(text));
  } catch (const json::exception& e) {
    throw ClientError(ReachError::protocol, std::string("crawl6d's ") + what + " reply is not as expected: " + e.what());
  }
}

std::string fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string signed_fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%+.*f", decimals, v);
  return buf;
}

std::string pad(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

}  // namespace

std::string format_number(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string walk_line(const std::string& gait, std::optional<double> period_s, std::optional<unsigned> cycles) {
  std::string line = "walk " + gait;
  if (period_s) line += " period " + format_number(*period_s);
  if (cycles) line += " cycles " + std::to_string(*cycles);
  return line;
}

std::array<double, 6> commanded_deg(const std::string& status_json) {
  return with_json(status_json, "status", [](const json& j) {
    return j.at("commanded_deg").get<std::array<double, 6>>();
  });
}

std::array<bool, 6> relaxed_servos(const std::string& status_json) {
  return with_json(status_json, "status", [](const json& j) {
    std::array<bool, 6> r{};
    if (j.contains("relaxed")) r = j.at("relaxed").get<std::array<bool, 6>>();  // optional
    return r;
  });
}

std::string fault_hint(const std::string& reason) {
  auto has = [&](const char* part) { return reason.find(part) != std::string::npos; };
  if (has("all-off write also failed")) {
    return "the board did not take the all-off write either: servos may still be driven, cut servo power by hand; "
           "then check the I2C wiring and the pHAT";
  }
  if (has("PCA9685 burst failed")) return "I2C writes to the servo board failed: check its wiring, address and power";
  if (has("e-stop input active")) return "the e-stop is pressed: release it";
  if (has("e-stop input unreadable")) return "the e-stop GPIO line could not be read: check [gpio.estop] in the config";
  if (has("loop deadlines")) {
    return "the control loop ran late: CPU overload or no real-time priority (journalctl -u crawl6)";
  }
  if (has("loop clock sleep failed")) return "the loop's clock failed: see journalctl -u crawl6";
  return "";
}

std::string format_status_human(const std::string& status_json) {
  return with_json(status_json, "status", [](const json& j) {
    std::ostringstream o;
    // Keys marked optional came with later daemons; older ones simply do not show them.
    const std::string state = j.at("state").get<std::string>();
    o << "state      " << state;
    const std::string stage = j.value("stage", std::string());  // optional
    if (!stage.empty() && stage != "none") o << " [" << stage << "]";
    const std::string gait = j.at("gait").get<std::string>();
    if (!gait.empty()) {
      const double period = j.at("period_s").get<double>();
      const double target = j.value("period_target_s", period);  // optional
      o << " (gait " << gait << ", period " << format_number(period) << " s";
      if (target > 0 && std::fabs(target - period) > 1e-9) o << " -> " << format_number(target) << " s";
      o << ", phase "
        << fixed(j.at("phase").get<double>(), 2) << ", cycle " << j.at("cycle").get<std::uint64_t>();
      const json& cycles = j.at("cycles_target");
      o << (cycles.is_null() ? std::string(", until stop") : " of " + std::to_string(cycles.get<std::uint64_t>()));
      const std::string next = j.value("next_gait", std::string());  // optional
      if (!next.empty()) o << ", then " << next;
      o << ")";
    }
    o << "\noutputs    " << (j.at("outputs_on").get<bool>() ? "on" : "off (servos limp)");
    if (j.value("estop_active", false)) o << "; E-STOP ACTIVE";  // optional
    std::array<bool, 6> relaxed{};
    if (j.contains("relaxed")) relaxed = j.at("relaxed").get<std::array<bool, 6>>();  // optional
    std::string limp;
    for (std::size_t i = 0; i < relaxed.size(); ++i) {
      if (relaxed[i]) limp += " s" + std::to_string(i + 1);
    }
    if (!limp.empty() && j.at("outputs_on").get<bool>()) o << "; relaxed (limp):" << limp;
    if (j.contains("bus_failures")) o << "\nbus        " << j.at("bus_failures").get<std::uint64_t>() << " failed PCA9685 bursts since start";
    o << "\ncommanded ";
    const auto deg = j.at("commanded_deg").get<std::array<double, 6>>();
    for (std::size_t i = 0; i < deg.size(); ++i) o << " s" << i + 1 << " " << signed_fixed(deg[i], 2);
    o << " deg";
    const json& loop = j.at("loop");
    o << "\nloop       " << fixed(loop.at("rate_hz").get<double>(), 1) << " Hz, period error p50 "
      << fixed(loop.at("period_error_p50_us").get<double>(), 0) << " us, p99 "
      << fixed(loop.at("period_error_p99_us").get<double>(), 0) << " us, max "
      << fixed(loop.at("period_error_max_us").get<double>(), 0) << " us; ";
    if (loop.contains("compute_p50_us")) {  // optional
      o << "tick body p50 " << fixed(loop.at("compute_p50_us").get<double>(), 0) << " us, p99 "
        << fixed(loop.at("compute_p99_us").get<double>(), 0) << " us, max "
        << fixed(loop.at("compute_max_us").get<double>(), 0) << " us; ";
    }
    o
      << loop.at("ticks").get<std::uint64_t>() << " ticks, " << loop.at("overruns").get<std::uint64_t>()
      << " overruns";
    const auto faults = j.at("faults").get<std::vector<std::string>>();
    o << "\nfaults     " << (faults.empty() ? "none" : std::to_string(faults.size()) + " since start (oldest first)");
    for (const std::string& f : faults) o << "\n  - " << f;
    const std::string reason = j.at("shutdown_reason").get<std::string>();
    if (!reason.empty()) {
      o << "\nshutdown   " << reason << " -- every output is off";
      const std::string hint = fault_hint(reason);
      if (!hint.empty()) o << "\n  fix      " << hint;
      o << "\n  then     `crawl6ctl reset` (or `off`) clears it, `crawl6ctl stand` powers the servos again";
    }
    o << "\n";
    return o.str();
  });
}

std::string format_gaits_human(const std::string& gaits_json) {
  return with_json(gaits_json, "gaits", [](const json& j) {
    std::ostringstream o;
    const json& gaits = j.at("gaits");
    if (gaits.empty()) return std::string("no gaits compiled in\n");
    o << pad("NAME", 16) << pad("PERIOD s (min..max)", 22) << "DESCRIPTION\n";
    for (const json& g : gaits) {
      const std::string period = format_number(g.at("default_period_s").get<double>()) + " (" +
                                 format_number(g.at("min_period_s").get<double>()) + ".." +
                                 format_number(g.at("max_period_s").get<double>()) + ")";
      o << pad(g.at("name").get<std::string>(), 16) << pad(period, 22) << g.at("description").get<std::string>()
        << "\n";
    }
    return o.str();
  });
}

std::string format_calibration_human(const std::string& calib_json) {
  return with_json(calib_json, "calib show", [](const json& j) {
    std::ostringstream o;
    o << "SERVO CH DIR ZERO_us  us/rad  PULSE_us     JOINT_deg\n";
    for (const json& s : j.at("servos")) {
      const std::string pulses = fixed(s.at("min_pulse_us").get<double>(), 0) + ".." +
                                 fixed(s.at("max_pulse_us").get<double>(), 0);
      const std::string joints = fixed(s.at("min_angle_rad").get<double>() * kDegPerRad, 1) + ".." +
                                 fixed(s.at("max_angle_rad").get<double>() * kDegPerRad, 1);
      o << pad(std::to_string(s.at("servo").get<int>()), 6) << pad(std::to_string(s.at("channel").get<int>()), 3)
        << pad(s.at("direction").get<int>() > 0 ? "+1" : "-1", 4) << pad(fixed(s.at("zero_pulse_us").get<double>(), 1), 9)
        << pad(fixed(s.at("us_per_rad").get<double>(), 1), 8) << pad(pulses, 13) << joints << "\n";
    }
    return o.str();
  });
}

PulseLine pulse_line(const std::string& calib_json, int servo) {
  return with_json(calib_json, "calib show", [servo](const json& j) {
    for (const json& s : j.at("servos")) {
      if (s.at("servo").get<int>() != servo) continue;
      PulseLine p;
      p.direction = s.at("direction").get<int>();
      p.us_per_rad = s.at("us_per_rad").get<double>();
      if (!(p.us_per_rad > 0) || (p.direction != 1 && p.direction != -1)) {
        throw ClientError(ReachError::protocol, "crawl6d's calibration of servo " + std::to_string(servo) +
                                                    " has no usable us_per_rad/direction");
      }
      return p;
    }
    throw ClientError(ReachError::protocol, "crawl6d's calib show reply has no servo " + std::to_string(servo));
  });
}

}  // namespace crawl6::ctl
