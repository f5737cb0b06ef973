// MJCF generator: places every body of the crawl6 mechanism at an assembled configuration and writes
// the MuJoCo 2.2 XML (see mjcf.h for the modelling and the element names).
#include "gait/mjcf/mjcf.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <Eigen/Geometry>

namespace crawl6::gait::mjcf {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// Shortest round-trip decimal, independent of the C locale (a "," decimal separator would make the
// XML unreadable to MuJoCo).
std::string num(double value) {
  if (value == 0.0) return "0";  // also folds -0
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::general);
  return std::string(buf, res.ptr);
}

std::string vec(const Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string quat(const Matrix3d& rotation) {
  const Quaterniond q(rotation);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// A rigid frame in B: rotation (columns = frame axes in B) and origin.
struct Frame {
  Matrix3d rotation = Matrix3d::Identity();
  Vector3d origin = Vector3d::Zero();
};

// A frame at `origin` whose +z is `z_axis` (unit); x is fixed by the B axis least parallel to it, so
// the result is deterministic.
Frame frame_along(const Vector3d& origin, const Vector3d& z_axis) {
  const Vector3d z = z_axis.normalized();
  const int least = (std::abs(z.x()) <= std::abs(z.y()) && std::abs(z.x()) <= std::abs(z.z())) ? 0
                    : (std::abs(z.y()) <= std::abs(z.z()))                                     ? 1
                                                                                               : 2;
  const Vector3d helper = Vector3d::Unit(least);
  const Vector3d x = (helper - helper.dot(z) * z).normalized();
  Frame f;
  f.rotation.col(0) = x;
  f.rotation.col(1) = z.cross(x);
  f.rotation.col(2) = z;
  f.origin = origin;
  return f;
}

// pos="..." quat="..." of `child` relative to `parent`.
std::string relative_pose(const Frame& parent, const Frame& child) {
  const Vector3d pos = parent.rotation.transpose() * (child.origin - parent.origin);
  const Matrix3d rot = parent.rotation.transpose() * child.rotation;
  return "pos=\"" + vec(pos) + "\" quat=\"" + quat(rot) + "\"";
}

std::string solver_attrs(const SolverParams& p) {
  std::string s = "solref=\"" + num(p.timeconst_s) + " " + num(p.dampratio) + "\" solimp=\"";
  for (size_t i = 0; i < p.solimp.size(); ++i) s += (i ? " " : "") + num(p.solimp[i]);
  return s + "\"";
}

[[noreturn]] void bad_option(const std::string& field, const std::string& allowed, double got) {
  throw std::invalid_argument("MjcfOptions." + field + ": must be " + allowed + ", got " + num(got));
}

void require_range(const std::string& field, double value, double lo, double hi, bool lo_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) && value <= hi;
  if (!ok) bad_option(field, std::string(lo_open ? "in (" : "in [") + num(lo) + ", " + num(hi) + "]", value);
}

void check_solver(const std::string& field, const SolverParams& p, double timestep_s) {
  // MuJoCo silently raises timeconst to 2 * timestep (mjDSBL_REFSAFE); reject instead so the model
  // is what the options say.
  require_range(field + ".timeconst_s", p.timeconst_s, 2.0 * timestep_s, 1.0, false);
  require_range(field + ".dampratio", p.dampratio, 0.0, 10.0, true);
  require_range(field + ".solimp[0]", p.solimp[0], 0.0, p.solimp[1], true);
  require_range(field + ".solimp[1]", p.solimp[1], p.solimp[0], 0.9999, false);
  require_range(field + ".solimp[2]", p.solimp[2], 0.0, 1.0, true);
  require_range(field + ".solimp[3]", p.solimp[3], 0.0, 1.0, true);
  require_range(field + ".solimp[4]", p.solimp[4], 1.0, 10.0, false);
}

// The options with auto values (NaN) resolved.
MjcfOptions resolved(MjcfOptions o) {
  if (std::isnan(o.chain.timeconst_s)) o.chain.timeconst_s = 5.0 * o.timestep_s;
  if (std::isnan(o.contact.timeconst_s)) o.contact.timeconst_s = 5.0 * o.timestep_s;
  return o;
}

void validate(const MjcfOptions& o) {
  require_range("timestep_s", o.timestep_s, 0.0, 0.01, true);
  if (o.solver_iterations < 1 || o.solver_iterations > 10000) {
    bad_option("solver_iterations", "in [1, 10000]", o.solver_iterations);
  }
  require_range("solver_tolerance", o.solver_tolerance, 0.0, 1e-3, false);
  require_range("gravity_m_s2", o.gravity_m_s2, 0.0, 100.0, false);
  if (!std::isnan(o.base_height_m)) require_range("base_height_m", o.base_height_m, -10.0, 10.0, false);
  if (o.base_pose) {
    const Matrix3d& r = o.base_pose->rotation;
    const double orthonormality = (r.transpose() * r - Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(orthonormality < 1e-9) || !(r.determinant() > 0)) {
      throw std::invalid_argument("MjcfOptions.base_pose.rotation: must be a rotation matrix (orthonormal, det +1), "
                                  "|R^T R - I| = " + num(orthonormality));
    }
    for (int a = 0; a < 3; ++a) {
      require_range("base_pose.position_m[" + std::to_string(a) + "]", o.base_pose->position_m[a], -100.0, 100.0, false);
    }
  }
  require_range("assembly_tolerance_m", o.assembly_tolerance_m, 0.0, 0.01, true);
  require_range("floor_friction", o.floor_friction, 0.0, 10.0, false);
  require_range("actuator_kp_nm_per_rad", o.actuator_kp_nm_per_rad, 0.0, 1e6, true);
  require_range("actuator_force_limit_nm", o.actuator_force_limit_nm, 0.0, 1e3, true);
  require_range("servo_armature_kg_m2", o.servo_armature_kg_m2, 0.0, 1.0, false);
  require_range("servo_damping_nm_s_per_rad", o.servo_damping_nm_s_per_rad, 0.0, 1e3, false);
  require_range("passive_armature_kg_m2", o.passive_armature_kg_m2, 0.0, 1.0, false);
  require_range("passive_damping_nm_s_per_rad", o.passive_damping_nm_s_per_rad, 0.0, 1e3, false);
  require_range("min_inertia_kg_m2", o.min_inertia_kg_m2, 0.0, 1e-3, true);
  check_solver("contact", o.contact, o.timestep_s);
  check_solver("chain", o.chain, o.timestep_s);
  if (o.rod_mount == RodMount::kSlides && o.bar_model != BarModel::kTendons) {
    throw std::invalid_argument("MjcfOptions.rod_mount = kSlides needs bar_model = kTendons");
  }
}

const char* integrator_name(Integrator i) {
  switch (i) {
    case Integrator::kEuler: return "Euler";
    case Integrator::kRk4: return "RK4";
    case Integrator::kImplicit: break;
  }
  return "implicit";
}

std::string servo_name(int servo_idx) { return "servo" + std::to_string(servo_idx + 1); }
std::string leg_prefix(int leg_idx) { return "leg" + std::to_string(leg_idx + 1); }

// Everything the writer needs, in B, at the placement.
struct PlacedRobot {
  std::array<Frame, kServoCount> servo;                              // servo link frames
  std::array<std::array<Frame, kLinksPerLeg>, kLegCount> link;       // bar frames (+z along bar)
  std::array<std::array<double, kLinksPerLeg>, kLegCount> pin_distance_m{};  // at the placement
  std::array<Frame, kLegCount> rod;                                  // rod frames (origin = foot)
};

// A body part for composite inertials: mass at `com` with `inertia` about it (body frame).
struct MassPart {
  Vector3d com;
  double mass_kg;
  Matrix3d inertia;
};

PlacedRobot place(const RobotDescription& robot, const Placement& pl, double tolerance_m, bool slides) {
  PlacedRobot out;
  for (int k = 0; k < kServoCount; ++k) {
    const ServoDescription& s = robot.servos[k];
    out.servo[k].rotation = Eigen::AngleAxisd(pl.servo_angle_rad[k], s.axis.normalized()).toRotationMatrix();
    out.servo[k].origin = s.axis_point_m;
  }
  for (int i = 0; i < kLegCount; ++i) {
    const LegDescription& leg = robot.legs[i];
    const Vector3d u = pl.rod_direction[i].normalized();
    if (!std::isfinite(u.squaredNorm()) || std::abs(pl.rod_direction[i].norm() - 1.0) > 1e-6) {
      throw std::invalid_argument("MjcfOptions.placement.rod_direction[" + std::to_string(i) +
                                  "]: must be a unit vector, got norm " + num(pl.rod_direction[i].norm()));
    }
    out.rod[i] = frame_along(pl.foot_centre_m[i], u);
    for (int j = 0; j < kLinksPerLeg; ++j) {
      const LinkDescription& link = leg.links[j];
      const Frame& servo = out.servo[link.servo_idx];
      const Vector3d servo_pin = servo.origin + servo.rotation * (link.servo_point_at_q0_m - servo.origin);
      const Vector3d rod_pin = pl.foot_centre_m[i] + link.rod_s_m * u;
      const double distance_m = (rod_pin - servo_pin).norm();
      if (!(std::abs(distance_m - link.length_m) <= tolerance_m)) {
        throw std::invalid_argument(
            "MjcfOptions.placement: leg " + std::to_string(leg.number) + " link " + link.name +
            " is not assembled: pin distance " + num(distance_m) + " m vs length " + num(link.length_m) +
            " m (tolerance " + num(tolerance_m) + " m)");
      }
      out.link[i][j] = frame_along(servo_pin, rod_pin - servo_pin);
      out.pin_distance_m[i][j] = distance_m;
    }
    if (!slides) continue;
    // A translating rod is exact only if each pair is a parallelogram whose sides stay parallel to
    // the rod for every servo angle: equal lengths, servo-pin offset = rod-pin offset, along the
    // servo axis (so the servo's rotation keeps it) and along the rod.
    for (const int upper : {kAUpper, kBUpper}) {
      const LinkDescription& up = leg.links[upper];
      const LinkDescription& lo = leg.links[upper + 1];
      const Vector3d servo_offset = up.servo_point_at_q0_m - lo.servo_point_at_q0_m;
      const Vector3d rod_offset = (up.rod_s_m - lo.rod_s_m) * u;
      const Vector3d axis = robot.servos[up.servo_idx].axis.normalized();
      const double worst_m = std::max({std::abs(up.length_m - lo.length_m), (servo_offset - rod_offset).norm(),
                                       servo_offset.cross(axis).norm()});
      if (up.servo_idx != lo.servo_idx || !(worst_m <= tolerance_m)) {
        throw std::invalid_argument("MjcfOptions.rod_mount = kSlides: leg " + std::to_string(leg.number) + " links " +
                                    up.name + "/" + lo.name +
                                    " are not a parallelogram along the servo axis and the rod (off by " +
                                    num(worst_m) + " m, tolerance " + num(tolerance_m) + " m); use kChain");
      }
    }
  }
  return out;
}

class Writer {
 public:
  Writer(const RobotDescription& robot, const MjcfOptions& o, const Placement& pl)
      : robot_(robot), o_(o), pl_(pl), placed_(place(robot, pl, o.assembly_tolerance_m, o.rod_mount == RodMount::kSlides)) {}

  std::string run() {
    x_ << "<!-- generated by crawl6 from robot description " << robot_.content_hash
       << ", do not edit -->\n";
    // File name only: the same description gives the same text wherever it is checked out.
    const std::string file = robot_.source.substr(robot_.source.find_last_of('/') + 1);
    x_ << "<!-- source: " << xml_escape(comment_safe(file)) << "; crawl6::gait::mjcf::generate_mjcf -->\n";
    x_ << "<mujoco model=\"" << xml_escape(robot_.name) << "\">\n";
    // inertiafromgeom=false: the description's masses are the truth; geoms are visual or contact.
    x_ << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
    x_ << "  <option timestep=\"" << num(o_.timestep_s) << "\" integrator=\"" << integrator_name(o_.integrator)
       << "\" solver=\"Newton\" iterations=\"" << o_.solver_iterations << "\" tolerance=\""
       << num(o_.solver_tolerance) << "\" gravity=\"0 0 " << num(-o_.gravity_m_s2)
       << "\" cone=\"" << (o_.cone == FrictionCone::kElliptic ? "elliptic" : "pyramidal") << "\"/>\n";
    // 16 connects x 3 rows + 6 limits + 4 feet x 4 pyramid rows is ~70 rows; leave headroom.
    x_ << "  <size njmax=\"400\" nconmax=\"64\"/>\n";
    write_defaults();
    x_ << "  <worldbody>\n";
    if (o_.floor) {
      x_ << "    <light name=\"sun\" pos=\"0 0 2\" dir=\"0 0 -1\" directional=\"true\"/>\n";
      x_ << "    <geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\" contype=\"0\" conaffinity=\""
         << (o_.explicit_contact_pairs ? 0 : 1) << "\" "
            "condim=\"3\" friction=\""
         << num(o_.floor_friction) << " 0 0\" " << solver_attrs(o_.contact) << " rgba=\"0.8 0.8 0.8 1\"/>\n";
    }
    write_base();
    x_ << "  </worldbody>\n";
    write_contact_pairs();
    write_tendons();
    write_equalities();
    write_actuators();
    write_keyframe();
    x_ << "</mujoco>\n";
    return x_.str();
  }

 private:
  // "--" may not appear inside an XML comment.
  static std::string comment_safe(std::string s) {
    for (size_t p; (p = s.find("--")) != std::string::npos;) s.replace(p, 2, "- -");
    return s;
  }

  void write_defaults() {
    x_ << "  <default>\n";
    x_ << "    <geom contype=\"0\" conaffinity=\"0\" group=\"1\" rgba=\"0.6 0.6 0.7 1\"/>\n";
    x_ << "    <joint armature=\"" << num(o_.passive_armature_kg_m2) << "\" damping=\""
       << num(o_.passive_damping_nm_s_per_rad) << "\"/>\n";
    x_ << "    <equality " << solver_attrs(o_.chain) << "/>\n";
    x_ << "  </default>\n";
  }

  bool slides() const { return o_.rod_mount == RodMount::kSlides; }
  // A bar without a body: its mass lumped half at each pin.
  bool tendon_bar(int j) const { return o_.bar_model == BarModel::kTendons && (j != kTop || slides()); }
  // A bar closed by a tendon equality; with slides one per parallelogram pair (its upper bar).
  bool has_tendon(int j) const {
    return tendon_bar(j) && (!slides() || j == kAUpper || j == kBUpper || j == kTop);
  }
  std::string tendon_name(int i, int j) const {
    if (!slides()) return leg_prefix(i) + "_" + robot_.legs[i].links[j].name;
    return leg_prefix(i) + (j == kAUpper ? "_a" : j == kBUpper ? "_b" : "_top");
  }

  // <inertial> of the parts combined about their common CoM, plus min_inertia on the diagonal (a thin
  // bar's axial inertia is ~0, which MuJoCo rejects or integrates badly).
  std::string inertial(const std::vector<MassPart>& parts) {
    double mass_kg = 0.0;
    Vector3d com = Vector3d::Zero();
    for (const MassPart& p : parts) {
      mass_kg += p.mass_kg;
      com += p.mass_kg * p.com;
    }
    com /= mass_kg;
    Matrix3d inertia = Matrix3d::Zero();
    for (const MassPart& p : parts) {
      const Vector3d r = p.com - com;
      inertia += p.inertia + p.mass_kg * (r.squaredNorm() * Matrix3d::Identity() - r * r.transpose());
    }
    inertia += o_.min_inertia_kg_m2 * Matrix3d::Identity();
    return "<inertial pos=\"" + vec(com) + "\" mass=\"" + num(mass_kg) + "\" fullinertia=\"" +
           num(inertia(0, 0)) + " " + num(inertia(1, 1)) + " " + num(inertia(2, 2)) + " " + num(inertia(0, 1)) +
           " " + num(inertia(0, 2)) + " " + num(inertia(1, 2)) + "\"/>";
  }

  void write_base() {
    Frame world_from_base;
    if (o_.base_pose) {
      world_from_base.rotation = o_.base_pose->rotation;
      world_from_base.origin = o_.base_pose->position_m;
    } else {
      world_from_base.origin.z() = std::isnan(o_.base_height_m) ? robot_.standing_base_height_m : o_.base_height_m;
    }
    const BaseDescription& b = robot_.base;
    x_ << "    <body name=\"base\" " << relative_pose(Frame{}, world_from_base) << ">\n";
    if (o_.base_mount == BaseMount::kFree) x_ << "      <freejoint name=\"base\"/>\n";
    x_ << "      " << inertial({{b.com_m, b.mass_kg, b.inertia_diag_kg_m2.asDiagonal()}}) << "\n";
    if (o_.visual_geoms) x_ << "      <geom name=\"base_plate\" type=\"cylinder\" size=\"0.09 0.005\" pos=\"0 0 0.03\"/>\n";
    for (int k = 0; k < kServoCount; ++k) write_servo(k);
    if (slides()) {
      for (int i = 0; i < kLegCount; ++i) write_rod(i, Frame{});
    }
    x_ << "    </body>\n";
  }

  void write_servo(int k) {
    const ServoDescription& s = robot_.servos[k];
    const Frame& f = placed_.servo[k];
    const std::string name = servo_name(k);
    const Frame base;  // B itself
    x_ << "      <body name=\"" << name << "_link\" " << relative_pose(base, f) << ">\n";
    // ref = placement angle: qpos0 (the placement) then reads as the servo angle itself.
    x_ << "        <joint name=\"" << name << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << vec(s.axis.normalized())
       << "\" ref=\"" << num(pl_.servo_angle_rad[k]) << "\" limited=\"true\" range=\"" << num(s.min_angle_rad)
       << " " << num(s.max_angle_rad) << "\" armature=\"" << num(o_.servo_armature_kg_m2) << "\" damping=\""
       << num(o_.servo_damping_nm_s_per_rad) << "\"/>\n";
    // Servo link frame = B at q = 0 turned with the servo, so q = 0 data apply after a shift.
    std::vector<MassPart> parts{{s.link_com_at_q0_m - s.axis_point_m, s.link_mass_kg,
                                 s.link_inertia_diag_kg_m2.asDiagonal()}};
    for (int i = 0; i < kLegCount; ++i) {
      for (int j = 0; j < kLinksPerLeg; ++j) {
        const LinkDescription& link = robot_.legs[i].links[j];
        if (link.servo_idx != k) continue;
        const Vector3d pin = link.servo_point_at_q0_m - s.axis_point_m;
        if (o_.visual_geoms) x_ << "        <geom type=\"capsule\" size=\"0.003\" fromto=\"0 0 0 " << vec(pin) << "\"/>\n";
        if (has_tendon(j)) {
          x_ << "        <site name=\"" << tendon_name(i, j) << "_servo\" pos=\"" << vec(pin) << "\" size=\"0.002\"/>\n";
        }
        if (tendon_bar(j)) parts.push_back({pin, link.mass_kg / 2, Matrix3d::Zero()});
      }
    }
    x_ << "        " << inertial(parts) << "\n";
    for (int i = 0; i < kLegCount; ++i) {
      for (int j = 0; j < kLinksPerLeg; ++j) {
        if (robot_.legs[i].links[j].servo_idx == k && !tendon_bar(j)) write_link(i, j, f);
      }
    }
    x_ << "      </body>\n";
  }

  // The joint of a passive body (bar or rod, +z along it) at `pos`: a ball, or two hinges about the
  // body's x and y (a Cardan joint: singular only if the body turned 90 deg from its placement
  // about y, far outside the mechanism's range) without the spin about +z, which moves nothing.
  void write_passive_joint(const char* indent, const std::string& name, const std::string& pos) {
    if (o_.passive_joint == PassiveJoint::kBall) {
      x_ << indent << "<joint name=\"" << name << "\" type=\"ball\" pos=\"" << pos << "\"/>\n";
      return;
    }
    x_ << indent << "<joint name=\"" << name << "_x\" type=\"hinge\" axis=\"1 0 0\" pos=\"" << pos << "\"/>\n";
    x_ << indent << "<joint name=\"" << name << "_y\" type=\"hinge\" axis=\"0 1 0\" pos=\"" << pos << "\"/>\n";
  }

  void write_link(int i, int j, const Frame& parent) {
    const LinkDescription& link = robot_.legs[i].links[j];
    const Frame& f = placed_.link[i][j];
    const std::string name = leg_prefix(i) + "_" + link.name;
    const double len = link.length_m;
    const double transverse = link.mass_kg * len * len / 12.0;  // thin uniform bar about its middle
    x_ << "        <body name=\"" << name << "\" " << relative_pose(parent, f) << ">\n";
    write_passive_joint("          ", name, "0 0 0");
    x_ << "          " << inertial({{Vector3d(0, 0, len / 2), link.mass_kg, Vector3d(transverse, transverse, 0).asDiagonal()}})
       << "\n";
    if (o_.visual_geoms) x_ << "          <geom type=\"capsule\" size=\"" << num(std::max(link.capsule_radius_m, 1e-3))
       << "\" fromto=\"0 0 0 0 0 " << num(len) << "\"/>\n";
    if (j == kTop) write_rod(i, f);
    x_ << "        </body>\n";
  }

  // The rod, child of its top bar (kChain) or of the base (kSlides, `parent` = B).
  void write_rod(int i, const Frame& parent) {
    const RodDescription& rod = robot_.rod;
    const std::string leg = leg_prefix(i);
    const std::string foot = "foot" + std::to_string(i + 1);
    const double top_s = robot_.legs[i].links[kTop].rod_s_m;
    x_ << "          <body name=\"" << leg << "_rod\" " << relative_pose(parent, placed_.rod[i]) << ">\n";
    if (slides()) {
      // Slides along B's axes, written in the rod frame.
      const char* const axis_name[3] = {"x", "y", "z"};
      for (int a = 0; a < 3; ++a) {
        x_ << "            <joint name=\"" << leg << "_rod_" << axis_name[a] << "\" type=\"slide\" axis=\""
           << vec(placed_.rod[i].rotation.transpose().col(a)) << "\" pos=\"0 0 0\"/>\n";
      }
    } else {
      write_passive_joint("            ", leg + "_rod", "0 0 " + num(top_s));
    }
    std::vector<MassPart> parts{
        {Vector3d(0, 0, rod.com_rod_s_m), rod.mass_kg,
         Vector3d(rod.inertia_transverse_kg_m2, rod.inertia_transverse_kg_m2, rod.inertia_axial_kg_m2).asDiagonal()}};
    for (int j = 0; j < kLinksPerLeg; ++j) {
      if (!tendon_bar(j)) continue;
      const LinkDescription& link = robot_.legs[i].links[j];
      if (has_tendon(j)) {
        x_ << "            <site name=\"" << tendon_name(i, j) << "_rod\" pos=\"0 0 " << num(link.rod_s_m)
           << "\" size=\"0.002\"/>\n";
      }
      parts.push_back({Vector3d(0, 0, link.rod_s_m), link.mass_kg / 2, Matrix3d::Zero()});
    }
    x_ << "            " << inertial(parts) << "\n";
    if (o_.visual_geoms) x_ << "            <geom type=\"capsule\" size=\"" << num(std::max(rod.capsule_radius_m, 1e-3)) << "\" fromto=\"0 0 "
       << num(rod.foot_radius_m) << " 0 0 " << num(rod.length_m) << "\"/>\n";
    x_ << "            <geom name=\"" << foot << "\" type=\"sphere\" size=\"" << num(rod.foot_radius_m)
       << "\" contype=\"" << (o_.explicit_contact_pairs ? 0 : 1)
       << "\" conaffinity=\"0\" condim=\"3\" group=\"0\" friction=\"" << num(o_.floor_friction)
       << " 0 0\" " << solver_attrs(o_.contact) << " rgba=\"0.2 0.2 0.2 1\"/>\n";
    x_ << "            <site name=\"" << foot << "\" pos=\"0 0 0\" size=\"0.002\"/>\n";
    x_ << "          </body>\n";
  }

  // Foot-floor pairs with the parameters MuJoCo would mix from the two geoms (friction: the max of
  // each, both floor_friction for sliding and 0 otherwise; equal solref/solimp).
  void write_contact_pairs() {
    if (!o_.explicit_contact_pairs || !o_.floor) return;
    x_ << "  <contact>\n";
    for (int i = 0; i < kLegCount; ++i) {
      x_ << "    <pair geom1=\"foot" << i + 1 << "\" geom2=\"floor\" condim=\"3\" friction=\"" << num(o_.floor_friction)
         << " " << num(o_.floor_friction) << " 0 0 0\" " << solver_attrs(o_.contact) << "/>\n";
    }
    x_ << "  </contact>\n";
  }

  void write_tendons() {
    if (o_.bar_model != BarModel::kTendons) return;
    x_ << "  <tendon>\n";
    for (int i = 0; i < kLegCount; ++i) {
      for (int j = 0; j < kLinksPerLeg; ++j) {
        if (!has_tendon(j)) continue;
        const std::string name = tendon_name(i, j);
        x_ << "    <spatial name=\"" << name << "\" width=\"0.0015\"><site site=\"" << name
           << "_servo\"/><site site=\"" << name << "_rod\"/></spatial>\n";
      }
    }
    x_ << "  </tendon>\n";
  }

  void write_equalities() {
    x_ << "  <equality>\n";
    for (int i = 0; i < kLegCount; ++i) {
      for (int j = 0; j < kLinksPerLeg; ++j) {
        if (j == kTop && !slides()) continue;  // the top bar carries the rod through its joint instead
        if (tendon_bar(j) && !has_tendon(j)) continue;  // a pair's lower bar: same equation as its upper
        const LinkDescription& link = robot_.legs[i].links[j];
        const std::string name = has_tendon(j) ? tendon_name(i, j) : leg_prefix(i) + "_" + link.name;
        if (tendon_bar(j)) {
          // MuJoCo holds length - length(qpos0) = polycoef[0]; the offset makes the held length the
          // description's exactly, not the placement's (they differ by <= assembly_tolerance_m).
          x_ << "    <tendon name=\"" << name << "\" tendon1=\"" << name << "\" polycoef=\""
             << num(link.length_m - placed_.pin_distance_m[i][j]) << " 0 0 0 0\"/>\n";
        } else {
          x_ << "    <connect name=\"" << name << "\" body1=\"" << name << "\" body2=\"" << leg_prefix(i)
             << "_rod\" anchor=\"0 0 " << num(link.length_m) << "\"/>\n";
        }
      }
    }
    x_ << "  </equality>\n";
  }

  void write_actuators() {
    x_ << "  <actuator>\n";
    for (int k = 0; k < kServoCount; ++k) {
      const ServoDescription& s = robot_.servos[k];
      const std::string name = servo_name(k);
      x_ << "    <position name=\"" << name << "\" joint=\"" << name << "\" kp=\"" << num(o_.actuator_kp_nm_per_rad)
         << "\" ctrllimited=\"true\" ctrlrange=\"" << num(s.min_angle_rad) << " " << num(s.max_angle_rad)
         << "\" forcelimited=\"true\" forcerange=\"" << num(-o_.actuator_force_limit_nm) << " "
         << num(o_.actuator_force_limit_nm) << "\"/>\n";
    }
    x_ << "  </actuator>\n";
  }

  // qpos left out = qpos0 (the placement); ctrl holds the placement angles, so
  // mj_resetDataKeyframe(m, d, "placement") starts a simulation that stays where it was placed.
  void write_keyframe() {
    x_ << "  <keyframe>\n    <key name=\"placement\" ctrl=\"";
    for (int k = 0; k < kServoCount; ++k) x_ << (k ? " " : "") << num(pl_.servo_angle_rad[k]);
    x_ << "\"/>\n  </keyframe>\n";
  }

  const RobotDescription& robot_;
  const MjcfOptions& o_;
  const Placement& pl_;
  PlacedRobot placed_;
  std::ostringstream x_;
};

}  // namespace

