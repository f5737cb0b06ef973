// Perturbation file parsing (toml++), counter-based draws and their application to a simulation.
#include "host_sim/campaign/perturbation.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "units/units.h"

namespace crawl6::host_sim::campaign {
namespace {

// Shortest text that reads back as the same double (0.2, not 0.20000000000000001).
std::string num(double v) {
  for (int precision = 6; precision <= 17; ++precision) {
    std::ostringstream os;
    os.precision(precision);
    os << v;
    if (std::stod(os.str()) == v) return os.str();
  }
  return std::to_string(v);
}

std::size_t key_index(const std::string& key) {
  for (std::size_t i = 0; i < kKeys.size(); ++i) {
    if (key == kKeys[i].key) return i;
  }
  return kKeys.size();
}

std::string allowed(const KeySpec& k) {
  return "allowed: a number or [lo, hi] with lo <= hi, each within [" + num(k.min) + ", " + num(k.max) + "]";
}

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& what) {
  throw PerturbationError(source + ": " + key + ": " + what);
}

double number_of(const toml::node& n, const std::string& source, const KeySpec& k, const std::string& shown) {
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n.as_floating_point()) return f->get();
  fail(source, k.key, "value " + shown + " is not a number; " + allowed(k));
}

// The value as the file wrote it, near enough: numbers shortest, strings quoted, arrays [a, b].
std::string shown(const toml::node& n) {
  if (const auto* arr = n.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < arr->size(); ++i) out += (i ? ", " : "") + shown(*arr->get(i));
    return out + "]";
  }
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* f = n.as_floating_point()) return num(f->get());
  if (const auto* str = n.as_string()) return "\"" + str->get() + "\"";
  std::ostringstream os;
  n.visit([&os](const auto& v) { os << v; });
  return os.str();
}

}  // namespace

PerturbationSpec::PerturbationSpec() {
  for (std::size_t i = 0; i < kKeys.size(); ++i) ranges[i] = {kKeys[i].nominal, kKeys[i].nominal};
}

const Range& PerturbationSpec::range(const char* key) const {
  const std::size_t i = key_index(key);
  if (i == kKeys.size()) throw std::logic_error(std::string("no perturbation key ") + key);
  return ranges[i];
}

std::string PerturbationSpec::canonical() const {
  std::string out;
  for (std::size_t i = 0; i < kKeys.size(); ++i) {
    if (i) out += ';';
    out += kKeys[i].key;
    out += '=';
    out += ranges[i].lo == ranges[i].hi ? num(ranges[i].lo) : "[" + num(ranges[i].lo) + "," + num(ranges[i].hi) + "]";
  }
  return out;
}

PerturbationSpec parse_perturbation(const std::string& text, const std::string& source) {
  toml::table doc;
  try {
    doc = toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw PerturbationError(os.str());
  }
  PerturbationSpec spec;
  spec.source = source;
  for (const auto& [key_view, node] : doc) {
    const std::string key(key_view.str());
    const std::size_t i = key_index(key);
    if (i == kKeys.size()) {
      std::string known;
      for (const KeySpec& k : kKeys) known += std::string(known.empty() ? "" : ", ") + k.key;
      fail(source, key, "unknown key (known: " + known + ")");
    }
    const KeySpec& k = kKeys[i];
    Range r;
    const std::string value = shown(node);
    if (const auto* arr = node.as_array()) {
      if (arr->size() != 2) fail(source, key, "value " + value + " has " + std::to_string(arr->size()) + " elements; " + allowed(k));
      r.lo = number_of(*arr->get(0), source, k, value);
      r.hi = number_of(*arr->get(1), source, k, value);
    } else {
      r.lo = r.hi = number_of(node, source, k, value);
    }
    if (!(r.lo <= r.hi)) fail(source, key, "value " + value + ": lo > hi; " + allowed(k));
    if (!(r.lo >= k.min && r.hi <= k.max)) fail(source, key, "value " + value + " is out of range; " + allowed(k));
    spec.ranges[i] = r;
  }
  return spec;
}

