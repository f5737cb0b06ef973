// MJCF (MuJoCo 2.2 XML) generator: turns a RobotDescription into the simulation model text.
//
// Pure text generation -- this library includes no MuJoCo header (gait/ is MuJoCo-free); the host
// simulation and the tests load the text with libmujoco.
//
// Modelling. Every servo output link is a body on a hinge joint about its servo axis, driven by a
// position actuator (kp, force range as thesis Table 5.1). Each leg's rod hangs from its top bar (a
// body jointed to the upper servo link) by a passive joint (universal by default, see PassiveJoint),
// or (RodMount::kSlides, the host simulation's choice) translates on three slides with every bar a
// tendon, exact for this design's parallelogram pairs (see RodMount).
// The four lower spherical-spherical bars of a leg close onto the rod either as fixed-length spatial
// tendons (`equality tendon`, default, BarModel::kTendons) or as bodies closed by `equality connect`
// (BarModel::kBodies).
// MuJoCo 2.2 measures a tendon equality against the length at qpos0 and computes a connect's second
// anchor at qpos0, so every body is placed at an assembled configuration (`MjcfOptions::placement`,
// default the description's standing pose), and each hinge `ref` is its placement angle, so the
// qpos of a servo joint IS the servo angle.
//
// Element names (stable; the host simulation looks them up with mj_name2id):
//   body     base                      base frame B (origin on the lower-servo pivot plane, z up)
//   joint    base                      free joint of the base (only with BaseMount::kFree)
//   body     servo1_link .. servo6_link  servo output links; frame = B at q = 0 carried by the servo
//   joint    servo1 .. servo6          hinge, qpos = servo angle in rad (description convention)
//   actuator servo1 .. servo6          position actuator, ctrl = commanded servo angle in rad
//   body     leg<i>_top                top bar, i = 1..4; origin at its servo-side pin, +z along it
//   joints   leg<i>_top_x, leg<i>_top_y  its universal joint on the upper servo link: hinges about
//                                      the bar frame's x and y (PassiveJoint::kBall: one ball joint
//                                      leg<i>_top). Every passive joint below is named the same way.
//   body     leg<i>_rod                rod; frame origin at the foot-sphere centre, +z = foot -> top
//   joints   leg<i>_rod_x, leg<i>_rod_y  the rod's joint on the top bar (kBall: leg<i>_rod)
//   <role> = a_upper a_lower b_upper b_lower (the four lower bars of leg i):
//     kTendons: tendon leg<i>_<role> between sites leg<i>_<role>_servo and leg<i>_<role>_rod;
//               equality leg<i>_<role> (type tendon)
//     kBodies:  body leg<i>_<role> with joints like the top bar's; equality leg<i>_<role>
//               (connect of the bar's far end to the rod)
//   geom     foot1 .. foot4            foot spheres (the only colliding geoms besides the floor)
//   site     foot1 .. foot4            foot-sphere centres
//   geom     floor                     plane z = 0 (only with `floor`)
//   key      placement                 qpos = qpos0 (the placement), ctrl = the placement angles
// Indices follow the description: servo k+1 <-> RobotDescription::servos[k], leg i+1 <-> legs[i].
// All other geoms are visual only (contype = conaffinity = 0, group 1) and carry no mass: masses and
// inertias come from explicit <inertial> elements built from the description (tendon bars: half
// their mass at each pin, which is statically exact for a pin-pin bar).
//
// Caller duties: mj_makeData starts with ctrl = 0 (servos 5, 6 would swing from -15 deg to 0), so
// start from the key: mj_resetDataKeyframe(m, d, mj_name2id(m, mjOBJ_KEY, "placement")). MuJoCo's
// default error handler calls exit(): install mju_user_error / mju_user_warning before loading
// (host_sim/mujoco_model.h does).
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "gait/kinematics.h"
#include "gait/robot_description.h"

