// Perturbation distributions of a Monte-Carlo campaign (a TOML file) and one run's draw from them:
// servo calibration offsets, friction, pulse jitter, servo lag, deadband, link-length and base
// mass/CoM errors, floor tilt. A draw depends only on (campaign seed, gait, run index), through a
// counter-based generator, so a run's perturbation never depends on which rank ran it or when.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "gait/robot_description.h"
#include "host_sim/simulation.h"

namespace crawl6::host_sim::campaign {

// A uniform distribution on [lo, hi]; lo == hi is a fixed value.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  double at(double u01) const { return lo + u01 * (hi - lo); }
};

// One entry of the file: key, unit, nominal value (the key's default), allowed values.
struct KeySpec {
  const char* key;
  const char* meaning;
  double nominal;
  double min;
  double max;
};

// Every key of a perturbation file, in file order (the documentation and the error messages use it).
inline constexpr std::array<KeySpec, 9> kKeys{{
    {"servo_offset_deg", "servo-side horn offset of each servo (drawn per servo), deg", 0.0, -10.0, 10.0},
    {"friction", "foot-floor sliding friction", 0.3, 0.05, 2.0},
    {"pulse_jitter_us", "standard deviation of the pulse-width jitter the servos see, us", 0.0, 0.0, 20.0},
    {"servo_lag_ms", "servo response time constant, ms", 20.0, 0.0, 200.0},
    {"deadband_deg", "the servos' own dead zone, deg (the daemon keeps its configured 0.5)", 0.5, 0.0, 5.0},
    {"link_length_mm", "length error of each bar pair and top bar (drawn per pair), mm", 0.0, -3.0, 3.0},
    {"base_com_offset_mm", "base CoM offset along B's x, y and z (drawn per axis), mm", 0.0, -30.0, 30.0},
    {"base_mass_pct", "base mass error, % of the description's", 0.0, -50.0, 50.0},
    {"floor_tilt_deg", "floor tilt magnitude (direction uniform over 360 deg), deg", 0.0, 0.0, 45.0},
}};

// The distributions of one file, indexed like kKeys.
struct PerturbationSpec {
  std::string source;  // file name (or "" for the built-in nominal)
  std::array<Range, kKeys.size()> ranges;
  PerturbationSpec();  // every key at its nominal value
  const Range& range(const char* key) const;
  // "servo_offset_deg=[-1.5,1.5];friction=0.3;..." with every key: two specs draw the same runs
  // iff their canonical strings are equal (the campaign checkpoint compares it).
  std::string canonical() const;
};

// Bad file or value: the message names the file, the key, the value and the allowed range.
struct PerturbationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

PerturbationSpec parse_perturbation(const std::string& toml_text, const std::string& source);
PerturbationSpec load_perturbation(const std::string& path);

// Counter-based generator: the stream of run `index` of `gait` in the campaign seeded `seed`.
// splitmix64's finaliser of the combined key and a counter, so draw i of a run is a pure function.
class RunStream {
 public:
  RunStream(std::uint64_t campaign_seed, const std::string& gait, std::uint64_t index);
  std::uint64_t key() const { return key_; }
  std::uint64_t next_u64();
  double next_u01();  // [0, 1)

 private:
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

std::uint64_t splitmix64_mix(std::uint64_t z);

// Per leg: length errors of the a pair, the b pair (both bars of a parallelogram pair the same, so
// the rods stay vertical and the translating-rod model stays exact) and the top bar.
inline constexpr int kLinkErrors = 3 * gait::kLegCount;

struct Perturbation {
  std::uint64_t key = 0;
  std::array<double, gait::kServoCount> servo_offset_deg{};
  double friction = 0.3;
  double pulse_jitter_us = 0.0;
  double servo_lag_ms = 20.0;
  double deadband_deg = 0.5;
  std::array<double, kLinkErrors> link_length_mm{};
  std::array<double, 3> base_com_offset_mm{};
  double base_mass_pct = 0.0;
  double floor_tilt_deg = 0.0;
  double floor_tilt_azimuth_deg = 0.0;
  std::uint64_t jitter_seed = 1;
};

// Draws every slot in a fixed order whatever the ranges (a fixed key still consumes its draws),
// so changing one key's range never changes another key's values.
Perturbation draw(const PerturbationSpec& spec, std::uint64_t campaign_seed, const std::string& gait,
                  std::uint64_t index);

// The draw applied to a simulation config built for `nominal` (default_simulation_config): servo
// offsets, friction, jitter (seeded by the draw), lag and the servos' deadband on the servo side;
// link, mass and CoM errors in config->physics_robot (left empty when they are all zero, so a
// nominal draw is exactly the nominal simulation); the floor tilt.
void apply(const Perturbation& p, const gait::RobotDescription& nominal, SimulationConfig* config);

}  // namespace crawl6::host_sim::campaign
