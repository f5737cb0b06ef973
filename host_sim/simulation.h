// Lockstep hardware-in-the-loop simulation: the daemon's real-time core (RtCore + PCA9685 driver
// over the simulated I2C bus and the register-level chip fake) drives simulated servos on a MuJoCo
// robot. Simulated time only: each loop tick the daemon computes and writes one burst, then the
// manual clock's sleep steps physics over the tick period (20 ms = 200 steps at 50 Hz, 1e-4 s).
// Same config, same commands -> the same samples bit for bit, at any speed-up.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "firmware/loop.h"
#include "firmware/rt_core.h"
#include "firmware/servo_map.h"
#include "gait/kinematics.h"
#include "gait/mjcf/mjcf.h"
#include "hal/pca9685.h"
#include "hal/sim/manual_clock.h"
#include "hal/sim/pca9685_fake.h"
#include "hal/sim/sim_gpio.h"
#include "hal/sim/sim_i2c_bus.h"
#include "host_sim/mujoco_model.h"
#include "host_sim/servo_model.h"
#include "tables/gait_table.h"
#include "units/units.h"

namespace crawl6::host_sim {

struct SimulationConfig {
  // The robot the daemon, its tables and its kinematics were built for (must match the tables).
  gait::RobotDescription robot;
  // The robot the physics simulates, when it differs from `robot` (e.g. a Monte-Carlo campaign's
  // link-length, mass and CoM errors: the daemon keeps its nominal tables and kinematics while the
  // MuJoCo model is built from this one). Empty = `robot`. When set, the base starts at the height
  // that puts the lowest foot of its standing placement on the floor (its feet need not be planar).
  std::optional<gait::RobotDescription> physics_robot;
  gait::mjcf::MjcfOptions mjcf;  // timestep, friction, kp, force limit, ... (free base, floor)
  // The daemon's calibration (what crawl6d would load); default: the shipped default calibration.
  std::array<firmware::ServoCalibration, gait::kServoCount> daemon_calibration;
  // The servos' own behaviour; default_simulation_config() makes its lines equal to the daemon's.
  ServoModelConfig servos;
  firmware::CoreConfig core;
  double loop_rate_hz = 50.0;
  double pwm_freq_hz = 50.0;
  // Pace ticks to the wall clock (1 s simulated per 1 s real). Changes nothing but the speed.
  bool realtime = false;
  // The servo supply is switched by the daemon's servo power line (SafetyLines::servo_power, on
  // while outputs are live): no power -> servos limp. false: servos always powered, so after a bus
  // fault the chip's last pulses keep them holding (a pHAT without a power switch).
  bool servo_power_switch = true;
  // Floor tilt: gravity turned by floor_tilt_rad away from -z, its horizontal part pointing to the
  // world azimuth floor_tilt_azimuth_rad (= the downhill direction of a floor tilted that much; the
  // floor stays the plane z = 0, so heights and contacts keep their meaning).
  double floor_tilt_rad = 0.0;
  double floor_tilt_azimuth_rad = 0.0;
  // Fall test (Sample::tilt_excess_rad, body_clearance_m): the base turned further than this from
  // the attitude the gait plans (the commanded angles' forward kinematics standing on the feet the
  // plan has down), or a part of the body other than a foot within body_contact_clearance_m of the
  // floor. 25 deg: nominal walks deviate from the plan by up to ~14 deg and realistic.toml runs by
  // up to ~19 deg without falling, when the robot stands on the other "bottom" triangle of the
  // commanded stance (the lifted foot's diagonal rises instead of it: Summary's unplanned lifts and
  // tipping count that); tipping over the support needs ~36 deg, and a robot that falls over goes
  // far beyond (docs/measurements.md).
  double fall_tilt_excess_rad = units::rad_from_deg(25.0);
  // Body-floor contact: a servo axis point on the base or a bar's pin (the MuJoCo model's non-foot
  // sites) closer to the floor than this. The model has no colliding body geoms (only the feet
  // collide), so this is a geometric test; 5 mm covers the pins' and servo cases' half thickness.
  double body_contact_clearance_m = 0.005;
  double contact_force_n = 0.1;  // a foot with more floor normal force than this touches
  // A foot is DOWN (support polygon, feet_down) when it touches or its sphere is within this of the
  // floor. The servos' 0.5 deg deadband and the 0.44 deg PWM count at 50 Hz leave a resting stance
  // up to a few mm off planar (docs/measurements.md), so a standing robot rests on two or three feet with the others just above the floor,
  // where they catch it after a tilt of about a degree; a stepping foot lifts 10..30 mm.
  double foot_down_gap_m = 3e-3;
};

// The daemon's defaults as crawl6d maps its config file (firmware/config.h DaemonConfig defaults:
// deadband, slew per tick x loop rate, I2C retry budget, overrun streak, stop timeout), the shipped
// default calibration on both sides, and the thesis Table 5.1 model options.
SimulationConfig default_simulation_config(const gait::RobotDescription& robot);

// What the simulation saw at the end of one tick period (state after the physics of that period).
struct Sample {
  double t_s = 0.0;                 // simulated time since the first tick
  std::int64_t tick = 0;            // the daemon tick whose output drove this period
  firmware::State state = firmware::State::off;
  firmware::Stage stage = firmware::Stage::none;
  std::int64_t cycle = 0;
  double phase = 0.0;
  bool outputs_live = false;
  std::array<double, 3> base_pos_m{};     // W
  std::array<double, 4> base_quat{};      // w x y z, W <- B
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;  // ZYX Euler angles of the base in W
  double tilt_rad = 0.0;                  // angle between base z and world z
  std::array<double, 3> com_m{};          // W, whole robot
  std::array<std::array<double, 3>, gait::kLegCount> foot_m{};  // foot-sphere centres, W
  std::array<double, gait::kLegCount> foot_force_n{};
  std::array<bool, gait::kLegCount> contact{};  // normal force > contact_force_n
  std::array<bool, gait::kLegCount> down{};     // contact or within foot_down_gap_m of the floor
  // Distance the contact point has slid on the floor since the start, per foot: the speed of the
  // sphere's material point at the floor, |v_centre + omega x (0, 0, -radius)| in x, y, summed over
  // the physics steps with a floor contact. Rolling (the centre moving by radius x rotation) is not
  // sliding and does not count.
  std::array<double, gait::kLegCount> foot_slid_m{};
  int feet_down = 0;
  std::array<double, gait::kServoCount> cmd_rad{};       // daemon's commanded joint angle
  std::array<double, gait::kServoCount> setpoint_rad{};  // simulated servo's setpoint
  std::array<double, gait::kServoCount> actual_rad{};    // MuJoCo joint angle
  std::array<bool, gait::kServoCount> limp{};
  // Closest-edge stability margin of the CoM floor projection for the feet that are down: their
  // support triangle with three (gait/statics.h, thesis Fig. 3.1), the convex hull of all four
  // with four (gait::support_margin_m); negative outside; NaN with fewer than three.
  double margin_m = 0.0;
  // Thesis Fig. 5.3: max over the six foot pairs of | |fi - fj| simulated - |fi - fj| by the
  // forward kinematics of the commanded angles |.
  double foot_space_error_m = 0.0;
  // The plan at this tick, from the forward kinematics of the commanded angles (host_sim/
  // planned_support.h): which feet it has down and the base tilt it implies standing on them.
  std::array<bool, gait::kLegCount> planned_down{};
  double planned_tilt_rad = 0.0;
  // Angle between the planned attitude and the simulated one (the support plane's normal vs the
  // floor's, both in B): the fall test's tilt. NaN when the forward kinematics did not converge.
  double tilt_excess_rad = 0.0;
  // Lowest non-foot point of the body (servo axis points on the base, bar pins) above the floor.
  double body_clearance_m = 0.0;
};

class Simulation {
 public:
  // The table set must pass tables::validate and outlive the simulation. Throws
  // std::invalid_argument (bad config, naming the field) or MujocoError. Needs a MujocoErrorScope.
  Simulation(const SimulationConfig& config, const tables::TableSet& tables);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Queues a command for the next tick (RtCore::post). False and *err filled when the core's
  // static checks refuse it. The reply arrives with the tick: see last_reply().
  bool post(const firmware::CoreCommand& c, std::string* err);
  const firmware::CoreReply& last_reply() const { return last_reply_; }
  // Replies that came back !ok, as "seq N: message" lines.
  const std::vector<std::string>& refused() const { return refused_; }

