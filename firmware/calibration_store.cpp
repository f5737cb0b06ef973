// Calibration TOML: per-key range checks here, cross-field checks by servo_map's validate().
#include "firmware/calibration_store.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "firmware/config_fields.h"

namespace crawl6::firmware {

namespace {

using config_fields::format_round_trip;
using config_fields::Section;

// Keys are checked for presence and type here; ranges and consistency (min < max, zero inside
// the pulse range) by servo_map's validate(), so the loader and the output stage never disagree.
ServoCalibration read_servo(Section s) {
  ServoCalibration c;
  c.servo = static_cast<int>(s.required_integer("servo", 1, kCalibratedServos));
  c.channel = static_cast<unsigned>(s.required_integer("channel", 0, 15));
  c.direction = static_cast<int>(s.required_integer("direction", -1, 1));
  if (c.direction == 0) s.fail("direction", "0 is not allowed (must be +1 or -1)");
  c.zero_pulse_us = s.required_finite("zero_pulse_us");
  c.us_per_rad = s.required_finite("us_per_rad");
  c.min_pulse_us = s.required_finite("min_pulse_us");
  c.max_pulse_us = s.required_finite("max_pulse_us");
  c.min_angle_rad = s.required_finite("min_angle_rad");
  c.max_angle_rad = s.required_finite("max_angle_rad");
  s.finish();
  return c;
}

std::string errno_text(const char* step, const std::string& path) {
  return std::string(step) + " " + path + ": " + std::strerror(errno);
}

// write(2) until done; short writes happen on full disks before ENOSPC.
bool write_all(int fd, const std::string& data) {
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = EIO;
      return false;
    }
    off += static_cast<std::size_t>(n);
  }
  return true;
}

// Directory and file name of path ("calibration.toml" -> ".", "calibration.toml").
void split_path(const std::string& path, std::string* dir, std::string* name) {
  const std::size_t slash = path.rfind('/');
  *dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  *name = slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string temp_prefix(const std::string& name) { return "." + name + ".tmp-"; }

// A process with that pid exists (EPERM: it does, owned by someone else).
bool process_alive(long pid) { return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

}  // namespace

std::vector<std::string> remove_stale_temp_files(const std::string& path, std::string* why) {
  std::string dir, name;
  split_path(path, &dir, &name);
  const std::string prefix = temp_prefix(name);
  std::vector<std::string> removed;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) {
    if (why) *why = errno_text("cannot list", dir);
    return removed;
  }
  // readdir64: a 32-bit readdir fails (EOVERFLOW) on ext4's 64-bit directory offsets.
  for (;;) {
    errno = 0;
    const struct dirent64* e = ::readdir64(d);
    if (e == nullptr) {
      if (errno != 0 && why && why->empty()) *why = errno_text("cannot list", dir);
      break;
    }
    const std::string entry = e->d_name;
    if (entry.rfind(prefix, 0) != 0) continue;
    const std::string digits = entry.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid == static_cast<long>(::getpid()) || process_alive(pid)) continue;  // a save may be under way
    const std::string stale = dir + "/" + entry;
    if (::unlink(stale.c_str()) == 0) {
      removed.push_back(stale);
    } else if (errno != ENOENT && why && why->empty()) {
      *why = errno_text("cannot remove", stale);
    }
  }
  ::closedir(d);
  return removed;
}

CalibrationSet default_calibration() {
  // Joint limits of gait/robots/reference.json (servos 5, 6 are the upper pair, biased down);
  // a 900..2100 us window keeps an uncalibrated horn well clear of its end stops.
  constexpr double kLimitsRad[kCalibratedServos][2] = {{-0.523599, 0.523599}, {-0.523599, 0.523599},
                                                       {-0.523599, 0.523599}, {-0.523599, 0.523599},
                                                       {-0.785398, 0.261799}, {-0.785398, 0.261799}};
  CalibrationSet set;
  for (int i = 0; i < kCalibratedServos; ++i) {
    ServoCalibration& c = set.servos[i];
    c.servo = i + 1;
    c.channel = static_cast<unsigned>(i);
    c.direction = 1;
    c.zero_pulse_us = 1500;
    c.us_per_rad = 636.62;
    c.min_pulse_us = 900;
    c.max_pulse_us = 2100;
    c.min_angle_rad = kLimitsRad[i][0];
    c.max_angle_rad = kLimitsRad[i][1];
  }
  return set;
}

bool validate_heading_trim(double deg, std::string* why) {
  if (std::isfinite(deg) && std::fabs(deg) <= kMaxHeadingTrimDegPerCycle) return true;
  if (why) {
    *why = "heading_trim_deg_per_cycle: " + config_fields::format_number(deg) + " is outside [" +
           config_fields::format_number(-kMaxHeadingTrimDegPerCycle) + ", " +
           config_fields::format_number(kMaxHeadingTrimDegPerCycle) + "] deg per cycle";
  }
  return false;
}

