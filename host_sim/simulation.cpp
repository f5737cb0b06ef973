// Lockstep simulation: RtCore ticks on a manual clock whose sleep steps MuJoCo over the period.
#include "host_sim/simulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include <time.h>

#include <Eigen/Geometry>

#include "firmware/calibration_store.h"
#include "firmware/core_config.h"
#include "firmware/config.h"
#include "gait/statics.h"
#include "host_sim/planned_support.h"
#include "units/units.h"

namespace crawl6::host_sim {
namespace {

using crawl6::units::kPi;

hal::pca9685::Config chip_config(double pwm_freq_hz) {
  hal::pca9685::Config c;
  c.pwm_freq_hz = pwm_freq_hz;
  return c;
}

// CPU time of this thread: on a shared machine the wall clock also counts other processes.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The model options for the physics description: with a separate (perturbed) one, its own standing
// placement and the base height that puts its lowest foot on the floor.
gait::mjcf::MjcfOptions physics_options(const SimulationConfig& c) {
  gait::mjcf::MjcfOptions o = c.mjcf;
  if (!c.physics_robot || o.placement || o.base_pose || !std::isnan(o.base_height_m)) return o;
  const gait::RobotDescription& phys = *c.physics_robot;
  o.placement = gait::mjcf::standing_placement(phys);
  double lowest_m = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& f : o.placement->foot_centre_m) lowest_m = std::min(lowest_m, f.z());
  o.base_height_m = phys.rod.foot_radius_m - lowest_m;
  return o;
}

}  // namespace

SimulationConfig default_simulation_config(const gait::RobotDescription& robot) {
  SimulationConfig c;
  c.robot = robot;
  const firmware::CalibrationSet cal = firmware::default_calibration();
  for (int k = 0; k < gait::kServoCount; ++k) {
    c.daemon_calibration[k] = cal.servos[k];
    c.servos.servos[k].line = cal.servos[k];
  }
  const firmware::DaemonConfig daemon;  // crawl6d's defaults
  c.loop_rate_hz = daemon.loop.rate_hz;
  c.pwm_freq_hz = daemon.pwm.freq_hz;
  c.core = firmware::core_config(daemon);
  c.servos.deadband_rad = units::rad_from_deg(0.5);  // the servo's own dead zone (thesis 4.2)
  // The exact translating-rod model, foot-floor pairs, no visual geoms: ~1.4x faster per step
  // than the chains (host_sim/README.md, "Speed", for the figures of both).
  c.mjcf.rod_mount = gait::mjcf::RodMount::kSlides;
  c.mjcf.explicit_contact_pairs = true;
  c.mjcf.visual_geoms = false;  // crawl6-sim --frames turns them on
  return c;
}

