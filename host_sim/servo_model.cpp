// Simulated servos: pulse -> servo-side calibration -> deadband -> first-order response -> position
// actuator (or limp).
#include "host_sim/servo_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "units/units.h"

namespace crawl6::host_sim {
namespace {

using crawl6::units::kPi;

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

}  // namespace

bool validate(const ServoModelConfig& c, std::string* why) {
  for (int k = 0; k < gait::kServoCount; ++k) {
    const ServoSide& s = c.servos[k];
    std::ostringstream os;
    os << "servo " << k + 1 << ": ";
    if (s.line.channel >= hal::pca9685::kChannels) {
      os << "channel (" << s.line.channel << ") must be within [0, 15]";
      return fail(why, os.str());
    }
    if (!(std::abs(s.line.us_per_rad) > 1.0)) {
      os << "us_per_rad (" << s.line.us_per_rad << ") must have magnitude > 1";
      return fail(why, os.str());
    }
    if (s.line.direction != 1 && s.line.direction != -1) {
      os << "direction (" << s.line.direction << ") must be +1 or -1";
      return fail(why, os.str());
    }
    if (!(s.scale >= 0.5 && s.scale <= 2.0)) {
      os << "scale (" << s.scale << ") must be within [0.5, 2]";
      return fail(why, os.str());
    }
    if (!(std::abs(s.offset_rad) <= 0.5)) {
      os << "offset_rad (" << s.offset_rad << ") must be within [-0.5, 0.5] (about +-28.6 deg)";
      return fail(why, os.str());
    }
  }
  if (!(c.deadband_rad >= 0.0 && c.deadband_rad <= 0.1)) {
    return fail(why, "deadband_rad (" + std::to_string(c.deadband_rad) + ") must be within [0, 0.1]");
  }
  if (!(c.pulse_noise_us >= 0.0 && c.pulse_noise_us <= 100.0)) {
    return fail(why, "pulse_noise_us (" + std::to_string(c.pulse_noise_us) + ") must be within [0, 100]");
  }
  if (!(c.response_time_s >= 0.0 && c.response_time_s <= 0.2)) {
    return fail(why, "response_time_s (" + std::to_string(c.response_time_s) + ") must be within [0, 0.2]");
  }
  if (!(c.min_valid_pulse_us > 0.0 && c.min_valid_pulse_us < c.max_valid_pulse_us)) {
    return fail(why, "min_valid_pulse_us must be > 0 and < max_valid_pulse_us");
  }
  return true;
}

ServoModel::ServoModel(const ServoModelConfig& config, RobotModel& robot)
    : config_(config), robot_(robot), rng_state_(config.seed) {
  std::string why;
  if (!validate(config_, &why)) throw std::invalid_argument("servo model: " + why);
  const mjModel* m = robot_.model();
  for (int k = 0; k < gait::kServoCount; ++k) {
    kp_[k] = m->actuator_gainprm[robot_.index().actuator[k] * mjNGAIN];
    setpoint_rad_[k] = robot_.data()->ctrl[robot_.index().actuator[k]];
    response_rad_[k] = setpoint_rad_[k];
  }
}

// splitmix64 + Box-Muller written out: std::normal_distribution is implementation-defined, and
// the outputs must be the same bit for bit wherever the simulation is built.
double ServoModel::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  auto next = [this]() {
    std::uint64_t z = (rng_state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
  };
  const double u1 = next(), u2 = next();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * kPi * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * kPi * u2);
}

void set_actuator_kp(mjModel* m, int actuator, double kp_nm_per_rad) {
  m->actuator_gainprm[actuator * mjNGAIN] = kp_nm_per_rad;
  m->actuator_biasprm[actuator * mjNBIAS + 1] = -kp_nm_per_rad;
}

void ServoModel::set_limp(int k, bool limp) {
  set_actuator_kp(robot_.model(), robot_.index().actuator[k], limp ? 0.0 : kp_[k]);
  limp_[k] = limp;
}

void ServoModel::update(const hal::sim::Pca9685Fake& chip, bool powered) {
  mjData* d = robot_.data();
  for (int k = 0; k < gait::kServoCount; ++k) {
    const ServoSide& s = config_.servos[k];
    double pulse_us = chip.pulse_us(s.line.channel);
    const bool valid = powered && pulse_us >= config_.min_valid_pulse_us && pulse_us <= config_.max_valid_pulse_us;
    if (valid && config_.pulse_noise_us > 0.0) pulse_us += config_.pulse_noise_us * gaussian();
    pulse_us_[k] = valid ? pulse_us : 0.0;
    const int a = robot_.index().actuator[k];
    if (!valid) {
      if (!limp_[k]) set_limp(k, true);
      known_[k] = false;
      setpoint_rad_[k] = robot_.servo_angle_rad(k);
      response_rad_[k] = setpoint_rad_[k];
      d->ctrl[a] = setpoint_rad_[k];
      continue;
    }
    if (limp_[k]) set_limp(k, false);
    const double angle_rad = s.scale * firmware::pulse_us_to_angle_rad(s.line, pulse_us) + s.offset_rad;
    if (!known_[k] || std::abs(angle_rad - setpoint_rad_[k]) > config_.deadband_rad) {
      setpoint_rad_[k] = angle_rad;
      known_[k] = true;
      ++accepted_[k];
    } else {
      ++ignored_[k];
    }
    if (config_.response_time_s == 0.0) response_rad_[k] = setpoint_rad_[k];
    d->ctrl[a] = response_rad_[k];
  }
}

void ServoModel::step(double dt_s) {
  // Explicit first-order lag; dt / tau is clamped at 1 so a step longer than the time constant
  // lands on the setpoint instead of overshooting it.
  const double alpha = config_.response_time_s > 0.0 ? std::min(1.0, dt_s / config_.response_time_s) : 1.0;
  mjData* d = robot_.data();
  for (int k = 0; k < gait::kServoCount; ++k) {
    if (limp_[k]) continue;  // ctrl follows the present angle (update())
    response_rad_[k] += alpha * (setpoint_rad_[k] - response_rad_[k]);
    d->ctrl[robot_.index().actuator[k]] = response_rad_[k];
  }
}

}  // namespace crawl6::host_sim
