// Host simulation: servo model, MuJoCo wrapper and hardware-in-the-loop regression runs of the real
// daemon core (RtCore + PCA9685 driver over the simulated bus) on the MuJoCo robot.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "firmware/calibration_store.h"
#include "host_sim/output.h"
#include "host_sim/planned_support.h"
#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
#include "tests/host_sim/step_fixture.h"
#include "tests/host_sim/host_sim_test_support.h"
#include "tests/support/test_helpers.h"

namespace {

using namespace crawl6;
using host_sim::Sample;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

const gait::RobotDescription& robot() { return test::reference_robot(); }
const gait::Kinematics& kin() {
  static const gait::Kinematics k(robot());
  return k;
}
test::StepInPlaceFixture& fixture() {
  static test::StepInPlaceFixture f(kin());
  return f;
}

// --- servo model against the chip fake, driven through the real driver -------------------------

struct ServoHarness {
  hal::sim::ManualClock clock{1'000'000'000};
  hal::sim::SimI2cBus bus;
  hal::sim::Pca9685Fake chip{hal::pca9685::kNominalOscillatorHz, &clock};
  hal::pca9685::Driver driver{bus, clock, hal::pca9685::Config{}};
  host_sim::RobotModel model{robot(), gait::mjcf::MjcfOptions{}};
  host_sim::ServoModelConfig cfg;
  ServoHarness() {
    bus.attach(hal::pca9685::kDefaultAddress, &chip);
    assert_int_equal(static_cast<int>(driver.init()), static_cast<int>(hal::Status::ok));
    const firmware::CalibrationSet cal = firmware::default_calibration();
    for (int k = 0; k < 6; ++k) cfg.servos[k].line = cal.servos[k];
  }
  // Servo k (0-based) gets `pulse_us` (0 = full off); channel = k with the default calibration.
  void send(int k, double pulse_us) {
    hal::pca9685::ChannelCommand c;
    c.full_off = pulse_us <= 0;
    c.off_count = static_cast<std::uint16_t>(std::lround(pulse_us / driver.us_per_count()));
    assert_int_equal(static_cast<int>(driver.write_channels(static_cast<unsigned>(k), &c, 1)), static_cast<int>(hal::Status::ok));
  }
  double sent_angle_rad(int k) const {
    return firmware::pulse_us_to_angle_rad(cfg.servos[k].line, chip.pulse_us(cfg.servos[k].line.channel));
  }
};

void servo_ignores_pulses_within_its_deadband_and_follows_larger_ones(void**) {
  host_sim::MujocoErrorScope errors;
  ServoHarness b;
  host_sim::ServoModel servos(b.cfg, b.model);
  b.send(0, 1500.0);
  servos.update(b.chip);
  const double first = servos.setpoint_rad(0);
  assert_near(first, b.sent_angle_rad(0), 1e-12);
  // One count (4.88 us ~ 0.44 deg) is inside the 0.5 deg deadband: ignored.
  b.send(0, 1500.0 + b.driver.us_per_count());
  servos.update(b.chip);
  assert_true(servos.setpoint_rad(0) == first);
  assert_int_equal(servos.ignored(0), 1);
  // Two counts (~0.88 deg) move it, to exactly what the pulse means.
  b.send(0, 1500.0 + 2 * b.driver.us_per_count());
  servos.update(b.chip);
  assert_near(servos.setpoint_rad(0), b.sent_angle_rad(0), 1e-12);
  assert_true(servos.setpoint_rad(0) - first > 0.5 * kDeg);
}

void servo_response_approaches_a_new_setpoint_as_a_first_order_lag(void**) {
  host_sim::MujocoErrorScope errors;
  ServoHarness b;
  b.cfg.response_time_s = 0.02;
  host_sim::ServoModel servos(b.cfg, b.model);
  const int a = b.model.index().actuator[0];
  b.send(0, 1500.0);
  servos.update(b.chip);  // first pulse after start: the setpoint, the response still at the placement
  for (int i = 0; i < 10000; ++i) servos.step(1e-4);  // 50 time constants
  const double start = servos.setpoint_rad(0);
  assert_near(b.model.data()->ctrl[a], start, 1e-6);
  b.send(0, 1500.0 + 4 * b.driver.us_per_count());  // ~1.8 deg
  servos.update(b.chip);
  const double target = servos.setpoint_rad(0);
  assert_true(b.model.data()->ctrl[a] == servos.response_rad(0));  // a new setpoint alone moves nothing
  for (int i = 0; i < 200; ++i) servos.step(1e-4);  // one time constant: 1 - (1 - 1/200)^200 = 63.3%
  const double done = (b.model.data()->ctrl[a] - start) / (target - start);
  std::printf("after one time constant: %.4f of the step\n", done);
  assert_near(done, 1.0 - std::pow(1.0 - 1e-4 / 0.02, 200), 1e-9);
  // Without a response time the ctrl is the setpoint at once.
  ServoHarness c;
  c.cfg.response_time_s = 0.0;
  host_sim::ServoModel instant(c.cfg, c.model);
  c.send(0, 1600.0);
  instant.update(c.chip);
  assert_true(c.model.data()->ctrl[c.model.index().actuator[0]] == instant.setpoint_rad(0));
}

void servo_side_offset_and_scale_shift_the_setpoint(void**) {
  host_sim::MujocoErrorScope errors;
  ServoHarness b;
  b.cfg.servos[2].offset_rad = 2.0 * kDeg;
  b.cfg.servos[2].scale = 1.1;
  host_sim::ServoModel servos(b.cfg, b.model);
  b.send(2, 1700.0);
  servos.update(b.chip);
  const double want = 1.1 * b.sent_angle_rad(2) + 2.0 * kDeg;
  assert_near(servos.setpoint_rad(2), want, 1e-12);
}

void no_pulses_make_the_servo_limp_and_pulses_restore_its_gain(void**) {
  host_sim::MujocoErrorScope errors;
  ServoHarness b;
  host_sim::ServoModel servos(b.cfg, b.model);
  const mjModel* m = b.model.model();
  const int a = b.model.index().actuator[4];
  const double kp = m->actuator_gainprm[a * mjNGAIN];
  assert_true(kp == 5000.0);
  b.send(4, 1400.0);
  servos.update(b.chip);
  assert_false(servos.limp(4));
  b.send(4, 0.0);  // full off
  servos.update(b.chip);
  assert_true(servos.limp(4));
  assert_true(m->actuator_gainprm[a * mjNGAIN] == 0.0 && m->actuator_biasprm[a * mjNBIAS + 1] == 0.0);
  assert_true(b.model.data()->ctrl[a] == b.model.servo_angle_rad(4));
  b.send(4, 1400.0);
  servos.update(b.chip, /*powered=*/false);  // pulses but no servo power: still limp
  assert_true(servos.limp(4));
  servos.update(b.chip);
  assert_false(servos.limp(4));
  assert_true(m->actuator_gainprm[a * mjNGAIN] == kp && m->actuator_biasprm[a * mjNBIAS + 1] == -kp);
}

void pulse_jitter_is_reproducible_from_its_seed(void**) {
  host_sim::MujocoErrorScope errors;
  auto run = [](std::uint64_t seed) {
    ServoHarness b;
    b.cfg.pulse_noise_us = 8.0;  // ~0.7 deg: sometimes beyond the deadband
    b.cfg.seed = seed;
    host_sim::ServoModel servos(b.cfg, b.model);
    b.send(1, 1500.0);
    std::vector<double> out;
    for (int i = 0; i < 50; ++i) {
      servos.update(b.chip);
      out.push_back(servos.setpoint_rad(1));
    }
    return out;
  };
  const std::vector<double> a = run(7), b = run(7), c = run(8);
  assert_true(a == b);
  assert_true(a != c);
}

void bad_servo_config_names_the_servo_and_field(void**) {
  host_sim::ServoModelConfig c;
  const firmware::CalibrationSet cal = firmware::default_calibration();
  for (int k = 0; k < 6; ++k) c.servos[k].line = cal.servos[k];
  c.servos[3].scale = 0.0;
  std::string why;
  assert_false(host_sim::validate(c, &why));
  assert_string_equal(why.c_str(), "servo 4: scale (0) must be within [0.5, 2]");
  c.servos[3].scale = 1.0;
  c.response_time_s = -0.01;
  assert_false(host_sim::validate(c, &why));
  assert_non_null(std::strstr(why.c_str(), "response_time_s"));
}

// --- MuJoCo wrapper ---------------------------------------------------------------------------

void mujoco_load_error_is_an_exception_with_its_message(void**) {
  host_sim::MujocoErrorScope errors;
  try {
    host_sim::load_model_from_xml("<mujoco><worldbody><geom type=\"sphere\"/></worldbody></mujoco>");
    fail_msg("a sphere without size loaded");
  } catch (const host_sim::MujocoError& e) {
    std::printf("load error: %s\n", e.what());
    assert_non_null(std::strstr(e.what(), "MuJoCo cannot load the generated model"));
  }
}

void friction_option_reaches_every_foot_contact(void**) {
  host_sim::MujocoErrorScope errors;
  gait::mjcf::MjcfOptions o;
  o.floor_friction = 0.7;
  host_sim::RobotModel model(robot(), o);
  mj_step(model.model(), model.data());
  assert_int_equal(model.data()->ncon, 4);
  for (int c = 0; c < model.data()->ncon; ++c) {
    assert_near(model.data()->contact[c].friction[0], 0.7, 1e-12);
    assert_int_equal(model.data()->contact[c].dim, 3);
  }
}

void timestep_that_does_not_divide_the_tick_is_rejected_by_name(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::SimulationConfig c = host_sim::default_simulation_config(robot());
  c.mjcf.timestep_s = 3e-4;  // 20 ms / 0.3 ms is not whole
  try {
    host_sim::Simulation sim(c, fixture().set);
    fail_msg("accepted a timestep that does not divide the tick");
  } catch (const std::invalid_argument& e) {
    assert_non_null(std::strstr(e.what(), "MjcfOptions.timestep_s"));
  }
}

void default_gait_is_the_forward_crawl(void**) {
  tables::GaitTable back = fixture().gait;
  back.name = "crawl_backward";
  back.step_m[0] = -0.06;
  tables::GaitTable fwd = fixture().gait;
  fwd.name = "crawl_x";
  fwd.step_m[0] = 0.06;
  const tables::GaitTable* gaits[3] = {&fixture().gait, &back, &fwd};
  tables::TableSet set = fixture().set;
  set.gaits = gaits;
  set.gait_count = 3;
  assert_string_equal(host_sim::default_gait_name(set).c_str(), "crawl_x");
  set.gait_count = 2;
  assert_string_equal(host_sim::default_gait_name(set).c_str(), "crawl_backward");
  set.gait_count = 1;
  assert_string_equal(host_sim::default_gait_name(set).c_str(), "");
}

// --- hardware in the loop ---------------------------------------------------------------------

host_sim::SimulationConfig hil_config() { return host_sim::default_simulation_config(robot()); }

void standing_holds_with_all_feet_down_and_no_drift(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(hil_config(), fixture().set);
  host_sim::ScenarioConfig sc;
  sc.stand_s = 3.0;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, true).c_str());
  assert_true(s.completed);
  assert_true(sim.time_s() >= 3.0);
  const Sample& end = sim.samples().back();
  assert_int_equal(end.feet_down, 4);
  // Standing still the stance is planar to a fraction of a mm (PWM counts only, no deadband steps).
  assert_true(s.end_max_hover_m < 0.5e-3);
  assert_true(s.max_foot_slid_m < 1e-3);  // standing, the contact points do not slide (0.3 mm measured)
  assert_true(s.end_feet_touching >= 2);
  assert_true(end.outputs_live);
  assert_true(std::hypot(s.total_dx_m, s.total_dy_m) < 0.5e-3);
  assert_near(s.heading_change_rad, 0.0, 0.5 * kDeg);
  assert_true(s.max_tilt_rad < 0.5 * kDeg);
  assert_true(s.max_foot_slip_m < 0.5e-3);
  // PWM quantisation (0.44 deg/count) and gravity load: well under a degree.
  assert_true(s.max_tracking_error_rad < 0.5 * kDeg);
  assert_int_equal(s.falls, 0);
  // Four feet down at the home stance: the CoM is ~110 mm inside the support square.
  assert_true(s.min_margin_m > 0.09);
  assert_true(host_sim::MujocoErrorScope::warnings().empty());
}