Simulation::Simulation(const SimulationConfig& config, const tables::TableSet& tables)
    : config_(config),
      tables_(tables),
      kin_(config.robot),
      robot_(config.physics_robot ? *config.physics_robot : config.robot, physics_options(config)),
      chip_(hal::pca9685::kNominalOscillatorHz, &clock_),
      driver_(bus_, clock_, chip_config(config.pwm_freq_hz)) {
  std::string why;
  if (!tables::validate(tables_, &why)) throw std::invalid_argument("gait tables: " + why);
  if (std::string(tables_.robot_hash) != config_.robot.content_hash) {
    throw std::invalid_argument("gait tables were built for robot " + std::string(tables_.robot_hash) +
                                " but the simulated description " + config_.robot.source + " hashes to " +
                                config_.robot.content_hash);
  }
  firmware::LoopConfig loop_config{config_.loop_rate_hz};
  if (!firmware::validate(loop_config, &why)) throw std::invalid_argument("SimulationConfig.loop_rate_hz: " + why);
  if (!firmware::validate_calibrations(config_.daemon_calibration.data(), &why)) {
    throw std::invalid_argument("SimulationConfig.daemon_calibration: " + why);
  }
  const double step_ns = robot_.timestep_s() * 1e9;
  step_ns_ = std::llround(step_ns);
  const std::int64_t period_ns = std::llround(1e9 / config_.loop_rate_hz);
  if (step_ns_ <= 0 || std::abs(step_ns - static_cast<double>(step_ns_)) > 1e-6 || period_ns % step_ns_ != 0) {
    throw std::invalid_argument("MjcfOptions.timestep_s (" + std::to_string(robot_.timestep_s()) +
                                ") must divide the tick period (" + std::to_string(period_ns) +
                                " ns) into whole nanosecond steps, e.g. 1e-4 or 5e-5");
  }
  if (!(config_.foot_down_gap_m >= 0 && config_.foot_down_gap_m <= 0.01)) {
    throw std::invalid_argument("SimulationConfig.foot_down_gap_m must be within [0, 0.01] m");
  }
  if (!(config_.fall_tilt_excess_rad > 0 && config_.fall_tilt_excess_rad < kPi)) {
    throw std::invalid_argument("SimulationConfig.fall_tilt_excess_rad must be within (0, pi)");
  }
  if (!(config_.body_contact_clearance_m >= 0 && config_.body_contact_clearance_m <= 0.05)) {
    throw std::invalid_argument("SimulationConfig.body_contact_clearance_m must be within [0, 0.05] m");
  }
  if (!(std::abs(config_.floor_tilt_rad) <= units::rad_from_deg(60.0))) {
    throw std::invalid_argument("SimulationConfig.floor_tilt_rad must be within [-60, 60] deg");
  }
  if (config_.floor_tilt_rad != 0.0) {
    // Gravity of the same magnitude, turned away from -z toward the downhill azimuth.
    mjModel* m = robot_.model();
    const double g = std::sqrt(m->opt.gravity[0] * m->opt.gravity[0] + m->opt.gravity[1] * m->opt.gravity[1] +
                               m->opt.gravity[2] * m->opt.gravity[2]);
    m->opt.gravity[0] = g * std::sin(config_.floor_tilt_rad) * std::cos(config_.floor_tilt_azimuth_rad);
    m->opt.gravity[1] = g * std::sin(config_.floor_tilt_rad) * std::sin(config_.floor_tilt_azimuth_rad);
    m->opt.gravity[2] = -g * std::cos(config_.floor_tilt_rad);
  }
  servos_ = std::make_unique<ServoModel>(config_.servos, robot_);

  bus_.attach(hal::pca9685::kDefaultAddress, &chip_);
  if (driver_.init() != hal::Status::ok) {
    throw std::runtime_error(std::string("PCA9685 init on the simulated bus failed: ") + driver_.last_error());
  }
  core_ = std::make_unique<firmware::RtCore>(tables_, config_.daemon_calibration.data(), driver_, config_.core,
                                             firmware::SafetyLines{&estop_, &power_, &led_});
  loop_ = std::make_unique<firmware::Loop>(clock_, loop_config);
  clock_.set_on_sleep([this](std::int64_t from_ns, std::int64_t to_ns) { physics(from_ns, to_ns); });
  samples_.reserve(4096);
}

Simulation::~Simulation() { clock_.set_on_sleep(nullptr); }

bool Simulation::post(const firmware::CoreCommand& c, std::string* err) {
  char buf[firmware::kErrorChars] = "";
  if (core_->post(c, nullptr, buf, sizeof buf)) return true;
  if (err) *err = buf;
  return false;
}

double Simulation::time_s() const { return static_cast<double>(steps_) * robot_.timestep_s(); }

bool Simulation::Body::tick(const firmware::TickInfo& info) {
  if (!sim.ticked_) {
    sim.ticked_ = true;
    sim.t0_ns_ = info.wake_ns;
    sim.wall0_ = std::chrono::steady_clock::now();
  }
  const bool go_on = sim.core_->tick(info);
  sim.last_tick_ = info.tick;
  firmware::CoreReply r;
  // Drain every reply: the core stops taking commands while its reply ring is full.
  while (sim.core_->take_reply(&r)) {
    sim.last_reply_ = r;
    if (!r.ok) sim.refused_.push_back("seq " + std::to_string(r.seq) + ": " + r.message);
  }
  return go_on;
}

std::int64_t Simulation::run_ticks(std::int64_t n) {
  const auto w0 = std::chrono::steady_clock::now();
  const double cpu0_s = thread_cpu_s();
  std::int64_t ran = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    if (stop_requested_ || loop_->run(body_, nullptr, 1) != 1) break;
    ++ran;
    if (core_->finished()) break;
  }
  // Loop::run sleeps BEFORE each tick, so the physics of the last tick's period runs here.
  if (ran > 0) clock_.sleep_until_ns(t0_ns_ + (last_tick_ + 1) * loop_->period_ns());
  wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  cpu_s_ += thread_cpu_s() - cpu0_s;
  return ran;
}