namespace crawl6::gait::mjcf {

enum class BaseMount { kFree, kFixed };
// How the four lower bars of each leg close onto the rod (the top bar is always a body):
//  kTendons: each bar is a fixed-length spatial tendon with `equality tendon`; its mass is lumped
//            half at each pin. nv = 28 with a free base and universal joints, 16 equality rows.
//  kBodies:  each bar is a body closed by `equality connect` (bar inertia kept; nv = 60, 48
//            equality rows, several times slower per step). Feet agree with kTendons to well
//            under 0.1 mm (docs/measurements.md).
enum class BarModel { kTendons, kBodies };
// Joints of the passive bodies (bars, rods). The spin of a bar or rod about its own axis moves no
// pin and no foot:
//  kUniversal: two hinges perpendicular to the body axis, spin removed (default): 2 DoF less per
//              body (nv 28 instead of 36 with tendon bars), less time per step; the
//              thesis (3.4.1) names those free spins as a source of simulation instability.
//  kBall:      ball joints, spin kept as a free (nearly inertia-less, lightly damped) motion.
enum class PassiveJoint { kBall, kUniversal };
// How each rod hangs from the base:
//  kChain:  through the top bar body and the passive joints above (the closed chains as built).
//  kSlides: three slide joints along the base's x, y, z (the rod translates, never turns in B),
//           closed by three fixed-length tendons: the top bar, and ONE per parallelogram pair
//           (between the upper bar's pins). Exact for this design: each pair from one servo is a
//           vertical parallelogram, so every rod stays vertical for all motor angles and both bars
//           of a pair give the same distance equation (Delta robot); the pair's couple loads the
//           servo's bearing, never its motor (its moment about the vertical servo axis is 0), so
//           only the bars' lumped masses and the rods' (non-existent) tilt inertia differ. All
//           five bars' masses are lumped half at each pin as with kTendons. Needs kTendons and a
//           description whose pairs ARE parallelograms (else std::invalid_argument). nv 24, 12
//           equality rows, 12 bodies (kChain with tendon bars: nv 28, 16 rows, 16 bodies).
//           Joints leg<i>_rod_x/_y/_z; tendons/equalities leg<i>_a, leg<i>_b, leg<i>_top; no
//           leg<i>_top body.
enum class RodMount { kChain, kSlides };
enum class Integrator { kEuler, kImplicit, kRk4 };
// Coulomb friction cone of the contacts. MuJoCo's pyramid (4 edges for condim 3) is the friction
// cone's inscribed square: mu along the contact frame's tangent axes, mu / sqrt(2) at 45 deg to
// them, and for the floor those axes are fixed in the world, so sliding depends on the compass
// heading of the motion. The ellipse is mu in every direction.
enum class FrictionCone { kPyramidal, kElliptic };

// An assembled configuration of the mechanism (e.g. from the forward kinematics): servo angles and,
// per leg, the foot-sphere centre and the unit rod direction (foot -> top), both in B.
struct Placement {
  std::array<double, kServoCount> servo_angle_rad{};
  std::array<Eigen::Vector3d, kLegCount> foot_centre_m{};
  std::array<Eigen::Vector3d, kLegCount> rod_direction{};
};

// The description's standing pose as a Placement, solved by the forward kinematics (the design's
// foot_centre_at_standing_pose_m are rounded to 1 um; an inexact placement shifts the feet by up to
// ~10x that through the closed chains). Throws std::runtime_error if it does not assemble.
Placement standing_placement(const RobotDescription& robot);
// A forward-kinematics solution at q as a Placement, e.g. to start a simulation at a gait's first
// stance instead of the standing pose. Throws std::invalid_argument if the FK did not converge or is
// not on the reference assembly branch (MuJoCo would hold that wrong branch).
Placement placement_from_fk(const MotorAngles& q_rad, const FkResult& fk);

// MuJoCo soft-constraint parameters (see MuJoCo "Solver parameters"): solref = (timeconst, dampratio),
// solimp = (dmin, dmax, width, midpoint, power).
struct SolverParams {
  double timeconst_s = 0.0;  // NaN = auto, 5 * timestep_s
  double dampratio = 1.0;
  std::array<double, 5> solimp{0.9, 0.95, 0.001, 0.5, 2.0};
};

struct MjcfOptions {
  BaseMount base_mount = BaseMount::kFree;
  BarModel bar_model = BarModel::kTendons;
  PassiveJoint passive_joint = PassiveJoint::kUniversal;
  RodMount rod_mount = RodMount::kChain;
  // Collide the foot spheres with the floor through explicit <contact><pair>s (same condim,
  // friction, solref, solimp as the geoms' mix) instead of MuJoCo's broad phase over all bodies;
  // no other geom can touch anything in this model.
  bool explicit_contact_pairs = false;
  // The visual-only capsules and the base plate (massless, never colliding): only pictures need
  // them, and MuJoCo places every geom every step (without them: same physics, fewer poses).
  bool visual_geoms = true;
  // Height of the base origin above the floor (world z). NaN = description's standing_base_height_m,
  // which puts the feet of the standing placement exactly on the floor.
  double base_height_m = std::numeric_limits<double>::quiet_NaN();
  // Full base pose W <- B at qpos0 (e.g. an IK stance's); overrides base_height_m when set.
  std::optional<BasePose> base_pose;
  // Configuration the bodies are placed in (= qpos0). Empty = standing_placement(robot).
  std::optional<Placement> placement;
  // Largest allowed |distance(servo pin, rod pin) - length| at the placement; a larger one means the
  // placement is not assembled and MuJoCo would silently build a different mechanism.
  double assembly_tolerance_m = 1e-5;