// The per-step hook (bench_sim's replay) sees every physics step once, in order, with the state
// about to be stepped and the ctrl the servo model gave it, and changes nothing.
void physics_step_hook_sees_every_step_before_it_runs(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(hil_config(), fixture().set);
  std::int64_t calls = 0;
  bool in_order = true, ctrl_is_setpoint_response = true;
  sim.set_on_physics_step([&](const mjData& d) {
    in_order = in_order && std::abs(d.time - static_cast<double>(calls) * 1e-4) < 1e-9;
    for (int k = 0; k < 6; ++k)
      ctrl_is_setpoint_response =
          ctrl_is_setpoint_response && d.ctrl[sim.robot().index().actuator[k]] == sim.servos().response_rad(k);
    ++calls;
  });
  assert_int_equal(sim.run_ticks(10), 10);
  assert_int_equal(calls, sim.physics_steps());
  assert_int_equal(calls, 10 * 200);  // 20 ms ticks of 0.1 ms steps
  assert_true(in_order);
  assert_true(ctrl_is_setpoint_response);
}

// Highest foot-sphere centre above its radius during the run (m).
double max_lift_m(const host_sim::Simulation& sim) {
  double lift = 0;
  for (const Sample& s : sim.samples()) {
    for (int leg = 0; leg < 4; ++leg) lift = std::max(lift, s.foot_m[leg][2] - robot().rod.foot_radius_m);
  }
  return lift;
}