// The servos see the burst the last tick wrote (one PWM frame), then physics runs up to `to_ns`.
void Simulation::physics(std::int64_t /*from_ns*/, std::int64_t to_ns) {
  if (!ticked_) return;  // before the first tick the robot stands as placed (powered-up pose)
  const std::int64_t target_steps = (to_ns - t0_ns_) / step_ns_;
  if (target_steps <= steps_) return;
  servos_->update(chip_, !config_.servo_power_switch || power_.active());
  mjModel* m = robot_.model();
  mjData* d = robot_.data();
  const double dt_s = robot_.timestep_s();
  while (steps_ < target_steps) {
    servos_->step(dt_s);
    if (on_physics_step_) on_physics_step_(*d);
    mj_step(m, d);
    accumulate_sliding(dt_s);
    ++steps_;
  }
  mj_forward(m, d);  // positions, contacts and subtree CoM consistent with the final qpos
  record();
  if (config_.realtime) {
    std::this_thread::sleep_until(wall0_ + std::chrono::nanoseconds(to_ns - t0_ns_));
  }
}

void Simulation::accumulate_sliding(double dt_s) {
  const mjModel* m = robot_.model();
  const mjData* d = robot_.data();
  const ModelIndex& ix = robot_.index();
  std::array<bool, gait::kLegCount> touching{};
  for (int c = 0; c < d->ncon; ++c) {
    for (int leg = 0; leg < gait::kLegCount; ++leg) {
      if (d->contact[c].geom1 == ix.foot_geom[leg] || d->contact[c].geom2 == ix.foot_geom[leg]) touching[leg] = true;
    }
  }
  const double r_m = physics_robot().rod.foot_radius_m;
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    if (!touching[leg]) continue;
    mjtNum v[6];  // world frame at the sphere centre: angular, then linear
    mj_objectVelocity(m, d, mjOBJ_SITE, ix.foot_site[leg], v, 0);
    // omega x (0, 0, -r) = (-r omega_y, r omega_x, 0)
    slid_m_[leg] += std::hypot(v[3] - r_m * v[1], v[4] + r_m * v[0]) * dt_s;
  }
}

double Simulation::body_clearance_m(const Eigen::Matrix3d& rot_wb) const {
  const mjModel* m = robot_.model();
  const mjData* d = robot_.data();
  const ModelIndex& ix = robot_.index();
  double lowest_m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m->nsite; ++i) {
    if (std::find(ix.foot_site.begin(), ix.foot_site.end(), i) != ix.foot_site.end()) continue;
    lowest_m = std::min(lowest_m, d->site_xpos[3 * i + 2]);
  }
  const double base_z_m = d->qpos[ix.base_qpos + 2];
  for (const gait::ServoDescription& servo : physics_robot().servos) {
    lowest_m = std::min(lowest_m, base_z_m + rot_wb.row(2).dot(servo.axis_point_m));
  }
  return lowest_m;
}