CalibrationSet parse_calibration(const std::string& text, const std::string& file) {
  const toml::table doc = config_fields::parse_document(text, file);
  Section root(&doc, file, "");
  const double trim_deg =
      root.number("heading_trim_deg_per_cycle", -kMaxHeadingTrimDegPerCycle, kMaxHeadingTrimDegPerCycle, 0.0);
  const toml::node* list = root.raw("servo");
  if (!list) root.fail("servo", "missing: need one [[servo]] table for each servo 1..6");
  const toml::array* arr = list->as_array();
  if (!arr || !arr->is_array_of_tables()) root.fail("servo", "must be an array of tables ([[servo]])");
  if (arr->size() != static_cast<std::size_t>(kCalibratedServos)) {
    root.fail("servo", "has " + std::to_string(arr->size()) + " tables, need exactly " +
                           std::to_string(kCalibratedServos) + " (servos 1..6)");
  }
  root.finish();

  CalibrationSet set;
  set.heading_trim_deg_per_cycle = trim_deg;
  std::array<bool, kCalibratedServos> seen{};
  std::array<int, 16> channel_owner{};
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const std::string prefix = "servo[" + std::to_string(i) + "].";
    Section s(arr->get(i)->as_table(), file, prefix);
    const ServoCalibration c = read_servo(s);
    if (seen[c.servo - 1]) s.fail("servo", std::to_string(c.servo) + " appears twice");
    if (channel_owner[c.channel] != 0) {
      s.fail("channel", std::to_string(c.channel) + " is already used by servo " +
                            std::to_string(channel_owner[c.channel]));
    }
    std::string why;
    if (!validate(c, &why)) throw ConfigError(file + ": " + why);
    seen[c.servo - 1] = true;
    channel_owner[c.channel] = c.servo;
    set.servos[c.servo - 1] = c;
  }
  return set;
}

CalibrationSet load_calibration(const std::string& path) {
  return parse_calibration(config_fields::read_file(path), path);
}

std::string format_calibration(const CalibrationSet& set) {
  std::ostringstream o;
  o << "# crawl6 servo calibration, written by crawl6d (`calib save`), one table per servo.\n"
    << "\n# rotation per cycle a straight drive adds to cancel this robot's drift (deg, anticlockwise +)\n"
    << "heading_trim_deg_per_cycle = " << format_round_trip(set.heading_trim_deg_per_cycle) << "\n";
  for (const ServoCalibration& c : set.servos) {
    o << "\n[[servo]]\n"
      << "servo = " << c.servo << "\n"
      << "channel = " << c.channel << "\n"
      << "direction = " << c.direction << "\n"
      << "zero_pulse_us = " << format_round_trip(c.zero_pulse_us) << "\n"
      << "us_per_rad = " << format_round_trip(c.us_per_rad) << "\n"
      << "min_pulse_us = " << format_round_trip(c.min_pulse_us) << "\n"
      << "max_pulse_us = " << format_round_trip(c.max_pulse_us) << "\n"
      << "min_angle_rad = " << format_round_trip(c.min_angle_rad) << "\n"
      << "max_angle_rad = " << format_round_trip(c.max_angle_rad) << "\n";
  }
  return o.str();
}

std::string calibration_json(const CalibrationSet& set) {
  nlohmann::json arr = nlohmann::json::array();
  for (const ServoCalibration& c : set.servos) {
    arr.push_back({{"servo", c.servo},
                   {"channel", c.channel},
                   {"direction", c.direction},
                   {"zero_pulse_us", c.zero_pulse_us},
                   {"us_per_rad", c.us_per_rad},
                   {"min_pulse_us", c.min_pulse_us},
                   {"max_pulse_us", c.max_pulse_us},
                   {"min_angle_rad", c.min_angle_rad},
                   {"max_angle_rad", c.max_angle_rad}});
  }
  return nlohmann::json{{"servos", arr}, {"heading_trim_deg_per_cycle", set.heading_trim_deg_per_cycle}}.dump();
}

bool save_calibration(const std::string& path, const CalibrationSet& set, std::string* why) {
  const std::string text = format_calibration(set);
  // Parse what we are about to write: a bad set (or a formatter bug) must never reach the disk.
  try {
    parse_calibration(text, path);
  } catch (const ConfigError& e) {
    *why = std::string("refusing to save invalid calibration: ") + e.what();
    return false;
  }

  std::string dir, name;
  split_path(path, &dir, &name);
  // Temp files of a save killed half-way would pile up beside the calibration otherwise.
  remove_stale_temp_files(path, nullptr);
  const std::string tmp = dir + "/" + temp_prefix(name) + std::to_string(::getpid());

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    *why = errno_text("cannot create", tmp);
    return false;
  }
  auto abandon = [&](const char* step, const std::string& what) {
    *why = errno_text(step, what);
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    return false;
  };
  if (!write_all(fd, text)) return abandon("cannot write", tmp);
  if (::fsync(fd) != 0) return abandon("cannot fsync", tmp);
  if (::close(fd) != 0) {
    *why = errno_text("cannot close", tmp);
    ::unlink(tmp.c_str());
    return false;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    *why = errno_text("cannot rename", tmp + " to " + path);
    ::unlink(tmp.c_str());
    return false;
  }
  // The rename is only durable once the directory entry is on disk.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) {
    *why = errno_text("saved, but cannot open directory for fsync", dir);
    return false;
  }
  const bool dir_ok = ::fsync(dfd) == 0;
  if (!dir_ok) *why = errno_text("saved, but cannot fsync directory", dir);
  ::close(dfd);
  return dir_ok;
}

}  // namespace crawl6::firmware