// The fixture's bounds on the robot's end position and the worst foot-centre travel while down.
// The fixture balances with a margin of only ~lift / 2, and its drift depends on the model: with
// the (optional) synchronous deadband steps measured 0.6 mm and 5.7 mm on the chains, 5.5 mm
// and 9.0 mm on the translating rods (the simulation's model), contact point sliding 11.1 / 13.0 mm;
// with the default independent steps the rods measured 10.8 mm of slip.
void check_step_fixture_cycle(const host_sim::SimulationConfig& config, double max_drift_m, double max_slip_m) {
  host_sim::Simulation sim(config, fixture().set);
  host_sim::ScenarioConfig sc;
  sc.gait = "step_in_place";
  sc.cycles = 1;
  sc.settle_s = 0.5;
  sc.hold_after_s = 0.5;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, true).c_str());
  assert_true(s.completed);
  assert_int_equal(s.cycles.size(), 1);
  assert_int_equal(s.falls, 0);
  assert_true(s.max_tilt_rad < 5.0 * kDeg);
  // Every foot really left the floor (the daemon's pulses moved the simulated servos). Not by the
  // full lift: the fixture's margin is only about lift / 2, so the robot leans towards the lifting
  // foot (measured 7.1 mm of 15 for foot 1 with the 20 ms servo response).
  for (int leg = 0; leg < 4; ++leg) {
    double lift = 0;
    for (const Sample& x : sim.samples()) lift = std::max(lift, x.foot_m[leg][2] - robot().rod.foot_radius_m);
    std::printf("foot %d max lift %.1f mm\n", leg + 1, lift * 1e3);
    assert_true(lift > 0.3 * fixture().lift_m);
  }
  assert_true(s.ended_all_feet_down);
  assert_string_equal(s.end_state.c_str(), "standing/hold");
  // In place: the robot ends where it started (slip only; on the chains 4.4 mm at most with the
  // 20 ms servo response and independent deadband steps, 15 mm when every deadband stair was a
  // full-torque jump).
  std::printf("end position off by %.1f mm (bound %.1f), worst slip %.1f mm (bound %.1f)\n",
              1e3 * std::hypot(s.total_dx_m, s.total_dy_m), 1e3 * max_drift_m, 1e3 * s.max_foot_slip_m, 1e3 * max_slip_m);
  assert_true(std::hypot(s.total_dx_m, s.total_dy_m) < max_drift_m);
  assert_true(s.max_foot_slip_m < max_slip_m);
  assert_true(s.max_foot_slid_m < 25e-3);  // contact-point sliding over the whole run: 11.4 mm measured
  assert_true(s.max_foot_space_error_m < 5e-3);
}