void Simulation::record() {
  const mjData* d = robot_.data();
  const ModelIndex& ix = robot_.index();
  Sample s;
  s.t_s = time_s();
  s.tick = last_tick_;
  const firmware::Controller& ctl = core_->controller();
  s.state = ctl.state();
  s.stage = ctl.stage();
  s.cycle = ctl.cycle();
  s.phase = ctl.phase();
  s.outputs_live = ctl.outputs_enabled() && !core_->safety().tripped();
  for (int i = 0; i < 3; ++i) s.base_pos_m[i] = d->qpos[ix.base_qpos + i];
  for (int i = 0; i < 4; ++i) s.base_quat[i] = d->qpos[ix.base_qpos + 3 + i];
  const Eigen::Quaterniond q(s.base_quat[0], s.base_quat[1], s.base_quat[2], s.base_quat[3]);
  const Eigen::Matrix3d rot = q.normalized().toRotationMatrix();
  s.yaw_rad = std::atan2(rot(1, 0), rot(0, 0));
  s.pitch_rad = std::asin(std::max(-1.0, std::min(1.0, -rot(2, 0))));
  s.roll_rad = std::atan2(rot(2, 1), rot(2, 2));
  s.tilt_rad = std::acos(std::max(-1.0, std::min(1.0, rot(2, 2))));
  const double* com = robot_.com_world_m();
  for (int i = 0; i < 3; ++i) s.com_m[i] = com[i];
  std::array<Eigen::Vector2d, gait::kLegCount> feet_xy;
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    const double* f = robot_.foot_centre_world_m(leg);
    for (int i = 0; i < 3; ++i) s.foot_m[leg][i] = f[i];
    feet_xy[leg] = Eigen::Vector2d(f[0], f[1]);
    s.foot_force_n[leg] = robot_.foot_normal_force_n(leg);
    s.contact[leg] = s.foot_force_n[leg] > config_.contact_force_n;
    s.down[leg] = s.contact[leg] || f[2] - physics_robot().rod.foot_radius_m < config_.foot_down_gap_m;
    s.feet_down += s.down[leg] ? 1 : 0;
    s.foot_slid_m[leg] = slid_m_[leg];
  }
  gait::MotorAngles cmd{};
  for (int k = 0; k < gait::kServoCount; ++k) {
    s.cmd_rad[k] = ctl.angle_rad()[k];
    cmd[k] = s.cmd_rad[k];
    s.setpoint_rad[k] = servos_->setpoint_rad(k);
    s.actual_rad[k] = robot_.servo_angle_rad(k);
    s.limp[k] = servos_->limp(k);
  }
  Eigen::Vector2d down_xy[gait::kLegCount];
  int n_down = 0;
  for (int leg = 0; leg < gait::kLegCount; ++leg) {
    if (s.down[leg]) down_xy[n_down++] = feet_xy[leg];
  }
  s.margin_m = n_down >= 3 ? gait::support_margin_m(Eigen::Vector2d(com[0], com[1]), down_xy, n_down)
                           : std::numeric_limits<double>::quiet_NaN();
  // Desired foot shape: FK of the commanded angles, warm-started from the previous tick's.
  const gait::FkResult fk = kin_.forward(cmd, fk_warm_valid_ ? &fk_warm_ : nullptr);
  if (fk.report.converged) {
    std::array<Eigen::Vector3d, gait::kLegCount> feet_b, feet_prev_b;
    for (int leg = 0; leg < gait::kLegCount; ++leg) {
      feet_b[leg] = fk.legs[leg].foot_centre_m;
      feet_prev_b[leg] = fk_warm_.legs[leg].foot_centre_m;
    }
    const PlannedSupport plan =
        planned_support(feet_b, fk_warm_valid_ ? &feet_prev_b : nullptr, config_.foot_down_gap_m, planned_lifted_);
    planned_lifted_ = plan.lifted;
    fk_warm_ = fk;
    fk_warm_valid_ = true;
    double worst_m = 0.0;
    for (int a = 0; a < gait::kLegCount; ++a) {
      for (int b = a + 1; b < gait::kLegCount; ++b) {
        const double want_m = (fk.legs[a].foot_centre_m - fk.legs[b].foot_centre_m).norm();
        const double got_m = std::sqrt(std::pow(s.foot_m[a][0] - s.foot_m[b][0], 2) +
                                       std::pow(s.foot_m[a][1] - s.foot_m[b][1], 2) +
                                       std::pow(s.foot_m[a][2] - s.foot_m[b][2], 2));
        worst_m = std::max(worst_m, std::abs(got_m - want_m));
      }
    }
    s.foot_space_error_m = worst_m;
    s.planned_down = plan.down;
    s.planned_tilt_rad = plan.tilt_rad;
    s.tilt_excess_rad = tilt_excess_rad(plan, rot.row(2).transpose());
  } else {
    s.foot_space_error_m = std::numeric_limits<double>::quiet_NaN();
    planned_lifted_ = -1;
    s.planned_tilt_rad = std::numeric_limits<double>::quiet_NaN();
    s.tilt_excess_rad = std::numeric_limits<double>::quiet_NaN();
  }
  s.body_clearance_m = body_clearance_m(rot);
  samples_.push_back(s);
  if (on_sample_) on_sample_(samples_.back());
}

}  // namespace crawl6::host_sim
