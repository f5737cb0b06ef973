// The generated MJCF loaded into libmujoco 2.2: documented names exist, the held model settles to
// the design's feet, a free base stands on the floor, and MuJoCo failures arrive as messages.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gait/kinematics.h"
#include "gait/mjcf/mjcf.h"
#include "gait/robot_description.h"
#include "host_sim/mujoco_model.h"
#include "tests/gait/gait_test_support.h"
#include "tests/support/test_helpers.h"

using crawl6::gait::FkResult;
using crawl6::gait::Kinematics;
using crawl6::gait::kLegCount;
using crawl6::gait::kServoCount;
using crawl6::gait::RobotDescription;
using crawl6::host_sim::DataPtr;
using crawl6::host_sim::id_of;
using crawl6::host_sim::ModelPtr;
using crawl6::host_sim::MujocoError;
// The host simulation's handlers (mju_user_error throws, warnings collected): the same ones the
// simulation runs with.
using MujocoHandlers = crawl6::host_sim::MujocoErrorScope;
using Eigen::Vector3d;
using namespace crawl6::gait::mjcf;

namespace {

using Angles = std::array<double, kServoCount>;
using Feet = std::array<Vector3d, kLegCount>;

const RobotDescription& robot() { return crawl6::gait::test::reference(); }

ModelPtr load(const MjcfOptions& o) {
  try {
    return crawl6::host_sim::load_model_from_xml(generate_mjcf(robot(), o));
  } catch (const MujocoError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fail();
  }
  return nullptr;
}

// Base held in the air, no floor: the feet go wherever the motors put them.
MjcfOptions hanging_options(BarModel bars, PassiveJoint joints = PassiveJoint::kUniversal,
                            RodMount rods = RodMount::kChain) {
  MjcfOptions o;
  o.passive_joint = joints;
  o.rod_mount = rods;
  o.base_mount = BaseMount::kFixed;
  o.floor = false;
  o.base_height_m = 0.5;
  o.bar_model = bars;
  return o;
}

std::string servo(int k) { return "servo" + std::to_string(k + 1); }
std::string foot(int i) { return "foot" + std::to_string(i + 1); }

// Foot-sphere centres (sites foot1..4) in the base frame B.
Feet feet_in_base(const mjModel* m, const mjData* d) {
  const int base = id_of(m, mjOBJ_BODY, "base");
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rotation(d->xmat + 9 * base);
  const Eigen::Map<const Vector3d> origin(d->xpos + 3 * base);
  Feet feet;
  for (int i = 0; i < kLegCount; ++i) {
    const int site = id_of(m, mjOBJ_SITE, foot(i));
    feet[i] = rotation.transpose() * (Eigen::Map<const Vector3d>(d->site_xpos + 3 * site) - origin);
  }
  return feet;
}

struct Settled {
  double settle_s = -1;          // from the command until the feet stopped; -1 = never
  Feet feet;                     // B
  double max_servo_error_rad = 0;
  Angles actual_rad{};           // servo joint angles reached (the actuators give under load)
};

// Ramps the actuators from their present command to `q` over 50 ms (a jump would slam the links
// at the 4 N m force limit), then steps until no foot moves more than 0.2 um in 20 ms, at most 1 s.
Settled hold_and_settle(const mjModel* m, mjData* d, const Angles& q) {
  constexpr double kRampS = 0.05, kWindowS = 0.02, kStillM = 2e-7, kMaxS = 1.0;
  std::array<int, kServoCount> act{}, qadr{};
  Angles from{};
  for (int k = 0; k < kServoCount; ++k) {
    act[k] = id_of(m, mjOBJ_ACTUATOR, servo(k));
    qadr[k] = m->jnt_qposadr[id_of(m, mjOBJ_JOINT, servo(k))];
    from[k] = d->ctrl[act[k]];
  }
  const double t0 = d->time;
  const int window_steps = static_cast<int>(std::lround(kWindowS / m->opt.timestep));
  Feet last = feet_in_base(m, d);
  Settled out;
  for (int step = 1; d->time - t0 < kMaxS; ++step) {
    const double a = std::min(1.0, (d->time - t0) / kRampS);
    for (int k = 0; k < kServoCount; ++k) d->ctrl[act[k]] = from[k] + a * (q[k] - from[k]);
    mj_step(m, d);
    if (step % window_steps != 0) continue;
    const Feet now = feet_in_base(m, d);
    double moved_m = 0;
    for (int i = 0; i < kLegCount; ++i) moved_m = std::max(moved_m, (now[i] - last[i]).norm());
    last = now;
    if (a >= 1.0 && moved_m < kStillM) {
      out.settle_s = d->time - t0;
      break;
    }
  }
  out.feet = feet_in_base(m, d);
  for (int k = 0; k < kServoCount; ++k) {
    out.actual_rad[k] = d->qpos[qadr[k]];
    out.max_servo_error_rad = std::max(out.max_servo_error_rad, std::abs(out.actual_rad[k] - q[k]));
  }
  return out;
}

double max_error_m(const Feet& a, const Feet& b) {
  double e = 0;
  for (int i = 0; i < kLegCount; ++i) e = std::max(e, (a[i] - b[i]).norm());
  return e;
}

Feet design_standing_feet() {
  Feet f;
  for (int i = 0; i < kLegCount; ++i) f[i] = robot().legs[i].foot_centre_at_standing_pose_m;
  return f;
}

const Kinematics& kinematics() {
  static const Kinematics k(robot());
  return k;
}

// Our FK's foot-sphere centres in B at q (must solve on the reference branch).
Feet fk_feet(const Angles& q) {
  const FkResult fk = kinematics().forward(q);
  assert_true(fk.report.converged && fk.assembly_ok);
  Feet f;
  for (int i = 0; i < kLegCount; ++i) f[i] = fk.legs[i].foot_centre_m;
  return f;
}

// Held angle sets inside the limits (servos 1-4 in [-0.5236, 0.5236], 5-6 in [-0.7854, 0.2618]):
// the standing pose, q = 0, and mixed ones up to 0.06 rad from the limits; angle_sets() adds
// uniform random ones (fixed seed).
const std::array<Angles, 6> kAngleSets{{
    {0, 0, 0, 0, -0.2617993877991494, -0.2617993877991494},
    {0, 0, 0, 0, 0, 0},
    {0.3, -0.2, 0.1, -0.4, -0.5, 0.1},
    {-0.5, 0.5, -0.5, 0.5, -0.7, -0.7},
    {0.46, 0.46, 0.46, 0.46, 0.2, -0.1},
    {-0.2, 0.35, 0.0, -0.3, -0.1, -0.6},
}};

std::vector<Angles> angle_sets() {
  std::vector<Angles> sets(kAngleSets.begin(), kAngleSets.end());
  crawl6::gait::test::Rng rng(20261214);
  for (int n = 0; n < 4; ++n) sets.push_back(rng.in_limits(robot()));
  return sets;
}

void documented_names_exist_and_servo_qpos_is_the_servo_angle(void**) {
  MujocoHandlers handlers;
  const ModelPtr m = load(MjcfOptions{});
  assert_int_equal(m->nu, kServoCount);
  // Free base (7) + six hinges + per leg the top bar's and the rod's universal joints (2 x 2).
  assert_int_equal(m->nq, 7 + 6 + 4 * kLegCount);
  assert_int_equal(m->nv, 6 + 6 + 4 * kLegCount);
  assert_int_equal(m->neq, 4 * kLegCount);
  assert_int_equal(m->jnt_type[id_of(m.get(), mjOBJ_JOINT, "base")], mjJNT_FREE);
  assert_near(m->opt.timestep, 1e-4, 1e-15);
  for (int k = 0; k < kServoCount; ++k) {
    const int j = id_of(m.get(), mjOBJ_JOINT, servo(k));
    const int a = id_of(m.get(), mjOBJ_ACTUATOR, servo(k));
    id_of(m.get(), mjOBJ_BODY, servo(k) + "_link");
    assert_int_equal(m->jnt_type[j], mjJNT_HINGE);
    // qpos0 = placement angle, so qpos reads as the servo angle.
    assert_near(m->qpos0[m->jnt_qposadr[j]], robot().standing_pose_rad[k], 1e-12);
    assert_true(m->jnt_limited[j]);
    assert_near(m->jnt_range[2 * j], robot().servos[k].min_angle_rad, 1e-12);
    assert_near(m->jnt_range[2 * j + 1], robot().servos[k].max_angle_rad, 1e-12);
    assert_int_equal(m->actuator_trnid[2 * a], j);
    assert_near(m->actuator_gainprm[mjNGAIN * a], 5000, 1e-9);
    assert_true(m->actuator_forcelimited[a]);
    assert_near(m->actuator_forcerange[2 * a], -4, 1e-12);
    assert_near(m->actuator_forcerange[2 * a + 1], 4, 1e-12);
  }
  static const char* roles[] = {"a_upper", "a_lower", "b_upper", "b_lower", "top"};
  for (int i = 0; i < kLegCount; ++i) {
    const std::string leg = "leg" + std::to_string(i + 1);
    id_of(m.get(), mjOBJ_BODY, leg + "_top");
    id_of(m.get(), mjOBJ_BODY, leg + "_rod");
    for (const char* part : {"_top_x", "_top_y", "_rod_x", "_rod_y"}) {
      assert_int_equal(m->jnt_type[id_of(m.get(), mjOBJ_JOINT, leg + part)], mjJNT_HINGE);
    }
    id_of(m.get(), mjOBJ_SITE, foot(i));
    const int g = id_of(m.get(), mjOBJ_GEOM, foot(i));
    assert_near(m->geom_friction[3 * g], 0.3, 1e-12);
    for (int r = 0; r < 4; ++r) {
      id_of(m.get(), mjOBJ_TENDON, leg + "_" + roles[r]);
      id_of(m.get(), mjOBJ_EQUALITY, leg + "_" + roles[r]);
    }
  }
  id_of(m.get(), mjOBJ_GEOM, "floor");
  // Total mass as in the description (tendon bars lumped at their pins, nothing lost).
  double mass_kg = 0;
  for (int b = 0; b < m->nbody; ++b) mass_kg += m->body_mass[b];
  assert_near(mass_kg, robot().total_mass_kg(), 1e-9);
  assert_near(mass_kg, 1.49, 1e-6);
}

// The host simulation's model (kSlides + contact pairs): sizes, names, mass, no broad-phase geoms.
void slide_model_sizes_names_and_mass(void**) {
  MujocoHandlers handlers;
  MjcfOptions o;
  o.rod_mount = RodMount::kSlides;
  o.explicit_contact_pairs = true;
  const ModelPtr m = load(o);
  // Free base (6) + six hinges + three slides per rod; one tendon per pair and the top bar.
  assert_int_equal(m->nv, 6 + 6 + 3 * kLegCount);
  assert_int_equal(m->neq, 3 * kLegCount);
  assert_int_equal(m->ntendon, 3 * kLegCount);
  assert_int_equal(m->nbody, 1 + 1 + kServoCount + kLegCount);
  assert_int_equal(m->npair, kLegCount);
  for (int g = 0; g < m->ngeom; ++g) assert_true(m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0);
  for (int i = 0; i < kLegCount; ++i) {
    const std::string leg = "leg" + std::to_string(i + 1);
    for (const char* axis : {"_rod_x", "_rod_y", "_rod_z"}) {
      assert_int_equal(m->jnt_type[id_of(m.get(), mjOBJ_JOINT, leg + axis)], mjJNT_SLIDE);
    }
    for (const char* bar : {"_a", "_b", "_top"}) id_of(m.get(), mjOBJ_EQUALITY, leg + bar);
  }
  double mass_kg = 0;
  for (int b = 0; b < m->nbody; ++b) mass_kg += m->body_mass[b];
  assert_near(mass_kg, robot().total_mass_kg(), 1e-9);
  // Without the visual geoms the physics is the same to the bit (0.2 s standing on the floor).
  o.visual_geoms = false;
  const ModelPtr lean = load(o);
  assert_int_equal(lean->ngeom, kLegCount + 1);
  const DataPtr d(mj_makeData(m.get())), d_lean(mj_makeData(lean.get()));
  mj_resetDataKeyframe(m.get(), d.get(), id_of(m.get(), mjOBJ_KEY, "placement"));
  mj_resetDataKeyframe(lean.get(), d_lean.get(), id_of(lean.get(), mjOBJ_KEY, "placement"));
  for (int i = 0; i < 2000; ++i) {
    mj_step(m.get(), d.get());
    mj_step(lean.get(), d_lean.get());
  }
  for (int i = 0; i < m->nq; ++i) assert_true(d->qpos[i] == d_lean->qpos[i]);
}

// Both bar models, hanging, held at the standing pose: feet at the design's (+-0.110, +-0.110, -0.130).
void held_standing_pose_settles_to_the_design_feet(void**) {
  MujocoHandlers handlers;
  for (const BarModel bars : {BarModel::kTendons, BarModel::kBodies}) {
    const ModelPtr m = load(hanging_options(bars));
    const DataPtr d(mj_makeData(m.get()));
    Angles q = robot().standing_pose_rad;
    for (int k = 0; k < kServoCount; ++k) d->ctrl[k] = q[k];
    const Settled s = hold_and_settle(m.get(), d.get(), q);
    const double err_m = max_error_m(s.feet, design_standing_feet());
    std::printf("%s standing pose: max foot error vs design %.4f mm, settled after %.3f s, servo error %.2g rad\n",
                bars == BarModel::kTendons ? "tendons" : "bodies", err_m * 1e3, s.settle_s, s.max_servo_error_rad);
    assert_true(s.settle_s > 0);
    assert_true(err_m < 1e-3);
    assert_true(MujocoHandlers::warnings().empty());
  }
}

// The heart of the model check: for both bar models, the motors are held at each angle set in turn
// (base fixed, hanging) and MuJoCo's settled foot-sphere centres must match our FK within 1 mm.
void held_angle_sets_settle_to_the_fk_feet_within_1mm(void**) {
  MujocoHandlers handlers;
  struct Variant {
    const char* name;
    BarModel bars;
    PassiveJoint joints;
    RodMount rods;
  };
  for (const Variant& v : {Variant{"tendons+universal", BarModel::kTendons, PassiveJoint::kUniversal, RodMount::kChain},
                           Variant{"tendons+ball", BarModel::kTendons, PassiveJoint::kBall, RodMount::kChain},
                           Variant{"bodies+universal", BarModel::kBodies, PassiveJoint::kUniversal, RodMount::kChain},
                           Variant{"tendons+slides", BarModel::kTendons, PassiveJoint::kUniversal, RodMount::kSlides}}) {
    const ModelPtr m = load(hanging_options(v.bars, v.joints, v.rods));
    const DataPtr d(mj_makeData(m.get()));
    mj_resetDataKeyframe(m.get(), d.get(), id_of(m.get(), mjOBJ_KEY, "placement"));
    const std::vector<Angles> sets = angle_sets();
    for (size_t set = 0; set < sets.size(); ++set) {
      const Settled s = hold_and_settle(m.get(), d.get(), sets[set]);
      const double err_m = max_error_m(s.feet, fk_feet(sets[set]));
      // The chain model alone: FK at the angles the servos actually reached under load.
      const double chain_err_m = max_error_m(s.feet, fk_feet(s.actual_rad));
      std::printf("%s set %zu: max foot error vs FK %.4f mm (vs FK at the reached angles %.4f mm), settled after "
                  "%.3f s, servo error %.2g rad\n",
                  v.name, set, err_m * 1e3, chain_err_m * 1e3, s.settle_s, s.max_servo_error_rad);
      assert_true(s.settle_s > 0);
      assert_true(err_m < 1e-3);
      assert_true(chain_err_m < 1e-4);
    }
    assert_true(MujocoHandlers::warnings().empty());
  }
}

// A model placed at an FK pose starts there (qpos0 = those angles) and stays there when held.
void model_placed_at_an_fk_pose_holds_it(void**) {
  MujocoHandlers handlers;
  const Angles& q = kAngleSets[3];
  MjcfOptions o = hanging_options(BarModel::kTendons);
  o.placement = placement_from_fk(q, kinematics().forward(q));
  const ModelPtr m = load(o);
  for (int k = 0; k < kServoCount; ++k) {
    assert_near(m->qpos0[m->jnt_qposadr[id_of(m.get(), mjOBJ_JOINT, servo(k))]], q[k], 1e-12);
  }
  const DataPtr d(mj_makeData(m.get()));
  mj_forward(m.get(), d.get());
  assert_true(max_error_m(feet_in_base(m.get(), d.get()), fk_feet(q)) < 1e-9);
  for (int k = 0; k < kServoCount; ++k) d->ctrl[k] = q[k];
  const Settled s = hold_and_settle(m.get(), d.get(), q);
  const double err_m = max_error_m(s.feet, fk_feet(q));
  std::printf("placed at set 3: max foot error vs FK %.4f mm after %.3f s\n", err_m * 1e3, s.settle_s);
  assert_true(err_m < 1e-3);
}

// Default model (free base, floor): it stands still at the standing height, level, four feet down.
void check_free_base_stands(const MjcfOptions& o, const char* label) {
  std::printf("%s: ", label);
  const ModelPtr m = load(o);
  const DataPtr d(mj_makeData(m.get()));
  // The key holds the placement: qpos0 and ctrl = standing angles.
  mj_resetDataKeyframe(m.get(), d.get(), id_of(m.get(), mjOBJ_KEY, "placement"));
  for (int i = 0; i < m->nq; ++i) assert_true(d->qpos[i] == m->qpos0[i]);
  for (int k = 0; k < kServoCount; ++k) {
    assert_near(d->ctrl[id_of(m.get(), mjOBJ_ACTUATOR, servo(k))], robot().standing_pose_rad[k], 1e-15);
  }
  const int n = static_cast<int>(std::lround(0.5 / m->opt.timestep));
  for (int i = 0; i < n; ++i) mj_step(m.get(), d.get());
  const int base_q = m->jnt_qposadr[id_of(m.get(), mjOBJ_JOINT, "base")];
  const double* pose = d->qpos + base_q;  // x y z, quaternion w x y z
  std::printf("free base after 0.5 s: xyz %.6f %.6f %.6f m, quat w %.8f, %d contacts\n", pose[0], pose[1], pose[2],
              pose[3], d->ncon);
  assert_near(pose[0], 0.0, 1e-4);
  assert_near(pose[1], 0.0, 1e-4);
  // Sinks only by the contact softness (tens of um).
  assert_near(pose[2], robot().standing_base_height_m, 2e-4);
  assert_true(pose[3] > std::cos(0.5 * 1e-3));  // tilted / yawed by less than 1 mrad
  assert_int_equal(d->ncon, kLegCount);
  const int floor = id_of(m.get(), mjOBJ_GEOM, "floor");
  for (int c = 0; c < d->ncon; ++c) assert_true(d->contact[c].geom1 == floor || d->contact[c].geom2 == floor);
  assert_true(MujocoHandlers::warnings().empty());
}

void free_base_stands_on_the_floor(void**) {
  MujocoHandlers handlers;
  check_free_base_stands(MjcfOptions{}, "chains + broad phase");
  MjcfOptions o;
  o.rod_mount = RodMount::kSlides;
  o.explicit_contact_pairs = true;
  check_free_base_stands(o, "slides + contact pairs (host simulation)");
}

// Placed at a solved non-standing stance (feet moved 1-2 cm, base tilted by the IK), the free robot
// starts with its feet on the floor and stays in that pose: the stance in MuJoCo is the IK's stance.
void free_base_placed_at_an_ik_stance_stays_there(void**) {
  MujocoHandlers handlers;
  const std::array<Eigen::Vector2d, kLegCount> contacts_xy_m{
      {{0.125, 0.105}, {-0.100, 0.120}, {-0.115, -0.100}, {0.100, -0.120}}};
  const auto feet_world = crawl6::gait::feet_on_floor(contacts_xy_m, robot().rod.foot_radius_m);
  const crawl6::gait::IkResult stance = kinematics().solve_stance(feet_world);
  assert_true(stance.feasible());
  MjcfOptions o;
  place_at_stance(stance, &o);
  const ModelPtr m = load(o);
  const DataPtr d(mj_makeData(m.get()));
  mj_resetDataKeyframe(m.get(), d.get(), id_of(m.get(), mjOBJ_KEY, "placement"));
  const int n = static_cast<int>(std::lround(0.5 / m->opt.timestep));
  for (int i = 0; i < n; ++i) mj_step(m.get(), d.get());
  const int base = id_of(m.get(), mjOBJ_BODY, "base");
  const Vector3d base_m = Eigen::Map<const Vector3d>(d->xpos + 3 * base);
  const Eigen::Matrix3d base_rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * base);
  const double drift_m = (base_m - stance.base.position_m).norm();
  const double turn_rad = Eigen::AngleAxisd(base_rotation.transpose() * stance.base.rotation).angle();
  double foot_drift_m = 0;
  for (int i = 0; i < kLegCount; ++i) {
    const Vector3d f = Eigen::Map<const Vector3d>(d->site_xpos + 3 * id_of(m.get(), mjOBJ_SITE, foot(i)));
    foot_drift_m = std::max(foot_drift_m, (f - feet_world[i]).norm());
  }
  std::printf("free base at an IK stance after 0.5 s: base moved %.4f mm, turned %.2g rad, feet moved %.4f mm, "
              "%d contacts\n", drift_m * 1e3, turn_rad, foot_drift_m * 1e3, d->ncon);
  assert_true(drift_m < 2e-4);
  assert_true(turn_rad < 1e-3);
  assert_true(foot_drift_m < 2e-4);
  assert_int_equal(d->ncon, kLegCount);
  assert_true(MujocoHandlers::warnings().empty());
}