  // Runs n daemon ticks, each followed by one tick period of physics. Returns ticks run (fewer when
  // the core finished, e.g. after SIGTERM, or after request_stop()).
  std::int64_t run_ticks(std::int64_t n);
  // Runs until a sample satisfies `done` or max_ticks ran; true when `done` was met.
  template <typename Pred>
  bool run_until(Pred done, std::int64_t max_ticks) {
    for (std::int64_t i = 0; i < max_ticks; ++i) {
      if (run_ticks(1) != 1) return false;
      if (!samples_.empty() && done(samples_.back())) return true;
    }
    return false;
  }

  double time_s() const;
  double tick_period_s() const { return 1.0 / config_.loop_rate_hz; }
  std::int64_t physics_steps() const { return steps_; }
  const std::vector<Sample>& samples() const { return samples_; }
  // Called after each sample is recorded (e.g. to render a frame); must not change the simulation.
  void set_on_sample(std::function<void(const Sample&)> hook) { on_sample_ = std::move(hook); }
  // Called before every physics step with the state and ctrl about to be stepped (e.g. for
  // bench_sim to replay the run's physics alone); must not change the simulation.
  void set_on_physics_step(std::function<void(const mjData&)> hook) { on_physics_step_ = std::move(hook); }
  // Ends the run early (e.g. from the sample hook, the viewer's window closed): run_ticks runs no
  // further tick. The samples so far stay as they are.
  void request_stop() { stop_requested_ = true; }
  bool stop_requested() const { return stop_requested_; }
  double wall_s() const { return wall_s_; }  // wall time spent in run_ticks (not part of results)
  double cpu_s() const { return cpu_s_; }    // CPU time of the calling thread in run_ticks (ditto)

