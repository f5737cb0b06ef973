// Robot description loader: JSON -> RobotDescription with every field checked, errors naming the
// file and the field path.
#include "gait/robot_description.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "units/units.h"

namespace crawl6::gait {
namespace {

using nlohmann::json;

constexpr int kPca9685ChannelCount = 16;
using crawl6::units::kPi;
constexpr const char* kLinkRoleNames[kLinksPerLeg] = {"a_upper", "a_lower", "b_upper", "b_lower",
                                                      "top"};

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// Walks the document keeping the field path so every error says where it is.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& msg) const {
    throw std::runtime_error(source_ + ": " + (path.empty() ? std::string("(root)") : path) + ": " +
                             msg);
  }

  // An object whose keys must all be in `allowed` (catches typos in hand-edited CAD files).
  const json& object(const json& j, const std::string& path,
                     std::initializer_list<const char*> allowed) const {
    if (!j.is_object()) fail(path, std::string("must be an object, got ") + j.type_name());
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || it.key() == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(join(path, it.key()), "unknown key (allowed: " + list + ")");
      }
    }
    return j;
  }

  const json& member(const json& obj, const std::string& path, const char* key) const {
    auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }

  const json& array(const json& j, const std::string& path, size_t count) const {
    if (!j.is_array()) fail(path, std::string("must be an array, got ") + j.type_name());
    if (j.size() != count)
      fail(path, "must have " + std::to_string(count) + " elements, got " +
                     std::to_string(j.size()));
    return j;
  }

  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, std::string("must be a number, got ") + j.type_name());
    double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, "must be finite");
    return v;
  }

  int integer(const json& j, const std::string& path) const {
    if (!j.is_number_integer())
      fail(path, std::string("must be an integer, got ") + (j.is_number() ? j.dump() : j.type_name()));
    return j.get<int>();
  }

  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, std::string("must be a string, got ") + j.type_name());
    return j.get<std::string>();
  }

  Eigen::Vector3d vec3(const json& j, const std::string& path) const {
    array(j, path, 3);
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = number(j[k], path + "[" + std::to_string(k) + "]");
    return v;
  }

  Eigen::Vector3d unit_vec3(const json& j, const std::string& path) const {
    Eigen::Vector3d v = vec3(j, path);
    double n = v.norm();
    if (n < 1e-9) fail(path, "must be a non-zero direction");
    return v / n;
  }

  double positive(double v, const std::string& path) const {
    if (!(v > 0)) fail(path, "must be > 0, got " + fmt(v));
    return v;
  }
  double non_negative(double v, const std::string& path) const {
    if (!(v >= 0)) fail(path, "must be >= 0, got " + fmt(v));
    return v;
  }
  double in_range(double v, double lo, double hi, const std::string& path) const {
    if (!(v >= lo && v <= hi))
      fail(path, "must be in [" + fmt(lo) + ", " + fmt(hi) + "], got " + fmt(v));
    return v;
  }
  Eigen::Vector3d non_negative3(const Eigen::Vector3d& v, const std::string& path) const {
    for (int k = 0; k < 3; ++k) non_negative(v[k], path + "[" + std::to_string(k) + "]");
    return v;
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string index(const std::string& path, size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

 private:
  std::string source_;
};

ServoDescription parse_servo(const Reader& r, const json& j, const std::string& p, int i) {
  r.object(j, p,
           {"index", "name", "role", "axis_point_m", "axis", "limits_rad", "pwm_channel",
            "link_mass_kg", "link_com_at_q0_m", "link_inertia_diag_kg_m2", "note"});
  ServoDescription s;
  s.number = r.integer(r.member(j, p, "index"), Reader::join(p, "index"));
  if (s.number != i + 1)
    r.fail(Reader::join(p, "index"),
           "must be " + std::to_string(i + 1) + " (servos listed in order), got " +
               std::to_string(s.number));
  s.name = r.string(r.member(j, p, "name"), Reader::join(p, "name"));
  std::string role = r.string(r.member(j, p, "role"), Reader::join(p, "role"));
  const char* want = i < kLowerServoCount ? "lower" : "upper";
  if (role != want)
    r.fail(Reader::join(p, "role"), std::string("servo ") + std::to_string(i + 1) + " must be \"" +
                                        want + "\", got \"" + role + "\"");
  s.is_upper = i >= kLowerServoCount;
  s.axis_point_m = r.vec3(r.member(j, p, "axis_point_m"), Reader::join(p, "axis_point_m"));
  s.axis = r.unit_vec3(r.member(j, p, "axis"), Reader::join(p, "axis"));
  std::string lp = Reader::join(p, "limits_rad");
  const json& lim = r.array(r.member(j, p, "limits_rad"), lp, 2);
  s.min_angle_rad = r.in_range(r.number(lim[0], lp + "[0]"), -kPi, kPi, lp + "[0]");
  s.max_angle_rad = r.in_range(r.number(lim[1], lp + "[1]"), -kPi, kPi, lp + "[1]");
  if (!(s.min_angle_rad < s.max_angle_rad))
    r.fail(lp, "must be ordered [min, max] with min < max, got [" + fmt(s.min_angle_rad) + ", " +
                   fmt(s.max_angle_rad) + "]");
  s.pwm_channel = i;
  if (j.contains("pwm_channel")) {
    std::string cp = Reader::join(p, "pwm_channel");
    s.pwm_channel = r.integer(j["pwm_channel"], cp);
    if (s.pwm_channel < 0 || s.pwm_channel >= kPca9685ChannelCount)
      r.fail(cp, "must be in [0, 15], got " + std::to_string(s.pwm_channel));
  }
  s.link_mass_kg = r.non_negative(r.number(r.member(j, p, "link_mass_kg"),
                                           Reader::join(p, "link_mass_kg")),
                                  Reader::join(p, "link_mass_kg"));
  s.link_com_at_q0_m =
      r.vec3(r.member(j, p, "link_com_at_q0_m"), Reader::join(p, "link_com_at_q0_m"));
  std::string ip = Reader::join(p, "link_inertia_diag_kg_m2");
  s.link_inertia_diag_kg_m2 = r.non_negative3(r.vec3(r.member(j, p, "link_inertia_diag_kg_m2"), ip), ip);
  return s;
}

LinkDescription parse_link(const Reader& r, const json& j, const std::string& p, int role,
                           int expected_servo_idx, double rod_length_m) {
  r.object(j, p,
           {"name", "servo", "point_on_servo_link_at_q0_m", "rod_s_m", "length_m", "mass_kg",
            "capsule_radius_m", "note"});
  LinkDescription l;
  l.name = r.string(r.member(j, p, "name"), Reader::join(p, "name"));
  if (l.name != kLinkRoleNames[role])
    r.fail(Reader::join(p, "name"), std::string("must be \"") + kLinkRoleNames[role] +
                                        "\" (links in order a_upper, a_lower, b_upper, b_lower, "
                                        "top), got \"" + l.name + "\"");
  std::string sp = Reader::join(p, "servo");
  int servo = r.integer(r.member(j, p, "servo"), sp);
  if (servo != expected_servo_idx + 1)
    r.fail(sp, "must be " + std::to_string(expected_servo_idx + 1) +
                   " (the leg's servo for this link in the crawl6 topology), got " +
                   std::to_string(servo));
  l.servo_idx = expected_servo_idx;
  l.servo_point_at_q0_m = r.vec3(r.member(j, p, "point_on_servo_link_at_q0_m"),
                                 Reader::join(p, "point_on_servo_link_at_q0_m"));
  std::string rp = Reader::join(p, "rod_s_m");
  l.rod_s_m = r.in_range(r.number(r.member(j, p, "rod_s_m"), rp), 0.0, rod_length_m, rp);
  std::string lp = Reader::join(p, "length_m");
  l.length_m = r.positive(r.number(r.member(j, p, "length_m"), lp), lp);
  std::string mp = Reader::join(p, "mass_kg");
  l.mass_kg = r.non_negative(r.number(r.member(j, p, "mass_kg"), mp), mp);
  std::string cp = Reader::join(p, "capsule_radius_m");
  l.capsule_radius_m = r.non_negative(r.number(r.member(j, p, "capsule_radius_m"), cp), cp);
  return l;
}

LegDescription parse_leg(const Reader& r, const json& j, const std::string& p, int i,
                         double rod_length_m) {
  r.object(j, p,
           {"index", "azimuth_deg", "servo_a", "servo_b", "servo_top",
            "foot_centre_at_standing_pose_m", "rod_direction_at_standing_pose", "links", "note"});
  LegDescription leg;
  leg.number = r.integer(r.member(j, p, "index"), Reader::join(p, "index"));
  if (leg.number != i + 1)
    r.fail(Reader::join(p, "index"), "must be " + std::to_string(i + 1) +
                                         " (legs listed in order), got " +
                                         std::to_string(leg.number));
  leg.azimuth_deg = r.in_range(r.number(r.member(j, p, "azimuth_deg"), Reader::join(p, "azimuth_deg")),
                               -360.0, 360.0, Reader::join(p, "azimuth_deg"));
  // Topology (thesis 1.3): leg i hangs from lower servos i and i+1 (mod 4) and from upper servo 5
  // (legs 1, 3) or 6 (legs 2, 4). The file repeats it so a reader sees it; it must match.
  const int expect[3] = {i, (i + 1) % kLowerServoCount, i % 2 == 0 ? 4 : 5};
  const char* keys[3] = {"servo_a", "servo_b", "servo_top"};
  int* dst[3] = {&leg.servo_a_idx, &leg.servo_b_idx, &leg.servo_top_idx};
  for (int k = 0; k < 3; ++k) {
    std::string kp = Reader::join(p, keys[k]);
    int v = r.integer(r.member(j, p, keys[k]), kp);
    if (v != expect[k] + 1)
      r.fail(kp, "must be " + std::to_string(expect[k] + 1) + " for leg " + std::to_string(i + 1) +
                     " (crawl6 topology), got " + std::to_string(v));
    *dst[k] = expect[k];
  }
  leg.foot_centre_at_standing_pose_m = r.vec3(r.member(j, p, "foot_centre_at_standing_pose_m"),
                                              Reader::join(p, "foot_centre_at_standing_pose_m"));
  leg.rod_direction_at_standing_pose = r.unit_vec3(
      r.member(j, p, "rod_direction_at_standing_pose"),
      Reader::join(p, "rod_direction_at_standing_pose"));
  std::string lp = Reader::join(p, "links");
  const json& links = r.array(r.member(j, p, "links"), lp, kLinksPerLeg);
  const int servo_for_role[kLinksPerLeg] = {leg.servo_a_idx, leg.servo_a_idx, leg.servo_b_idx,
                                            leg.servo_b_idx, leg.servo_top_idx};
  for (int k = 0; k < kLinksPerLeg; ++k)
    leg.links[k] = parse_link(r, links[k], Reader::index(lp, k), k, servo_for_role[k], rod_length_m);
  return leg;
}

RodDescription parse_rod(const Reader& r, const json& j, const std::string& p) {
  r.object(j, p,
           {"length_m", "foot_radius_m", "mass_kg", "com_rod_s_m", "capsule_radius_m",
            "inertia_transverse_kg_m2", "inertia_axial_kg_m2", "note"});
  RodDescription rod;
  auto num = [&](const char* key) {
    return r.number(r.member(j, p, key), Reader::join(p, key));
  };
  rod.length_m = r.positive(num("length_m"), Reader::join(p, "length_m"));
  rod.foot_radius_m = r.positive(num("foot_radius_m"), Reader::join(p, "foot_radius_m"));
  rod.mass_kg = r.non_negative(num("mass_kg"), Reader::join(p, "mass_kg"));
  rod.com_rod_s_m = r.in_range(num("com_rod_s_m"), 0.0, rod.length_m, Reader::join(p, "com_rod_s_m"));
  rod.capsule_radius_m = r.non_negative(num("capsule_radius_m"), Reader::join(p, "capsule_radius_m"));
  rod.inertia_transverse_kg_m2 =
      r.non_negative(num("inertia_transverse_kg_m2"), Reader::join(p, "inertia_transverse_kg_m2"));
  rod.inertia_axial_kg_m2 =
      r.non_negative(num("inertia_axial_kg_m2"), Reader::join(p, "inertia_axial_kg_m2"));
  return rod;
}

BaseDescription parse_base(const Reader& r, const json& j, const std::string& p) {
  r.object(j, p, {"mass_kg", "com_m", "inertia_diag_kg_m2", "note"});
  BaseDescription b;
  std::string mp = Reader::join(p, "mass_kg");
  b.mass_kg = r.non_negative(r.number(r.member(j, p, "mass_kg"), mp), mp);
  b.com_m = r.vec3(r.member(j, p, "com_m"), Reader::join(p, "com_m"));
  std::string ip = Reader::join(p, "inertia_diag_kg_m2");
  b.inertia_diag_kg_m2 = r.non_negative3(r.vec3(r.member(j, p, "inertia_diag_kg_m2"), ip), ip);
  return b;
}

}  // namespace

