// Parameters <-> robot description for crawl6-design (see geometry.h for the symmetry rules).
#include "tools/design/geometry.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

namespace crawl6::tools::design {
namespace {

using nlohmann::json;
constexpr double kPi = 3.14159265358979323846;
double rad(double deg) { return deg * kPi / 180.0; }
double deg(double r) { return r * 180.0 / kPi; }

// Link pairs: (leg type 0 = legs 1/3, 1 = legs 2/4) x (a, b).
const char* const kPairs[4] = {"a13", "b13", "a24", "b24"};
const char* const kTops[2] = {"top5", "top6"};

enum : int {
  kPivotRadius = 0,
  kFootXy,
  kFootZ,
  kPairSpacing,
  kPairFirst,                 // 4 pairs x {arm_radius, arm_angle, pin_z, rod_s}
  kTopFirst = kPairFirst + 16,  // 2 tops x {arm_radius, arm_offset, pin_z, rod_s}
  kStanding5 = kTopFirst + 8,
  kStanding6,
  kBaseComX,
  kBaseComY,
  kBaseComZ,
  kParamCount
};

std::vector<ParamSpec> make_specs() {
  std::vector<ParamSpec> s = {
      {"pivot_radius_m", 0.06, 0.12, "distance of the four lower servo axes from the base centre"},
      {"foot_xy_m", 0.08, 0.16, "standing foot centre |x| = |y| (feet on the diagonals)"},
      {"foot_z_m", -0.20, -0.08, "standing foot centre height in B (base height = foot radius - this)"},
      {"pair_spacing_m", 0.02, 0.06, "vertical pin spacing of every parallelogram pair (servo link and rod)"},
  };
  static std::vector<std::string> names;  // owns the generated names for the process lifetime
  names.reserve(32);
  auto add = [&](const std::string& n, double lo, double hi, const char* what) {
    names.push_back(n);
    s.push_back({names.back().c_str(), lo, hi, what});
  };
  for (const char* p : kPairs) {
    const std::string b(p);
    add(b + "_arm_radius_m", 0.02, 0.13, "horizontal distance of the pair's pins from its servo axis");
    add(b + "_arm_angle_deg", -360.0, 360.0, "azimuth of the pair's pins about its servo axis in B (leg 1 or 2)");
    add(b + "_pin_z_m", -0.15, 0.12, "height of the pair's upper pin on the servo link in B");
    add(b + "_rod_s_m", 0.02, 0.29, "rod coordinate of the pair's upper pin (foot centre = 0)");
  }
  for (const char* t : kTops) {
    const std::string b(t);
    add(b + "_arm_radius_m", 0.03, 0.13, "horizontal distance of the top pin from the z axis");
    add(b + "_arm_offset_deg", -180.0, 180.0, "azimuth of the top pin at the standing pose minus the leg's azimuth");
    add(b + "_pin_z_m", -0.05, 0.15, "height of the upper servo link's pins in B");
    add(b + "_rod_s_m", 0.15, 0.29, "rod coordinate of the top link's pin");
  }
  s.push_back({"standing_upper5_deg", -45.0, 15.0, "servo 5 angle at the standing pose (lower servos stand at 0)"});
  s.push_back({"standing_upper6_deg", -45.0, 15.0, "servo 6 angle at the standing pose"});
  s.push_back({"base_com_x_m", -0.03, 0.03, "base CoM x in B (where the electronics and battery sit)"});
  s.push_back({"base_com_y_m", -0.03, 0.03, "base CoM y in B"});
  s.push_back({"base_com_z_m", -0.02, 0.15, "base CoM height in B above the lower-servo pivot plane"});
  return s;
}

Eigen::Vector3d vec(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }
json arr(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
// Rotation about z by angle a.
Eigen::Vector3d rot_z(const Eigen::Vector3d& v, double a) {
  return {std::cos(a) * v.x() - std::sin(a) * v.y(), std::sin(a) * v.x() + std::cos(a) * v.y(), v.z()};
}
// Exact 180 deg turn (no rounding from cos(pi)).
Eigen::Vector3d turn180(const Eigen::Vector3d& v) { return {-v.x(), -v.y(), v.z()}; }
double wrap_deg(double d) {
  while (d > 180.0) d -= 360.0;
  while (d <= -180.0) d += 360.0;
  return d;
}
// Lower servo j (0-based) pivot at radius r on the +x, +y, -x, -y axes.
Eigen::Vector3d pivot(int j, double r) {
  static const double c[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  return {c[j][0] * r, c[j][1] * r, 0.0};
}

}  // namespace

const std::vector<ParamSpec>& param_specs() {
  static const std::vector<ParamSpec> s = make_specs();
  return s;
}

int param_index(const std::string& name) {
  const auto& s = param_specs();
  for (size_t i = 0; i < s.size(); ++i)
    if (name == s[i].name) return static_cast<int>(i);
  return -1;
}

std::vector<double> extract_params(const json& t) {
  try {
    std::vector<double> p(kParamCount, 0.0);
    p[kPivotRadius] = t.at("servos").at(0).at("axis_point_m").at(0).get<double>();
    const Eigen::Vector3d foot1 = vec(t.at("legs").at(0).at("foot_centre_at_standing_pose_m"));
    p[kFootXy] = foot1.x();
    p[kFootZ] = foot1.z();
    const json& l1 = t.at("legs").at(0).at("links");
    p[kPairSpacing] = vec(l1.at(0).at("point_on_servo_link_at_q0_m")).z() - vec(l1.at(1).at("point_on_servo_link_at_q0_m")).z();
    const json& pose = t.at("standing_pose_rad");
    for (int type = 0; type < 2; ++type) {
      const json& links = t.at("legs").at(type).at("links");
      for (int ab = 0; ab < 2; ++ab) {
        const int servo = type + ab;  // a = servo `leg`, b = the next one (0-based)
        const Eigen::Vector3d pin = vec(links.at(2 * ab).at("point_on_servo_link_at_q0_m"));
        const Eigen::Vector3d off = pin - pivot(servo, p[kPivotRadius]);
        double* q = &p[kPairFirst + 4 * (2 * type + ab)];
        q[0] = std::hypot(off.x(), off.y());
        q[1] = deg(std::atan2(off.y(), off.x()));
        q[2] = pin.z();
        q[3] = links.at(2 * ab).at("rod_s_m").get<double>();
      }
      const double stand = pose.at(4 + type).get<double>();
      const Eigen::Vector3d top = rot_z(vec(links.at(4).at("point_on_servo_link_at_q0_m")), stand);
      double* q = &p[kTopFirst + 4 * type];
      q[0] = std::hypot(top.x(), top.y());
      q[1] = wrap_deg(deg(std::atan2(top.y(), top.x())) - (45.0 + 90.0 * type));
      q[2] = top.z();
      q[3] = links.at(4).at("rod_s_m").get<double>();
      p[kStanding5 + type] = deg(stand);
    }
    const Eigen::Vector3d com = vec(t.at("base").at("com_m"));
    p[kBaseComX] = com.x();
    p[kBaseComY] = com.y();
    p[kBaseComZ] = com.z();
    return p;
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("template description: ") + e.what());
  }
}

json build_description(const json& tmpl, const std::vector<double>& p) {
  const auto& specs = param_specs();
  if (p.size() != specs.size())
    throw std::runtime_error("parameter vector has " + std::to_string(p.size()) + " values, want " +
                             std::to_string(specs.size()));
  for (size_t i = 0; i < p.size(); ++i) {
    if (!(p[i] >= specs[i].hard_min && p[i] <= specs[i].hard_max))
      throw std::runtime_error(std::string(specs[i].name) + " = " + std::to_string(p[i]) + " outside its buildable range [" +
                               std::to_string(specs[i].hard_min) + ", " + std::to_string(specs[i].hard_max) + "]");
  }
  json d = tmpl;
  const double rod_len = d.at("rod").at("length_m").get<double>();
  const double foot_r = d.at("rod").at("foot_radius_m").get<double>();
  const double spacing = p[kPairSpacing];
  const Eigen::Vector3d up(0, 0, 1);
  // Pins of the lower servo links at q = 0 (the standing pose of the lower servos), per servo, for
  // their link CoMs (centroid of the pivot and its four pins, as the reference derives them).
  Eigen::Vector3d pin_sum[4];
  for (int j = 0; j < 4; ++j) {
    pin_sum[j] = pivot(j, p[kPivotRadius]);
    d["servos"][j]["axis_point_m"] = arr(pivot(j, p[kPivotRadius]));
  }
  for (int leg = 0; leg < 4; ++leg) {
    const int type = leg % 2;
    const bool turned = leg >= 2;
    auto place = [&](const Eigen::Vector3d& v) { return turned ? turn180(v) : v; };
    const Eigen::Vector3d foot = place({type == 0 ? p[kFootXy] : -p[kFootXy], p[kFootXy], p[kFootZ]});
    json& L = d["legs"][leg];
    L["foot_centre_at_standing_pose_m"] = arr(foot);
    L["rod_direction_at_standing_pose"] = json::array({0, 0, 1});
    for (int ab = 0; ab < 2; ++ab) {
      const double* q = &p[kPairFirst + 4 * (2 * type + ab)];
      const std::string pname = kPairs[2 * type + ab];
      if (q[3] - spacing < 0.005 || q[3] > rod_len - 0.005)
        throw std::runtime_error(pname + "_rod_s_m = " + std::to_string(q[3]) + ": both pins of the pair must be on the rod (" +
                                 "need pair_spacing_m + 0.005 <= rod_s <= rod length - 0.005 = " +
                                 std::to_string(rod_len - 0.005) + ")");
      const int servo = (type + ab + (turned ? 2 : 0)) % 4;
      const Eigen::Vector3d off(q[0] * std::cos(rad(q[1])), q[0] * std::sin(rad(q[1])), 0.0);
      const Eigen::Vector3d upper = pivot(servo, p[kPivotRadius]) + place(off) + Eigen::Vector3d(0, 0, q[2]);
      const Eigen::Vector3d lower = upper - Eigen::Vector3d(0, 0, spacing);
      // Same offset vector for both bars of the pair: an exact parallelogram, the rod stays vertical.
      const double len = (foot + q[3] * up - upper).norm();
      json& lu = L["links"][2 * ab];
      json& ll = L["links"][2 * ab + 1];
      lu["point_on_servo_link_at_q0_m"] = arr(upper);
      ll["point_on_servo_link_at_q0_m"] = arr(lower);
      lu["rod_s_m"] = q[3];
      ll["rod_s_m"] = q[3] - spacing;
      lu["length_m"] = len;
      ll["length_m"] = len;
      pin_sum[servo] += upper + lower;
    }
    const double* q = &p[kTopFirst + 4 * type];
    const std::string tname = kTops[type];
    if (q[3] > rod_len - 0.002)
      throw std::runtime_error(tname + "_rod_s_m = " + std::to_string(q[3]) + ": must be <= rod length - 0.002 = " +
                               std::to_string(rod_len - 0.002));
    const double stand = rad(p[kStanding5 + type]);
    const double az = rad(45.0 + 90.0 * type + q[1]);
    const Eigen::Vector3d top_stand = place({q[0] * std::cos(az), q[0] * std::sin(az), q[2]});
    json& lt = L["links"][4];
    lt["point_on_servo_link_at_q0_m"] = arr(rot_z(top_stand, -stand));
    lt["rod_s_m"] = q[3];
    lt["length_m"] = (foot + q[3] * up - top_stand).norm();
  }
  for (int j = 0; j < 4; ++j) d["servos"][j]["link_com_at_q0_m"] = arr(pin_sum[j] / 5.0);
  for (int type = 0; type < 2; ++type)
    d["servos"][4 + type]["link_com_at_q0_m"] = json::array({0.0, 0.0, p[kTopFirst + 4 * type + 2]});
  d["standing_pose_rad"] = json::array({0.0, 0.0, 0.0, 0.0, rad(p[kStanding5]), rad(p[kStanding6])});
  d["standing_base_height_m"] = foot_r - p[kFootZ];
  d["base"]["com_m"] = json::array({p[kBaseComX], p[kBaseComY], p[kBaseComZ]});
  return d;
}

}  // namespace crawl6::tools::design