void step_fixture_cycle_lifts_each_foot_stays_upright_and_ends_standing_on_four_feet(void**) {
  host_sim::MujocoErrorScope errors;
  check_step_fixture_cycle(hil_config(), 8e-3, 15e-3);
  // The chains (crawl6-sim --chain-model) keep the tighter bounds.
  host_sim::SimulationConfig chains = hil_config();
  chains.mjcf.rod_mount = gait::mjcf::RodMount::kChain;
  chains.mjcf.explicit_contact_pairs = false;
  check_step_fixture_cycle(chains, 5e-3, 8e-3);
}

void stop_mid_step_finishes_at_a_transition_point_with_all_feet_down(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(hil_config(), fixture().set);
  host_sim::ScenarioConfig sc;
  sc.gait = "step_in_place";
  sc.cycles = 0;  // until stopped
  sc.settle_s = 0.2;
  sc.hold_after_s = 0.5;
  sc.stop_at_s = 0.2 + 0.2 + 1.0 + 1.5;  // ~ half-way through the second step (1 s per step)
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, true).c_str());
  assert_true(s.completed);
  const std::vector<Sample>& v = sim.samples();
  std::size_t exit_at = v.size();
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].stage == firmware::Stage::exit) {
      exit_at = i;
      break;
    }
  }
  assert_true(exit_at < v.size());
  // The exit began at a transition point (phase k/4) after the stop, with a lifted foot before.
  const double phase4 = v[exit_at].phase * 4.0;
  std::printf("exit began at t %.2f s, phase %.4f\n", v[exit_at].t_s, v[exit_at].phase);
  assert_near(phase4, std::round(phase4), 1e-9);
  assert_true(v[exit_at].t_s > sc.stop_at_s);
  assert_true(max_lift_m(sim) > 0.5 * fixture().lift_m);
  // Commanded pose at the exit = the transition keyframe, and the feet are down a moment later.
  for (int k = 0; k < 6; ++k) assert_near(v[exit_at].cmd_rad[k], robot().standing_pose_rad[k], 1e-6);
  assert_int_equal(v.back().feet_down, 4);
  assert_true(s.ended_all_feet_down);
  assert_string_equal(s.end_state.c_str(), "standing/hold");
}