// mj_loadXML reports a broken generated model in its error buffer; it arrives as an exception with
// MuJoCo's message naming the culprit, not as exit().
void load_error_is_a_message_not_an_exit(void**) {
  MujocoHandlers handlers;
  std::string xml = generate_mjcf(robot(), MjcfOptions{});
  const std::string target = "joint=\"servo3\"";
  xml.replace(xml.find(target), target.size(), "joint=\"servo9\"");
  std::string error;
  try {
    crawl6::host_sim::load_model_from_xml(xml);
  } catch (const MujocoError& e) {
    error = e.what();
  }
  std::printf("MuJoCo load error as text: %s\n", error.c_str());
  assert_true(error.find("unknown transmission target 'servo9'") != std::string::npos);
}

// mju_error (MuJoCo's fatal path, exit() by default) reaches our handler and becomes an exception;
// warnings (here a NaN state, which MuJoCo resets) are collected as text.
void mujoco_errors_throw_and_warnings_are_collected(void**) {
  MujocoHandlers handlers;
  bool thrown = false;
  try {
    mju_error("deliberate test error");
  } catch (const MujocoError& e) {
    thrown = std::string(e.what()) == "MuJoCo error: deliberate test error";
  }
  assert_true(thrown);
  const ModelPtr m = load(hanging_options(BarModel::kTendons));
  const DataPtr d(mj_makeData(m.get()));
  d->qpos[0] = std::numeric_limits<double>::quiet_NaN();
  mj_step(m.get(), d.get());
  assert_true(MujocoHandlers::warnings().find("Nan, Inf or huge value in QPOS") != std::string::npos);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(documented_names_exist_and_servo_qpos_is_the_servo_angle),
      cmocka_unit_test(slide_model_sizes_names_and_mass),
      cmocka_unit_test(held_standing_pose_settles_to_the_design_feet),
      cmocka_unit_test(held_angle_sets_settle_to_the_fk_feet_within_1mm),
      cmocka_unit_test(model_placed_at_an_fk_pose_holds_it),
      cmocka_unit_test(free_base_stands_on_the_floor),
      cmocka_unit_test(free_base_placed_at_an_ik_stance_stays_there),
      cmocka_unit_test(load_error_is_a_message_not_an_exit),
      cmocka_unit_test(mujoco_errors_throw_and_warnings_are_collected),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