  const SimulationConfig& config() const { return config_; }
  const tables::TableSet& tables() const { return tables_; }
  const gait::Kinematics& kinematics() const { return kin_; }
  // The description the physics simulates (SimulationConfig::physics_robot, else robot).
  const gait::RobotDescription& physics_robot() const {
    return config_.physics_robot ? *config_.physics_robot : config_.robot;
  }
  firmware::RtCore& core() { return *core_; }
  const firmware::RtCore& core() const { return *core_; }
  RobotModel& robot() { return robot_; }
  const RobotModel& robot() const { return robot_; }
  ServoModel& servos() { return *servos_; }
  const ServoModel& servos() const { return *servos_; }
  hal::sim::SimI2cBus& bus() { return bus_; }
  hal::sim::Pca9685Fake& chip() { return chip_; }
  hal::sim::SimGpioInput& estop() { return estop_; }
  hal::sim::SimGpioOutput& servo_power() { return power_; }

 private:
  struct Body final : firmware::LoopBody {
    Simulation& sim;
    explicit Body(Simulation& s) : sim(s) {}
    bool tick(const firmware::TickInfo& info) override;
  };
  void physics(std::int64_t from_ns, std::int64_t to_ns);
  void accumulate_sliding(double dt_s);
  double body_clearance_m(const Eigen::Matrix3d& rot_wb) const;
  void record();

  SimulationConfig config_;
  const tables::TableSet& tables_;
  gait::Kinematics kin_;
  RobotModel robot_;
  std::unique_ptr<ServoModel> servos_;
  hal::sim::ManualClock clock_{0};
  hal::sim::SimI2cBus bus_;
  hal::sim::Pca9685Fake chip_;
  hal::pca9685::Driver driver_;
  hal::sim::SimGpioInput estop_;
  hal::sim::SimGpioOutput power_;
  hal::sim::SimGpioOutput led_;
  std::unique_ptr<firmware::RtCore> core_;
  std::unique_ptr<firmware::Loop> loop_;
  Body body_{*this};

  std::int64_t step_ns_ = 0;
  std::int64_t t0_ns_ = 0;       // clock time of the first tick = simulated time 0
  bool ticked_ = false;
  std::int64_t last_tick_ = -1;
  std::int64_t steps_ = 0;
  std::array<double, gait::kLegCount> slid_m_{};
  gait::FkResult fk_warm_;
  bool fk_warm_valid_ = false;
  int planned_lifted_ = -1;  // PlannedSupport::lifted of the last sample
  firmware::CoreReply last_reply_;
  std::vector<std::string> refused_;
  std::vector<Sample> samples_;
  std::function<void(const Sample&)> on_sample_;
  std::function<void(const mjData&)> on_physics_step_;
  bool stop_requested_ = false;
  std::chrono::steady_clock::time_point wall0_;
  double wall_s_ = 0.0;
  double cpu_s_ = 0.0;
};

}  // namespace crawl6::host_sim