void estop_mid_step_turns_outputs_off_and_servos_go_limp(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(hil_config(), fixture().set);
  host_sim::ScenarioConfig sc;
  sc.gait = "step_in_place";
  sc.cycles = 2;
  sc.settle_s = 0.2;
  sc.estop_at_s = 0.2 + 0.2 + 1.0 + 0.5;  // mid first step (foot up)
  sc.run_after_fault_s = 0.5;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, true).c_str());
  assert_true(s.completed);  // the fault was the scenario's own
  assert_int_equal(static_cast<int>(sim.core().controller().state()), static_cast<int>(firmware::State::fault));
  std::printf("reason: %s\n", s.fault_reason.c_str());
  assert_non_null(std::strstr(s.fault_reason.c_str(), "stop"));
  for (unsigned ch = 0; ch < 6; ++ch) assert_true(sim.chip().pulse_us(ch) == 0.0);
  assert_false(sim.servo_power().active());
  for (int k = 0; k < 6; ++k) {
    assert_true(sim.servos().limp(k));
    assert_true(sim.robot().model()->actuator_gainprm[sim.robot().index().actuator[k] * mjNGAIN] == 0.0);
  }
  const Sample& end = sim.samples().back();
  assert_false(end.outputs_live);
  // It went limp within one tick of the e-stop.
  bool limp_in_time = false;
  for (const Sample& x : sim.samples()) {
    if (x.t_s >= sc.estop_at_s + 0.041 && x.t_s < sc.estop_at_s + 0.061) limp_in_time = x.limp[0] && x.limp[5];
  }
  assert_true(limp_in_time);
}