PerturbationSpec load_perturbation(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PerturbationError(path + ": cannot read the perturbation file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_perturbation(text.str(), path);
}

std::uint64_t splitmix64_mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

RunStream::RunStream(std::uint64_t campaign_seed, const std::string& gait, std::uint64_t index) {
  // FNV-1a of the gait name: the key is the same wherever (and in whichever order) the run happens.
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : gait) h = (h ^ c) * 0x100000001b3ull;
  key_ = splitmix64_mix(splitmix64_mix(splitmix64_mix(campaign_seed) ^ h) ^ index);
}

std::uint64_t RunStream::next_u64() { return splitmix64_mix(key_ + 0x9E3779B97F4A7C15ull * ++counter_); }

double RunStream::next_u01() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

Perturbation draw(const PerturbationSpec& spec, std::uint64_t campaign_seed, const std::string& gait,
                  std::uint64_t index) {
  RunStream rs(campaign_seed, gait, index);
  Perturbation p;
  p.key = rs.key();
  for (double& v : p.servo_offset_deg) v = spec.range("servo_offset_deg").at(rs.next_u01());
  p.friction = spec.range("friction").at(rs.next_u01());
  p.pulse_jitter_us = spec.range("pulse_jitter_us").at(rs.next_u01());
  p.servo_lag_ms = spec.range("servo_lag_ms").at(rs.next_u01());
  p.deadband_deg = spec.range("deadband_deg").at(rs.next_u01());
  for (double& v : p.link_length_mm) v = spec.range("link_length_mm").at(rs.next_u01());
  for (double& v : p.base_com_offset_mm) v = spec.range("base_com_offset_mm").at(rs.next_u01());
  p.base_mass_pct = spec.range("base_mass_pct").at(rs.next_u01());
  p.floor_tilt_deg = spec.range("floor_tilt_deg").at(rs.next_u01());
  p.floor_tilt_azimuth_deg = 360.0 * rs.next_u01();
  p.jitter_seed = rs.next_u64() | 1;
  return p;
}

void apply(const Perturbation& p, const gait::RobotDescription& nominal, SimulationConfig* c) {
  for (int k = 0; k < gait::kServoCount; ++k) c->servos.servos[k].offset_rad = units::rad_from_deg(p.servo_offset_deg[k]);
  c->mjcf.floor_friction = p.friction;
  c->servos.pulse_noise_us = p.pulse_jitter_us;
  c->servos.seed = p.jitter_seed;
  c->servos.response_time_s = p.servo_lag_ms * 1e-3;
  c->servos.deadband_rad = units::rad_from_deg(p.deadband_deg);
  c->floor_tilt_rad = units::rad_from_deg(p.floor_tilt_deg);
  c->floor_tilt_azimuth_rad = units::rad_from_deg(p.floor_tilt_azimuth_deg);
  bool body_changed = p.base_mass_pct != 0.0;
  for (double v : p.link_length_mm) body_changed = body_changed || v != 0.0;
  for (double v : p.base_com_offset_mm) body_changed = body_changed || v != 0.0;
  if (!body_changed) {
    c->physics_robot.reset();
    return;
  }
  gait::RobotDescription phys = nominal;
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    auto& links = phys.legs[leg].links;
    links[gait::kAUpper].length_m += 1e-3 * p.link_length_mm[3 * leg];
    links[gait::kALower].length_m += 1e-3 * p.link_length_mm[3 * leg];
    links[gait::kBUpper].length_m += 1e-3 * p.link_length_mm[3 * leg + 1];
    links[gait::kBLower].length_m += 1e-3 * p.link_length_mm[3 * leg + 1];
    links[gait::kTop].length_m += 1e-3 * p.link_length_mm[3 * leg + 2];
  }
  for (int i = 0; i < 3; ++i) phys.base.com_m[i] += 1e-3 * p.base_com_offset_mm[i];
  phys.base.mass_kg *= 1.0 + 0.01 * p.base_mass_pct;
  phys.base.inertia_diag_kg_m2 *= 1.0 + 0.01 * p.base_mass_pct;  // same shape, heavier parts
  phys.source = nominal.source + " (perturbed for the physics)";
  c->physics_robot = phys;
}

}  // namespace crawl6::host_sim::campaign