Placement standing_placement(const RobotDescription& robot) {
  const Kinematics kinematics(robot);
  return placement_from_fk(robot.standing_pose_rad, kinematics.home_fk());
}

Placement placement_from_fk(const MotorAngles& q_rad, const FkResult& fk) {
  if (!fk.report.converged || !fk.assembly_ok) {
    throw std::invalid_argument(std::string("placement_from_fk: the FK solution is ") +
                                (fk.report.converged ? "not on the reference assembly branch"
                                                     : "not converged (residual " + num(fk.report.residual_m) + " m)"));
  }
  Placement p;
  p.servo_angle_rad = q_rad;
  for (int i = 0; i < kLegCount; ++i) {
    p.foot_centre_m[i] = fk.legs[i].foot_centre_m;
    p.rod_direction[i] = fk.legs[i].rod_direction;
  }
  return p;
}

void place_at_stance(const IkResult& stance, MjcfOptions* options) {
  if (!stance.feasible()) throw std::invalid_argument("place_at_stance: stance not feasible: " + stance.problem());
  Placement p;
  p.servo_angle_rad = stance.q_rad;
  for (int i = 0; i < kLegCount; ++i) {
    p.foot_centre_m[i] = stance.legs[i].foot_centre_m;
    p.rod_direction[i] = stance.legs[i].rod_direction;
  }
  options->placement = p;
  options->base_pose = stance.base;
}

std::string generate_mjcf(const RobotDescription& robot, const MjcfOptions& requested) {
  require_range("timestep_s", requested.timestep_s, 0.0, 0.01, true);
  const MjcfOptions options = resolved(requested);
  validate(options);
  const Placement placement = options.placement ? *options.placement : standing_placement(robot);
  for (int k = 0; k < kServoCount; ++k) {
    const ServoDescription& s = robot.servos[k];
    const double q = placement.servo_angle_rad[k];
    if (!(q >= s.min_angle_rad && q <= s.max_angle_rad)) {
      throw std::invalid_argument("MjcfOptions.placement.servo_angle_rad[" + std::to_string(k) + "]: must be in [" +
                                  num(s.min_angle_rad) + ", " + num(s.max_angle_rad) + "] (servo " +
                                  std::to_string(s.number) + " limits), got " + num(q));
    }
  }
  return Writer(robot, options, placement).run();
}

}  // namespace crawl6::gait::mjcf