void i2c_fault_triggers_the_shutdown_path(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(hil_config(), fixture().set);
  host_sim::ScenarioConfig sc;
  sc.stand_s = 2.0;
  sc.i2c_fault_at_s = 0.5;
  sc.run_after_fault_s = 0.3;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, true).c_str());
  assert_true(s.completed);
  assert_int_equal(static_cast<int>(sim.core().controller().state()), static_cast<int>(firmware::State::fault));
  std::printf("reason: %s\n", s.fault_reason.c_str());
  assert_true(s.fault_reason.size() > 0);
  assert_true(sim.bus().failed_transfers() > 0);
  // The all-off write cannot reach the chip over a dead bus: the servo power line is what stops
  // the servos here.
  assert_false(sim.servo_power().active());
  for (int k = 0; k < 6; ++k) assert_true(sim.servos().limp(k));
  assert_true(sim.time_s() < 2.0);  // ended early on the fault
}

std::string run_to_csv(bool realtime, const std::string& path, std::uint64_t seed = 1) {
  host_sim::MujocoErrorScope errors;
  host_sim::SimulationConfig c = hil_config();
  c.realtime = realtime;
  c.servos.pulse_noise_us = 5.0;  // exercise the seeded jitter too
  c.servos.seed = seed;
  c.servos.servos[1].offset_rad = 1.0 * kDeg;
  host_sim::Simulation sim(c, fixture().set);
  // Walk one fast cycle of the step fixture: controller, deadband shaper and contacts all engaged.
  host_sim::ScenarioConfig sc;
  sc.gait = "step_in_place";
  sc.cycles = 1;
  sc.period_s = 2.0;
  sc.settle_s = 0.1;
  sc.hold_after_s = 0.1;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  assert_true(s.completed);
  assert_true(max_lift_m(sim) > 0.003);
  host_sim::write_csv(sim, path);
  host_sim::write_summary(s, path + ".summary");
  std::printf("realtime %d: %.2f s simulated in %.2f s wall\n", realtime ? 1 : 0, sim.time_s(), sim.wall_s());
  if (realtime) assert_true(sim.wall_s() >= 0.95 * sim.time_s());
  return test::slurp(path) + test::slurp(path + ".summary");
}

// --- the fall test's plan ---------------------------------------------------------------------

