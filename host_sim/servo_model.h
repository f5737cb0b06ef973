// Simulated hobby servos between the PCA9685 fake and MuJoCo's position actuators: pulse width ->
// setpoint through the SERVO's own calibration (which may differ from the daemon's, to simulate
// miscalibration), the servo's deadband on the setpoint, optional pulse jitter, then the servo's
// first-order response to its setpoint, which is the actuator's ctrl.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "firmware/servo_map.h"
#include "gait/robot_description.h"
#include "hal/sim/pca9685_fake.h"
#include "host_sim/mujoco_model.h"
#include "units/units.h"

namespace crawl6::host_sim {

// How one simulated servo turns a pulse into an angle:
//   angle_rad = scale * pulse_us_to_angle_rad(line, pulse_us) + offset_rad
// `line` normally equals the daemon's calibration (a perfectly calibrated servo); offset_rad and
// scale model a horn mounted off by some degrees or a servo with another gain.
struct ServoSide {
  firmware::ServoCalibration line;  // channel, direction, zero_pulse_us, us_per_rad are used
  double offset_rad = 0.0;
  double scale = 1.0;
};

struct ServoModelConfig {
  std::array<ServoSide, gait::kServoCount> servos;
  // A new pulse whose angle is within this of the present setpoint is ignored (thesis 4.2: the
  // servo's dead zone; strictly greater moves it).
  double deadband_rad = units::rad_from_deg(0.5);
  // Gaussian jitter (standard deviation, us) added to every received pulse before the deadband,
  // from a generator seeded with `seed`: same seed, same run. 0 = none.
  double pulse_noise_us = 0.0;
  std::uint64_t seed = 1;
  // Time constant (s) of the servo's response to a setpoint change: ctrl approaches the setpoint as
  // a first-order lag, updated every physics step (step()). Why: the 50 Hz PWM frame and the
  // 0.5 deg deadband hand the servo a staircase; with kp 5000 and +-4 N m every stair (0.44..0.9
  // deg) is a bang-bang jump finished in ~4 ms, whose kick lifts the 1.5 kg robot off its feet
  // and slides them (figures: docs/measurements.md). A hobby servo's position loop has a
  // closed-loop bandwidth of roughly 5-15 Hz, not hundreds; 20 ms (8 Hz) is an assumption in that
  // range, not a measurement of the BLS-H50B. kp, the force limit and the deadband are
  // untouched; 0 = the setpoint is the ctrl (every stair a full-torque jump).
  double response_time_s = 0.02;
  // Pulses outside [min, max] are not servo pulses (e.g. full on): treated like no pulses.
  double min_valid_pulse_us = 400.0;
  double max_valid_pulse_us = 2700.0;
};

// Sets a MuJoCo position actuator's stiffness: force = kp * ctrl - kp * qpos (gain kp, bias1 -kp);
// kp 0 = limp (no torque). The one place that knows the parameter layout.
void set_actuator_kp(mjModel* m, int actuator, double kp_nm_per_rad);

// Checks ranges; *why names the field, e.g. "servo 3: scale (0) must be within [0.5, 2]".
bool validate(const ServoModelConfig& config, std::string* why);

// The six servos of one robot. update() once per PWM frame (every daemon tick): reads each
// channel's pulse from the chip fake and sets the servo's setpoint; step() before every physics
// step: moves ctrl along the servo's response towards the setpoint.
//
// No valid pulse (channel full off, chip asleep) or no servo power -> the servo is LIMP: the position actuator's gain
// and bias are set to 0, so it exerts no torque and only the joint's own damping (the back-driven
// gear train, MjcfOptions::servo_damping_nm_s_per_rad) resists; ctrl is set to the present angle
// so a plot shows no phantom command. Its setpoint is forgotten: the first valid pulse afterwards
// is taken as it is (a servo that wakes up goes straight to the commanded position).
class ServoModel {
 public:
  // Reads the actuators' kp from the model (restored when a servo leaves the limp state).
  ServoModel(const ServoModelConfig& config, RobotModel& robot);

  // powered = the servo supply is on (the daemon's servo power line); unpowered servos are limp
  // whatever the chip outputs.
  void update(const hal::sim::Pca9685Fake& chip, bool powered = true);
  // One physics step of dt_s: ctrl of every powered servo moves towards its setpoint by the
  // first-order response (exactly the setpoint when response_time_s is 0).
  void step(double dt_s);

  bool limp(int servo_idx) const { return limp_[servo_idx]; }
  // The actuator's kp while powered (read from the model at construction).
  double powered_kp(int servo_idx) const { return kp_[servo_idx]; }
  // Present setpoint (rad, robot joint frame); the present angle while limp.
  double setpoint_rad(int servo_idx) const { return setpoint_rad_[servo_idx]; }
  // Where the servo's response has got to (= the actuator's ctrl).
  double response_rad(int servo_idx) const { return response_rad_[servo_idx]; }
  double last_pulse_us(int servo_idx) const { return pulse_us_[servo_idx]; }
  // Pulses that moved the setpoint / that the deadband swallowed, since construction.
  std::uint64_t accepted(int servo_idx) const { return accepted_[servo_idx]; }
  std::uint64_t ignored(int servo_idx) const { return ignored_[servo_idx]; }
  const ServoModelConfig& config() const { return config_; }

 private:
  double gaussian();
  void set_limp(int k, bool limp);

  ServoModelConfig config_;
  RobotModel& robot_;
  std::array<double, gait::kServoCount> kp_{};
  std::array<bool, gait::kServoCount> limp_{};
  std::array<bool, gait::kServoCount> known_{};
  std::array<double, gait::kServoCount> setpoint_rad_{};
  std::array<double, gait::kServoCount> response_rad_{};
  std::array<double, gait::kServoCount> pulse_us_{};
  std::array<std::uint64_t, gait::kServoCount> accepted_{};
  std::array<std::uint64_t, gait::kServoCount> ignored_{};
  std::uint64_t rng_state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace crawl6::host_sim