const char* link_role_name(int role) {
  return role >= 0 && role < kLinksPerLeg ? kLinkRoleNames[role] : "?";
}

double RobotDescription::total_mass_kg() const {
  double m = base.mass_kg + kLegCount * rod.mass_kg;
  for (const auto& s : servos) m += s.link_mass_kg;
  for (const auto& leg : legs)
    for (const auto& l : leg.links) m += l.mass_kg;
  return m;
}

std::string fnv1a64_hex(const std::string& bytes) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

RobotDescription parse_robot_description(const std::string& json_text,
                                         const std::string& source_name) {
  Reader r(source_name);
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    r.fail("", std::string("not valid JSON: ") + e.what());
  }
  r.object(doc, "",
           {"format", "format_version", "name", "notes", "servos", "legs", "rod", "base",
            "standing_pose_rad", "standing_base_height_m", "self_collision"});
  RobotDescription d;
  d.source = source_name;
  d.format = r.string(r.member(doc, "", "format"), "format");
  if (d.format != kDescriptionFormatName)
    r.fail("format", std::string("must be \"") + kDescriptionFormatName + "\", got \"" + d.format +
                         "\"");
  d.format_version = r.integer(r.member(doc, "", "format_version"), "format_version");
  if (d.format_version != kDescriptionFormatVersion)
    r.fail("format_version", "unsupported version " + std::to_string(d.format_version) +
                                 " (this build reads version " +
                                 std::to_string(kDescriptionFormatVersion) + ")");
  d.name = r.string(r.member(doc, "", "name"), "name");

  const json& servos = r.array(r.member(doc, "", "servos"), "servos", kServoCount);
  std::set<int> channels;
  for (int i = 0; i < kServoCount; ++i) {
    std::string p = Reader::index("servos", i);
    d.servos[i] = parse_servo(r, servos[i], p, i);
    if (!channels.insert(d.servos[i].pwm_channel).second)
      r.fail(p + ".pwm_channel", "channel " + std::to_string(d.servos[i].pwm_channel) +
                                     " is already used by another servo");
  }
  d.rod = parse_rod(r, r.member(doc, "", "rod"), "rod");
  const json& legs = r.array(r.member(doc, "", "legs"), "legs", kLegCount);
  for (int i = 0; i < kLegCount; ++i)
    d.legs[i] = parse_leg(r, legs[i], Reader::index("legs", i), i, d.rod.length_m);
  d.base = parse_base(r, r.member(doc, "", "base"), "base");

  const json& pose = r.array(r.member(doc, "", "standing_pose_rad"), "standing_pose_rad", kServoCount);
  for (int i = 0; i < kServoCount; ++i) {
    std::string p = Reader::index("standing_pose_rad", i);
    d.standing_pose_rad[i] =
        r.in_range(r.number(pose[i], p), d.servos[i].min_angle_rad, d.servos[i].max_angle_rad, p);
  }
  d.standing_base_height_m = r.positive(
      r.number(r.member(doc, "", "standing_base_height_m"), "standing_base_height_m"),
      "standing_base_height_m");
  const json& sc = r.object(r.member(doc, "", "self_collision"), "self_collision",
                            {"min_clearance_m", "note"});
  d.min_clearance_m =
      r.non_negative(r.number(r.member(sc, "self_collision", "min_clearance_m"),
                              "self_collision.min_clearance_m"),
                     "self_collision.min_clearance_m");
  // nlohmann's object type is a std::map, so dump() is canonical: sorted keys, no whitespace.
  d.content_hash = fnv1a64_hex(doc.dump());
  return d;
}

RobotDescription load_robot_description(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open robot description file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path + ": read error");
  return parse_robot_description(ss.str(), path);
}

}  // namespace crawl6::gait