// Foot 1 lifts 5 mm from a planar stance whose foot 3 is twice as far from the diagonal 2-4: foot 3
// then stands 10 mm above the plane of feet 1, 2, 4, higher than foot 1 above that of 2, 3, 4. The
// shape alone would pick foot 3; the motion since the last instant picks foot 1, and keeps it.
void planned_support_tells_the_swing_foot_from_its_diagonal(void**) {
  std::array<Eigen::Vector3d, 4> before = {Eigen::Vector3d(0.05, 0.05, -0.13), Eigen::Vector3d(-0.1, 0.1, -0.13),
                                           Eigen::Vector3d(-0.1, -0.1, -0.13), Eigen::Vector3d(0.1, -0.1, -0.13)};
  const host_sim::PlannedSupport planar = host_sim::planned_support(before, nullptr, 3e-3, -1);
  assert_int_equal(planar.lifted, -1);
  assert_true(planar.down[0] && planar.down[1] && planar.down[2] && planar.down[3]);
  assert_near(planar.tilt_rad, 0.0, 1e-12);
  std::array<Eigen::Vector3d, 4> lifted = before;
  lifted[0].z() += 5e-3;
  assert_int_equal(host_sim::planned_support(lifted, nullptr, 3e-3, -1).lifted, 2);  // by shape: the diagonal
  const host_sim::PlannedSupport by_motion = host_sim::planned_support(lifted, &before, 3e-3, -1);
  assert_int_equal(by_motion.lifted, 0);
  assert_false(by_motion.down[0]);
  assert_true(by_motion.down[1] && by_motion.down[2] && by_motion.down[3]);
  assert_near(by_motion.tilt_rad, 0.0, 1e-12);  // standing on 2, 3, 4: level
  // Higher up, foot 3 stays above its plane by more, and foot 1 stays the lifted one.
  std::array<Eigen::Vector3d, 4> higher = lifted;
  higher[0].z() += 20e-3;
  assert_int_equal(host_sim::planned_support(higher, &lifted, 3e-3, by_motion.lifted).lifted, 0);
  // The floor seen 25 deg off the planned up direction is 25 deg from the plan.
  const Eigen::Vector3d up_b(std::sin(units::rad_from_deg(25.0)), 0.0, std::cos(units::rad_from_deg(25.0)));
  assert_near(host_sim::tilt_excess_rad(by_motion, up_b), units::rad_from_deg(25.0), 1e-12);
}

// A physics description other than the tables' robot (longer bars, heavier base off centre) is
// accepted, simulated (its model, not the nominal one) and stands; the tilted floor turns gravity.
void physics_description_and_floor_tilt_drive_the_model_only(void**) {
  host_sim::SimulationConfig config = hil_config();
  gait::RobotDescription phys = robot();
  for (auto& leg : phys.legs) {
    leg.links[gait::kAUpper].length_m += 3e-4;
    leg.links[gait::kALower].length_m += 3e-4;
  }
  phys.base.mass_kg *= 1.1;
  phys.base.com_m.x() += 5e-3;
  config.physics_robot = phys;
  config.floor_tilt_rad = units::rad_from_deg(2.0);
  config.floor_tilt_azimuth_rad = units::rad_from_deg(90.0);
  host_sim::MujocoErrorScope errors;
  host_sim::Simulation sim(config, fixture().set);
  const mjModel* m = sim.robot().model();
  assert_near(m->opt.gravity[0], 0.0, 1e-12);
  assert_near(m->opt.gravity[1], 9.81 * std::sin(units::rad_from_deg(2.0)), 1e-12);
  assert_near(m->opt.gravity[2], -9.81 * std::cos(units::rad_from_deg(2.0)), 1e-12);
  double mass_kg = 0.0;
  for (int b = 0; b < m->nbody; ++b) mass_kg += m->body_mass[b];
  assert_near(mass_kg, phys.total_mass_kg(), 1e-9);
  assert_true(std::abs(mass_kg - robot().total_mass_kg()) > 0.05);
  host_sim::ScenarioConfig sc;
  sc.stand_s = 1.0;
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  std::printf("%s", host_sim::format_summary(s, false).c_str());
  assert_true(s.completed);
  assert_int_equal(s.falls, 0);
  assert_true(s.min_body_clearance_m > 0.05);
  assert_true(s.max_tilt_excess_rad < units::rad_from_deg(3.0));
  assert_int_equal(sim.samples().back().feet_down, 4);
}