  double timestep_s = 1e-4;
  // Euler already integrates joint damping implicitly; MuJoCo 2.2's "implicit" adds the full RNE
  // derivative and costs more than twice as much per step for no gain in this model.
  Integrator integrator = Integrator::kEuler;
  int solver_iterations = 100;
  double solver_tolerance = 1e-10;
  // Elliptic: on the pyramid friction depends on the heading, so the spins' turn per cycle changed
  // as the robot's heading changed; on the ellipse each settles to one figure per cycle. Costs
  // ~20% per step (more Newton iterations); figures in docs/measurements.md.
  FrictionCone cone = FrictionCone::kElliptic;
  double gravity_m_s2 = 9.81;

  bool floor = true;
  double floor_friction = 0.3;          // sliding friction of foot and floor (condim 3)
  // Thesis Table 5.1 floor contact.
  SolverParams contact{0.002, 1.0, {0.99, 0.999, 0.001, 0.1, 2.0}};

  double actuator_kp_nm_per_rad = 5000.0;  // thesis Table 5.1
  double actuator_force_limit_nm = 4.0;    // thesis Table 5.1: the servo's stall torque at 5 V
  // Rotor and gear-train inertia reflected to the servo output; it also keeps the stiff kp stable
  // at the time step (sqrt(kp / armature) * timestep << 1). Assumed, not measured.
  double servo_armature_kg_m2 = 1e-3;
  double servo_damping_nm_s_per_rad = 0.5;  // servo's own velocity damping, assumed
  // Passive joints: with kBall their spin about the bar axis is a free, nearly inertia-less motion;
  // a little armature and damping keep it from drifting without loading the mechanism measurably.
  double passive_armature_kg_m2 = 1e-6;
  double passive_damping_nm_s_per_rad = 1e-4;
  double min_inertia_kg_m2 = 1e-8;      // added to every principal inertia (thin bars have ~0 axial)

  // Closed chains (equality tendon / connect). The steady-state bar-length error under gravity grows
  // with timeconst^2, and the chains amplify it ~40x at the feet: MuJoCo's default 0.02 s leaves
  // the feet centimetres off, the thesis's 0.002 s a tenth of a millimetre (docs/measurements.md).
  // So it is as stiff as the step allows: timeconst >= 2 * timestep is MuJoCo's stability
  // floor (it would clamp silently; we reject), and the auto value 5 * timestep keeps margin.
  // Impedance close to 1 for the same reason.
  SolverParams chain{std::numeric_limits<double>::quiet_NaN(), 1.0, {0.99, 0.999, 0.001, 0.5, 2.0}};
};

// Options' placement and base pose from a solved stance (Kinematics::solve_stance / solve_step), so
// the model starts exactly at that stance with its feet on the floor. Throws std::invalid_argument
// if the stance is not feasible (IkResult::problem() says why).
void place_at_stance(const IkResult& stance, MjcfOptions* options);

// The model as MJCF text. First line: "<!-- generated by crawl6 from robot description <hash>, do not
// edit -->". Throws std::invalid_argument naming the bad option (MjcfOptions.<field>) and its allowed
// range, or the placement leg/link that is not assembled.
std::string generate_mjcf(const RobotDescription& robot, const MjcfOptions& options);

}  // namespace crawl6::gait::mjcf