void identical_runs_give_identical_csv_bytes_and_realtime_changes_nothing(void**) {
  const test::TempDir tmp;
  const std::string dir = tmp.path();
  const std::string a = run_to_csv(false, dir + "/a.csv");
  const std::string b = run_to_csv(false, dir + "/b.csv");
  const std::string r = run_to_csv(true, dir + "/r.csv");
  const std::string other = run_to_csv(false, dir + "/o.csv", 2);
  assert_true(a.size() > 1000);
  assert_true(a == b);
  assert_true(a == r);
  assert_true(a != other);  // the comparison can fail: another jitter seed, other bytes
}

}  // namespace

// The summary's "achieved" line: progress along the commanded step and turn against the
// commanded turn, over all cycles (a turning gait is judged on both); none for a gait that
// neither moves nor turns.
void summary_reports_achieved_progress_and_turn_against_the_commanded(void**) {
  host_sim::Summary s;
  s.scenario = "synthetic";
  s.commanded_step_m[0] = 0.06;
  s.commanded_rotation_rad = 10 * kDeg;
  host_sim::CycleFigures a, b;
  a.dx_m = 0.057;
  a.dy_m = 0.01;  // across the step: not progress
  a.dyaw_rad = 8 * kDeg;
  b.dx_m = 0.063;
  b.dyaw_rad = 9 * kDeg;
  s.cycles = {a, b};
  const std::string text = host_sim::format_summary(s, false);
  std::printf("%s", text.c_str());
  assert_true(text.find("achieved: over 2 cycle(s), progress 100% of the commanded step, turn 85% of the commanded "
                        "+10.00 deg per cycle (+8.50 deg per cycle)") != std::string::npos);
  host_sim::Summary still;
  still.scenario = "synthetic";
  still.cycles = {a};
  assert_true(host_sim::format_summary(still, false).find("achieved:") == std::string::npos);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(summary_reports_achieved_progress_and_turn_against_the_commanded),
      cmocka_unit_test(servo_ignores_pulses_within_its_deadband_and_follows_larger_ones),
      cmocka_unit_test(servo_response_approaches_a_new_setpoint_as_a_first_order_lag),
      cmocka_unit_test(servo_side_offset_and_scale_shift_the_setpoint),
      cmocka_unit_test(no_pulses_make_the_servo_limp_and_pulses_restore_its_gain),
      cmocka_unit_test(pulse_jitter_is_reproducible_from_its_seed),
      cmocka_unit_test(bad_servo_config_names_the_servo_and_field),
      cmocka_unit_test(mujoco_load_error_is_an_exception_with_its_message),
      cmocka_unit_test(friction_option_reaches_every_foot_contact),
      cmocka_unit_test(timestep_that_does_not_divide_the_tick_is_rejected_by_name),
      cmocka_unit_test(default_gait_is_the_forward_crawl),
      cmocka_unit_test(standing_holds_with_all_feet_down_and_no_drift),
      cmocka_unit_test(physics_step_hook_sees_every_step_before_it_runs),
      cmocka_unit_test(step_fixture_cycle_lifts_each_foot_stays_upright_and_ends_standing_on_four_feet),
      cmocka_unit_test(stop_mid_step_finishes_at_a_transition_point_with_all_feet_down),
      cmocka_unit_test(estop_mid_step_turns_outputs_off_and_servos_go_limp),
      cmocka_unit_test(i2c_fault_triggers_the_shutdown_path),
      cmocka_unit_test(planned_support_tells_the_swing_foot_from_its_diagonal),
      cmocka_unit_test(physics_description_and_floor_tilt_drive_the_model_only),
      cmocka_unit_test(identical_runs_give_identical_csv_bytes_and_realtime_changes_nothing),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
