// Gait table generator: selection, dense IK sampling, keyframe choice, entry/exit planning, C++ output.
#include "tools/tablegen/tablegen.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "firmware/interpolate.h"
#include "gait/statics.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;
using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;
// A sequence's ends are snapped onto the poses they join (tables::validate allows 1e-9 rad). The
// IK reproduces a stance to ~1e-12 rad, so at a gait's transition point anything above 1e-7 is a
// real mismatch. At the stand pose the route starts from the grid's home stance, which differs
// from the design's standing pose by the 1 um rounding of its standing feet (~3e-6 rad): 1e-5 rad
// = 0.0006 deg, far below the servos' 0.5 deg deadband.
constexpr double kJoinToleranceRad = 1e-7;
constexpr double kStandJoinToleranceRad = 1e-5;

Pose6 to_pose(const gait::MotorAngles& q) {
  Pose6 p{};
  for (int j = 0; j < 6; ++j) p[j] = q[j];
  return p;
}

double max_abs_diff(const Pose6& a, const Pose6& b) {
  double m = 0.0;
  for (int j = 0; j < 6; ++j) m = std::max(m, std::fabs(a[j] - b[j]));
  return m;
}

std::vector<tables::Pose> as_table_poses(const std::vector<Pose6>& v) {
  std::vector<tables::Pose> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int j = 0; j < 6; ++j) out[i].angle_rad[j] = v[i][j];
  return out;
}

// Largest error (deg) of the daemon's periodic interpolation through every stride-th dense pose,
// measured against `verify`: an independent IK trajectory at uniform phases j / verify.size().
double periodic_error_deg(const std::vector<Pose6>& dense, std::size_t stride, const std::vector<Pose6>& verify) {
  std::vector<Pose6> keys;
  for (std::size_t i = 0; i < dense.size(); i += stride) keys.push_back(dense[i]);
  const std::vector<tables::Pose> k = as_table_poses(keys);
  double worst = 0.0;
  for (std::size_t i = 0; i < verify.size(); ++i) {
    firmware::JointSample s;
    firmware::sample_periodic(k.data(), k.size(), static_cast<double>(i) / verify.size(), &s);
    for (int j = 0; j < 6; ++j) worst = std::max(worst, std::fabs(s.angle_rad[j] - verify[i][j]));
  }
  return worst * kRadToDeg;
}

double sequence_error_deg(const std::vector<Pose6>& dense, double dense_dt_s, std::size_t stride) {
  std::vector<Pose6> keys;
  for (std::size_t i = 0; i < dense.size(); i += stride) keys.push_back(dense[i]);
  const std::vector<tables::Pose> k = as_table_poses(keys);
  const tables::PoseSequence seq{"check", k.data(), k.size(), dense_dt_s * stride};
  double worst = 0.0;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    firmware::JointSample s;
    firmware::sample_sequence(seq, i * dense_dt_s, &s);
    for (int j = 0; j < 6; ++j) worst = std::max(worst, std::fabs(s.angle_rad[j] - dense[i][j]));
  }
  return worst * kRadToDeg;
}

// Fewest keyframes (a multiple of 4 so the transition points are keyframes) that keep the
// periodic interpolation within the budget.
KeyframeChoice choose_periodic(const std::vector<Pose6>& dense, const std::vector<Pose6>& verify, double max_err_deg,
                               std::vector<Pose6>* keys) {
  const std::size_t d = dense.size();
  for (std::size_t n = 4; n <= d; n += 4) {
    if (d % n != 0) continue;
    const std::size_t stride = d / n;
    const double err = periodic_error_deg(dense, stride, verify);
    if (err <= max_err_deg) {
      keys->clear();
      for (std::size_t i = 0; i < d; i += stride) keys->push_back(dense[i]);
      return {n, err, verify.size()};
    }
  }
  throw std::runtime_error("no keyframe spacing keeps the interpolation within " + std::to_string(max_err_deg) +
                           " deg of the dense trajectory; raise dense_samples_per_part");
}

KeyframeChoice choose_sequence(const std::vector<Pose6>& dense, double dt_s, double max_err_deg,
                               std::vector<Pose6>* keys, double* segment_s) {
  const std::size_t segments = dense.size() - 1;
  for (std::size_t n = 1; n <= segments; ++n) {
    if (segments % n != 0) continue;
    const std::size_t stride = segments / n;
    const double err = sequence_error_deg(dense, dt_s, stride);
    if (err <= max_err_deg) {
      keys->clear();
      for (std::size_t i = 0; i < dense.size(); i += stride) keys->push_back(dense[i]);
      *segment_s = dt_s * stride;
      return {n + 1, err, dense.size()};
    }
  }
  throw std::runtime_error("sequence: no keyframe spacing within the interpolation budget");
}

Eigen::Vector3d centre_of(const search::Vec3& p, double r) { return {p.x, p.y, p.z + r}; }

search::Vec2 xy_of(const Eigen::Vector3d& v) { return {v.x(), v.y()}; }

struct Attempt {
  bool ok = false;
  std::string failure;
  double min_margin_m = std::numeric_limits<double>::infinity();
  std::vector<Pose6> samples;
};

// The states of a breadth-first search from start to goal, in order, from its parent links.
template <class State>
std::vector<State> path_from_parents(const std::vector<State>& parent, State start, State goal) {
  std::vector<State> nodes{goal};
  while (nodes.back() != start) nodes.push_back(parent[nodes.back()]);
  std::reverse(nodes.begin(), nodes.end());
  return nodes;
}

// Plays the foot moves of `route` from `start`, every IK sample checked: feasible, clear of
// self-collision, and the CoM inside the support triangle of the lifted foot by min_margin_m.
Attempt simulate_route(const Kinematics& kin, const IkResult& start, const Route& route, double lift_m, int m,
                       double min_margin_m, std::size_t* failed_move = nullptr) {
  const gait::RobotDescription& d = kin.description();
  const double radius = d.rod.foot_radius_m;
  Attempt a;
  IkResult stance = start, prev = start;
  a.samples.push_back(to_pose(start.q_rad));
  for (std::size_t mv = 0; mv < route.size(); ++mv) {
    const int leg = route[mv].foot - 1;
    const search::Vec2 from = xy_of(stance.foot_centre_world_m(leg));
    search::CycleMotion motion;
    motion.step_m = {route[mv].to_m.x - from.x, route[mv].to_m.y - from.y};
    motion.lift_height_m = lift_m;
    const int per_move = 3 * m;
    for (int i = 1; i <= per_move; ++i) {
      const double s = static_cast<double>(i) / per_move;
      const IkResult r = kin.solve_step(stance, leg, centre_of(motion.swing_point(from, s), radius), &prev);
      const std::string where = "move " + std::to_string(mv + 1) + " (foot " + std::to_string(leg + 1) + ") at " +
                                std::to_string(s) + ": ";
      std::string bad;
      if (!r.feasible()) bad = r.report.converged ? r.problem() : "IK did not converge";
      else if (!gait::self_clearance(d, r.legs).ok) bad = "self-collision clearance";
      else if (i < per_move) {
        const double margin = gait::stability(d, r).sp[leg].margin_m;
        a.min_margin_m = std::min(a.min_margin_m, margin);
        if (margin < min_margin_m - 1e-9)
          bad = "CoM outside the support triangle by " + std::to_string(-margin * 1e3) + " mm";
      }
      if (!bad.empty()) {
        a.failure = where + bad;
        if (failed_move) *failed_move = mv;
        return a;
      }
      a.samples.push_back(to_pose(r.q_rad));
      prev = r;
    }
    stance = prev;  // the swing foot is down at `to`: a four-feet stance again
  }
  a.ok = true;
  return a;
}

json gait_to_json(const GaitSpec& g) {
  json feet = json::array();
  for (const auto& f : g.initial_feet_m) feet.push_back({f.x, f.y});
  json j = {{"name", g.name},
            {"description", g.description},
            {"kind", g.spin ? "spin" : "crawl"},
            {"sequence", search::gait_name(g.sequence)},
            {"initial_feet_m", feet},
            {"lift_height_m", g.lift_height_m},
            {"period_s", {{"default", g.default_period_s}, {"min", g.min_period_s}, {"max", g.max_period_s}}},
            {"search", {{"avg_margin_m", g.avg_margin_m}, {"min_margin_m", g.min_margin_m}}}};
  const search::CycleMotion motion = motion_of(g);
  if (motion.slides(0) || motion.slides(1) || motion.slides(2) || motion.slides(3)) {  // written only when used, so gaits without slides keep their entries
    json sl = json::array();
    for (const auto& d : g.lift_slide_m) sl.push_back({d.x, d.y});
    j["lift_slide_m"] = sl;
  }
  j["routes"] = json::array();
  for (const Route& r : g.routes) {
    json moves = json::array();
    for (const FootMove& mv : r) moves.push_back({{"foot", mv.foot}, {"to_m", {mv.to_m.x, mv.to_m.y}}});
    j["routes"].push_back(moves);
  }
  if (g.spin) {
    j["beta_rad"] = g.beta_rad;
    j["centre_m"] = {g.spin_centre_m.x, g.spin_centre_m.y};
  } else
    j["step_m"] = {g.step_m.x, g.step_m.y};
  return j;
}

double number(const json& j, const std::string& key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) throw std::runtime_error(where + "." + key + ": missing or not a number");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) throw std::runtime_error(where + "." + key + ": not finite");
  return v;
}

std::string text(const json& j, const std::string& key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_string()) throw std::runtime_error(where + "." + key + ": missing or not a string");
  return j[key].get<std::string>();
}

// `p` as an [x, y] pair of numbers in m; `error` names the key and what it must be.
search::Vec2 xy(const json& p, const std::string& error) {
  if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) throw std::runtime_error(error);
  return {p[0].get<double>(), p[1].get<double>()};
}

search::Vec2 xy(const json& j, const std::string& key, const std::string& error) {
  if (!j.contains(key)) throw std::runtime_error(error);
  return xy(j[key], error);
}

// `key` of `j` as four [x, y] feet, foot 1 first; `prefix` is the error's "<file>: " or "<where>.".
std::array<search::Vec2, search::kFeet> feet_xy(const json& j, const std::string& key, const std::string& prefix) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != search::kFeet)
    throw std::runtime_error(prefix + key + ": four [x, y] pairs");
  std::array<search::Vec2, search::kFeet> feet{};
  for (std::size_t f = 0; f < feet.size(); ++f)
    feet[f] = xy(j[key][f], prefix + key + "[" + std::to_string(f) + "]: [x, y] in m");
  return feet;
}

std::string ident(const std::string& name) {
  std::string out = "k";
  bool up = true;
  for (char c : name) {
    if (c == '_') {
      up = true;
      continue;
    }
    out += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    up = false;
  }
  return out;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

void emit_poses(std::ostringstream& o, const std::string& id, const std::vector<Pose6>& poses) {
  o << "constexpr Pose " << id << "[] = {\n";
  for (const Pose6& p : poses) {
    o << "    {{";
    for (int j = 0; j < 6; ++j) o << (j ? ", " : "") << num(p[j]);
    o << "}},\n";
  }
  o << "};\n";
}

void emit_sequence(std::ostringstream& o, const std::string& id, const GeneratedSequence& s) {
  o << "// " << s.name << ": feet";
  for (int f : s.foot_order) o << " " << f;
  o << ", min margin " << num(s.min_margin_m) << " m, " << s.keys.keyframes << " poses (interpolation error "
    << num(s.keys.max_error_deg) << " deg)\n";
  emit_poses(o, id + "Poses", s.poses);
  o << "constexpr PoseSequence " << id << "{\"" << s.name << "\", " << id << "Poses, " << s.poses.size() << ", "
    << num(s.segment_s) << "};\n\n";
}

// Feet (contact points, W) at transition point k of a cycle that starts at `initial`.
std::array<search::Vec2, 4> layout_at(const GaitSpec& g, const search::CycleMotion& motion, int k) {
  std::array<search::Vec2, 4> feet = g.initial_feet_m;
  for (int s = 0; s < k; ++s) {
    const int leg = g.sequence[s] - 1;
    feet[leg] = motion.land(feet[leg]);
  }
  return feet;
}

}  // namespace

search::CycleMotion motion_of(const GaitSpec& g) {
  search::CycleMotion m;
  m.spin = g.spin;
  m.step_m = g.step_m;
  m.beta_rad = g.beta_rad;
  m.centre_m = g.spin_centre_m;
  m.lift_height_m = g.lift_height_m;
  m.lift_slide_m = g.lift_slide_m;
  return m;
}

std::vector<GaitRequest> default_requests() {
  // Sequences chosen from the sample evaluation (crawl6-gait samples --all-sequences): for each
  // direction the sequence with the most feasible initial configurations at a 0.06 m step.
  return {
      {"crawl_forward", "crawl forward (+x), gait 1342, 0.06 m per cycle", false, "1342", {4, 0}, 0.0},
      {"crawl_backward", "crawl backward (-x), gait 1243, 0.06 m per cycle", false, "1243", {-4, 0}, 0.0},
      {"crab_left", "crab left (+y), gait 1423, 0.06 m per cycle", false, "1423", {0, 4}, 0.0},
      {"crab_right", "crab right (-y), gait 1324, 0.06 m per cycle", false, "1324", {0, -4}, 0.0},
      // Spins (thesis 5.1.2): each step turns one foot by 10 deg, so the stance turns 10 deg per
      // cycle; refined off the grid, see select_gaits. Lift-off slides only for the anticlockwise
      // spin: it lifts three of its four feet with the CoM outside or on the edge of their
      // triangle, so in crawl6-sim each of those stays loaded and the diagonal foot rises instead;
      // with the slides every foot lifts in turn and the spin turns several times more. The
      // clockwise spin lifts two feet slightly outside and turns more without slides than with
      // them (the stance feet, not the sliding foot, gave way: at its transition points the robot
      // rests on one diagonal). Figures: docs/measurements.md.
      {"spin_anticlockwise", "spin anticlockwise on the spot seen from above, gait 1234, 10 deg per cycle", true, "1234", {}, 10.0, true},
      {"spin_clockwise", "spin clockwise on the spot seen from above, gait 1432, 10 deg per cycle", true, "1432", {}, -10.0, false},
  };
}

Selection select_gaits(const Kinematics& kin, const search::ConfigTable& table, const std::vector<GaitRequest>& requests,
                       int k, int threads, const GenerateOptions& opt, std::vector<std::string>* notes) {
  Selection sel;
  sel.robot_hash = kin.description().content_hash;
  {
    search::GridCoords centre;
    centre.fill(table.id.grid.n / 2);
    sel.home_feet_m = table.id.grid.feet_xy_m(centre);
  }
  search::PathOptions popt;
  for (const GaitRequest& r : requests) {
    search::GaitSequence seq = search::parse_gait(r.sequence);
    const search::PathResult* best = nullptr;
    std::vector<search::PathResult> paths;
    if (!r.spin) {
      paths = search::evaluate_paths(kin, table, seq, r.step, k, popt, threads);
    } else {
      // The grid's spin search (search_spin) finds clockwise spins that tip onto every landing foot
      // (the thesis criterion allows it) and no anticlockwise one: this robot is chiral (180-degree
      // symmetry only), and on the grid the anticlockwise transitions never pass that criterion
      // (tests/gait/search/test_search_spin). The continuous refinement frees the layout (the
      // centre under the base: turning on the spot) and minimises the worst tipping, at lift-off
      // and touch-down alike (objective `cycle`), so both directions get a cycle whose CoM leaves
      // the support triangle only by millimetres. In crawl6-sim that turned more than maximising
      // the thesis's lift-off margin did (docs/measurements.md).
      if ((seq[1] == 2) != (r.beta_deg > 0))
        throw std::invalid_argument(r.name + ": [1,2,3,4] turns anticlockwise (beta > 0), [1,4,3,2] clockwise");
      search::SpinRefineOptions ro;
      ro.centre_on_body = true;  // turn on the spot: the base does not circle a distant centre
      const search::SpinRefinement ref =
          search::refine_spin(kin, sel.home_feet_m, seq, r.beta_deg * kPi / 180.0, ro, popt, threads);
      paths = {ref.best};
      if (ref.found && r.lift_slides) {
        // Feet that would lift with the CoM (nearly) outside their triangle slide first (see
        // CycleMotion::lift_slide_m); kept only when the cycle stays feasible.
        // choose_lift_slides checks the slide's end, not the path after it: shorten the longest
        // allowed slide by 5 mm until the whole cycle is feasible.
        std::string why;
        for (double max_m = opt.max_lift_slide_m; max_m > 0.005 - 1e-12; max_m -= 0.005) {
          const search::CycleMotion slid = search::choose_lift_slides(kin, ref.best.initial_feet_m, seq, ref.best.motion,
                                                                      opt.lift_slide_target_m, max_m);
          search::PathResult p = search::evaluate_cycle(kin, ref.best.initial_feet_m, seq, slid, popt);
          if (p.feasible) {
            p.transition_margin_m = static_cast<float>(search::transition_margins(kin, p.initial_feet_m, seq, slid).lift_m);
            paths = {p};
            why.clear();
            break;
          }
          if (why.empty()) why = p.failure;
        }
        if (!why.empty() && notes) notes->push_back(r.name + ": lift-off slides make the cycle infeasible (" + why + "); kept without");
      }
      if (notes && ref.found) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s: refined spin, worst margin %.4f m (lift-off %.4f, touch-down %.4f), tipping %.1f%%",
                      r.name.c_str(), ref.worst_margin_m, ref.best.transition_margin_m, ref.touchdown_margin_m,
                      100 * ref.best.tipping_fraction);
        notes->push_back(buf);
      }
    }
    for (const auto& p : paths)
      if (p.feasible) {
        best = &p;
        break;
      }
    if (!best) {
      if (notes) notes->push_back(r.name + ": no feasible path among the " + std::to_string(paths.size()) + " best candidates");
      continue;
    }
    GaitSpec g;
    g.name = r.name;
    g.description = r.description;
    if (r.spin) {
      // Say how far from statically stable the spin is (the thesis criterion: the CoM inside the
      // triangle of the other feet whenever a foot lifts; tipping onto a landing foot is allowed).
      char buf[200];
      if (best->transition_margin_m < 0) {
        std::snprintf(buf, sizeof buf, "; lifts feet with the CoM up to %.1f mm outside their support triangle (%s)",
                      -best->transition_margin_m * 1e3,
                      best->motion.beta_rad > 0 ? "no anticlockwise spin meets the thesis criterion on this robot"
                                                : "traded for less tipping at touch-down");
        g.description += buf;
      }
      double slide_m = 0.0;
      for (const auto& sl : best->motion.lift_slide_m) slide_m = std::max(slide_m, std::hypot(sl.x, sl.y));
      if (slide_m > 0) {
        std::snprintf(buf, sizeof buf, "; feet slide up to %.0f mm before lifting, then lift with the CoM %.1f mm inside",
                      slide_m * 1e3, best->transition_margin_m * 1e3);
        g.description += buf;
      }
      if (best->min_margin_m < 0) {
        std::snprintf(buf, sizeof buf, "; tips up to %.1f mm (%.0f%% of the cycle)", -best->min_margin_m * 1e3,
                      100 * best->tipping_fraction);
        g.description += buf;
      }
    }
    g.spin = r.spin;
    g.sequence = seq;
    g.beta_rad = r.spin ? best->motion.beta_rad : 0.0;
    g.spin_centre_m = best->motion.centre_m;
    if (!r.spin) g.step_m = {r.step.mx * table.id.grid.spacing_m, r.step.my * table.id.grid.spacing_m};
    g.initial_feet_m = best->initial_feet_m;
    g.lift_height_m = best->motion.lift_height_m;
    g.lift_slide_m = best->motion.lift_slide_m;
    g.avg_margin_m = best->avg_margin_m;
    g.min_margin_m = best->min_margin_m;
    search::CycleMotion motion = best->motion;
    for (int k = 0; k < 4; ++k) {
      const std::array<search::Vec2, 4> target = layout_at(g, motion, k);
      const uint32_t idx = layout_index(table.id.grid, target);
      std::string why = "off the grid";
      if (idx != search::kNoConfig)
        g.routes[k] = grid_route(kin, table, idx, g.lift_height_m, opt.dense_samples_per_part / 2,
                                 opt.route_edge_margin_m, opt.min_sequence_margin_m, &why);
      if (g.routes[k].empty()) {
        std::string direct_why;
        g.routes[k] = direct_route(kin, sel.home_feet_m, target, g.lift_height_m, opt.dense_samples_per_part / 2,
                                   opt.route_edge_margin_m, opt.min_sequence_margin_m, &direct_why);
        if (g.routes[k].empty() && notes)
          notes->push_back(r.name + ": no route home -> transition point " + std::to_string(k) + ": grid: " + why +
                           "; direct: " + direct_why);
      }
    }
    if (g.routes[0].empty()) {
      if (notes) notes->push_back(r.name + ": left out, it has no entry route");
      continue;
    }
    sel.gaits.push_back(g);
  }
  return sel;
}

std::string selection_to_json(const Selection& s) {
  json j = {{"format", "crawl6 gait selection"}, {"version", s.format_version}, {"robot_hash", s.robot_hash}};
  j["home_feet_m"] = json::array();
  for (const auto& f : s.home_feet_m) j["home_feet_m"].push_back({f.x, f.y});
  j["gaits"] = json::array();
  for (const auto& g : s.gaits) j["gaits"].push_back(gait_to_json(g));
  return j.dump(1) + "\n";
}

Selection selection_from_json(const std::string& text_in, const std::string& source) {
  json j;
  try {
    j = json::parse(text_in);
  } catch (const json::exception& e) {
    throw std::runtime_error(source + ": not JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "crawl6 gait selection")
    throw std::runtime_error(source + ": format: expected \"crawl6 gait selection\"");
  Selection s;
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    throw std::runtime_error(source + ": version: only version 1 is understood");
  s.robot_hash = text(j, "robot_hash", source);
  s.home_feet_m = feet_xy(j, "home_feet_m", source + ": ");
  if (!j.contains("gaits") || !j["gaits"].is_array() || j["gaits"].empty())
    throw std::runtime_error(source + ": gaits: missing or empty");
  for (std::size_t i = 0; i < j["gaits"].size(); ++i) {
    const json& e = j["gaits"][i];
    const std::string w = source + ": gaits[" + std::to_string(i) + "]";
    GaitSpec g;
    g.name = text(e, "name", w);
    if (g.name.empty() || g.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
      throw std::runtime_error(w + ".name: use [a-z0-9_]+, got \"" + g.name + "\"");
    g.description = text(e, "description", w);
    const std::string kind = text(e, "kind", w);
    if (kind != "crawl" && kind != "spin") throw std::runtime_error(w + ".kind: crawl or spin, got \"" + kind + "\"");
    g.spin = kind == "spin";
    try {
      g.sequence = search::parse_gait(text(e, "sequence", w));
    } catch (const std::invalid_argument& ex) {
      throw std::runtime_error(w + ".sequence: " + ex.what());
    }
    g.initial_feet_m = feet_xy(e, "initial_feet_m", w + ".");
    if (g.spin) {
      g.beta_rad = number(e, "beta_rad", w);
      if (g.beta_rad == 0.0 || std::fabs(g.beta_rad) > kPi / 4) throw std::runtime_error(w + ".beta_rad: must be in (0, pi/4] in magnitude");
      g.spin_centre_m = xy(e, "centre_m", w + ".centre_m: [x, y] rotation centre in m");
    } else {
      g.step_m = xy(e, "step_m", w + ".step_m: [x, y] in m");
    }
    g.lift_height_m = number(e, "lift_height_m", w);
    if (!(g.lift_height_m > 0.0 && g.lift_height_m <= 0.1)) throw std::runtime_error(w + ".lift_height_m: must be in (0, 0.1]");
    if (e.contains("lift_slide_m")) {
      g.lift_slide_m = feet_xy(e, "lift_slide_m", w + ".");
      for (int f = 0; f < search::kFeet; ++f)
        if (std::hypot(g.lift_slide_m[f].x, g.lift_slide_m[f].y) > 0.05)
          throw std::runtime_error(w + ".lift_slide_m[" + std::to_string(f) + "]: a lift-off slide longer than 0.05 m");
    }
    if (!e.contains("period_s") || !e["period_s"].is_object()) throw std::runtime_error(w + ".period_s: missing");
    g.default_period_s = number(e["period_s"], "default", w + ".period_s");
    g.min_period_s = number(e["period_s"], "min", w + ".period_s");
    g.max_period_s = number(e["period_s"], "max", w + ".period_s");
    if (!(g.min_period_s > 0 && g.min_period_s <= g.default_period_s && g.default_period_s <= g.max_period_s))
      throw std::runtime_error(w + ".period_s: need 0 < min <= default <= max");
    if (e.contains("search")) {
      g.avg_margin_m = e["search"].value("avg_margin_m", 0.0);
      g.min_margin_m = e["search"].value("min_margin_m", 0.0);
    }
    if (!e.contains("routes") || !e["routes"].is_array() || e["routes"].size() != 4)
      throw std::runtime_error(w + ".routes: four lists of foot moves (home -> transition point k)");
    for (int k = 0; k < 4; ++k) {
      const json& r = e["routes"][k];
      const std::string rw = w + ".routes[" + std::to_string(k) + "]";
      if (!r.is_array()) throw std::runtime_error(rw + ": a list of {foot, to_m}");
      for (std::size_t m = 0; m < r.size(); ++m) {
        const std::string mw = rw + "[" + std::to_string(m) + "]";
        FootMove mv;
        if (!r[m].contains("foot") || !r[m]["foot"].is_number_integer() || r[m]["foot"].get<int>() < 1 || r[m]["foot"].get<int>() > 4)
          throw std::runtime_error(mw + ".foot: 1..4");
        mv.foot = r[m]["foot"].get<int>();
        if (!r[m].contains("to_m") || !r[m]["to_m"].is_array() || r[m]["to_m"].size() != 2)
          throw std::runtime_error(mw + ".to_m: [x, y] in m");
        mv.to_m = {r[m]["to_m"][0].get<double>(), r[m]["to_m"][1].get<double>()};
        g.routes[k].push_back(mv);
      }
    }
    if (g.routes[0].empty()) throw std::runtime_error(w + ".routes[0]: the entry route must not be empty");
    for (const auto& other : s.gaits)
      if (other.name == g.name) throw std::runtime_error(w + ".name: \"" + g.name + "\" appears twice");
    s.gaits.push_back(g);
  }
  return s;
}

GeneratedSequence play_route(const Kinematics& kin, const IkResult& start, const Route& route, double lift_m, int m,
                             double min_margin_m, std::string* failure) {
  GeneratedSequence out;
  Attempt a = simulate_route(kin, start, route, lift_m, m, min_margin_m);
  if (!a.ok) {
    if (failure) *failure = a.failure;
    return out;
  }
  out.poses = std::move(a.samples);
  if (out.poses.size() == 1) out.poses.push_back(out.poses.front());  // nothing to move: hold
  out.min_margin_m = route.empty() ? 0.0 : a.min_margin_m;
  for (const FootMove& mv : route) out.foot_order.push_back(mv.foot);
  return out;
}

IkResult stance_of(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& feet, const std::string& what) {
  std::array<Eigen::Vector2d, 4> xy;
  for (int i = 0; i < 4; ++i) xy[i] = {feet[i].x, feet[i].y};
  IkResult r = kin.solve_stance(gait::feet_on_floor(xy, kin.description().rod.foot_radius_m));
  if (!r.feasible()) throw std::runtime_error(what + ": the stance does not solve (" + r.problem() + ")");
  return r;
}

uint32_t layout_index(const search::GridDefinition& g, const std::array<search::Vec2, search::kFeet>& feet) {
  const double sx = g.foot1_xy_m.x - feet[0].x, sy = g.foot1_xy_m.y - feet[0].y;
  search::GridCoords c{};
  for (int f = 1; f < 4; ++f) {
    const double ix = (feet[f].x + sx - g.origin_m[f - 1].x) / g.spacing_m;
    const double iy = (feet[f].y + sy - g.origin_m[f - 1].y) / g.spacing_m;
    const double rx = std::round(ix), ry = std::round(iy);
    if (std::fabs(ix - rx) > 1e-6 || std::fabs(iy - ry) > 1e-6 || rx < 0 || ry < 0 || rx >= g.n || ry >= g.n)
      return search::kNoConfig;
    c[2 * (f - 1)] = static_cast<int>(rx);
    c[2 * (f - 1) + 1] = static_cast<int>(ry);
  }
  return search::config_index(c, g.n);
}

Route direct_route(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& home,
                   const std::array<search::Vec2, search::kFeet>& target_in, double lift_m, int m, double edge_margin_m,
                   double swing_margin_m, std::string* failure) {
  const auto fail = [&](const std::string& why) {
    if (failure) *failure = why;
    return Route{};
  };
  // Place the target where it needs the least foot travel (2-D Procrustes fit onto home): a rigid
  // move on a flat floor keeps the motor angles, so the route still ends on the gait's pose.
  search::Vec2 ch{0, 0}, ct{0, 0};
  for (int f = 0; f < 4; ++f) {
    ch = {ch.x + home[f].x / 4, ch.y + home[f].y / 4};
    ct = {ct.x + target_in[f].x / 4, ct.y + target_in[f].y / 4};
  }
  double sxx = 0, sxy = 0;
  for (int f = 0; f < 4; ++f) {
    const double ax = target_in[f].x - ct.x, ay = target_in[f].y - ct.y, bx = home[f].x - ch.x, by = home[f].y - ch.y;
    sxx += ax * bx + ay * by;
    sxy += ax * by - ay * bx;
  }
  const double th = std::atan2(sxy, sxx), c = std::cos(th), sn = std::sin(th);
  std::array<search::Vec2, 4> target;
  for (int f = 0; f < 4; ++f) {
    const double ax = target_in[f].x - ct.x, ay = target_in[f].y - ct.y;
    target[f] = {ch.x + c * ax - sn * ay, ch.y + sn * ax + c * ay};
  }
  // Each foot may stand at home, at its target, half way, or a step of kAside beside home or the
  // target: the helper places let the CoM be shifted before a foot that could not lift yet.
  constexpr double kAside = 0.015;
  constexpr int kPlaces = 11;
  std::array<std::array<search::Vec2, kPlaces>, 4> place;
  for (int f = 0; f < 4; ++f) {
    const search::Vec2 h = home[f], t = target[f];
    place[f] = {h, t, search::Vec2{(h.x + t.x) / 2, (h.y + t.y) / 2}, search::Vec2{h.x + kAside, h.y}, search::Vec2{h.x - kAside, h.y},
                search::Vec2{h.x, h.y + kAside}, search::Vec2{h.x, h.y - kAside}, search::Vec2{t.x + kAside, t.y},
                search::Vec2{t.x - kAside, t.y}, search::Vec2{t.x, t.y + kAside}, search::Vec2{t.x, t.y - kAside}};
  }
  const int states = kPlaces * kPlaces * kPlaces * kPlaces;
  const auto digit = [](int s, int f) {
    for (int i = 0; i < f; ++i) s /= kPlaces;
    return s % kPlaces;
  };
  const auto with = [&](int s, int f, int p) {
    int w = 1;
    for (int i = 0; i < f; ++i) w *= kPlaces;
    return s + (p - digit(s, f)) * w;
  };
  const auto feet_of = [&](int s) {
    std::array<search::Vec2, 4> fe;
    for (int f = 0; f < 4; ++f) fe[f] = place[f][digit(s, f)];
    return fe;
  };
  // Stances solved once per state: feasible (IK, limits, clearance) and the four SP margins.
  struct Info {
    int8_t known = 0, ok = 0;
    std::array<float, 4> margin{};
  };
  std::vector<Info> info(states);
  const gait::RobotDescription& d = kin.description();
  const auto stance_info = [&](int s) -> const Info& {
    Info& in = info[s];
    if (in.known) return in;
    in.known = 1;
    const auto fe = feet_of(s);
    std::array<Eigen::Vector2d, 4> xy;
    for (int f = 0; f < 4; ++f) xy[f] = {fe[f].x, fe[f].y};
    const IkResult r = kin.solve_stance(gait::feet_on_floor(xy, d.rod.foot_radius_m));
    in.ok = r.feasible() && gait::self_clearance(d, r.legs).ok;
    if (in.ok) {
      const gait::StabilityReport st = gait::stability(d, r);
      for (int f = 0; f < 4; ++f) in.margin[f] = static_cast<float>(st.sp[f].margin_m);
    }
    return in;
  };
  const int start_state = 0, goal = with(with(with(with(0, 0, 1), 1, 1), 2, 1), 3, 1);
  if (!stance_info(goal).ok) return fail("the target stance is not feasible (IK, limits or clearance)");
  const IkResult start = stance_of(kin, home, "the home stance");
  constexpr double kHomeSlack = 1e-6;  // the home CoM lies on both diagonals (margin 0)
  std::set<std::pair<int, int>> banned;
  std::string last_failure;
  for (int attempt = 0; attempt < 60; ++attempt) {
    // Breadth-first over single foot moves: fewest moves, fixed neighbour order (deterministic).
    std::vector<int> parent(states, -1);
    std::vector<uint8_t> seen(states, 0);
    std::vector<int> queue{start_state};
    seen[start_state] = 1;
    for (std::size_t qi = 0; qi < queue.size() && !seen[goal]; ++qi) {
      const int s = queue[qi];
      const Info here = stance_info(s);
      for (int f = 0; f < 4; ++f) {
        if (here.margin[f] < (s == start_state ? -kHomeSlack : edge_margin_m)) continue;  // f cannot lift
        for (int p = 0; p < kPlaces; ++p) {
          const int n = with(s, f, p);
          if (n == s || seen[n] || banned.count({s, n})) continue;
          const Info& there = stance_info(n);
          if (!there.ok || there.margin[f] < edge_margin_m) continue;  // f cannot land there stably
          seen[n] = 1;
          parent[n] = s;
          queue.push_back(n);
        }
      }
    }
    if (!seen[goal])
      return fail("no stable sequence of single foot moves" + (last_failure.empty() ? "" : " (last swing failure: " + last_failure + ")"));
    const std::vector<int> nodes = path_from_parents(parent, start_state, goal);
    Route route;
    for (std::size_t k = 1; k < nodes.size(); ++k)
      for (int f = 0; f < 4; ++f)
        if (digit(nodes[k], f) != digit(nodes[k - 1], f)) route.push_back({f + 1, place[f][digit(nodes[k], f)]});
    std::size_t bad = 0;
    const Attempt sim = simulate_route(kin, start, route, lift_m, m, swing_margin_m, &bad);
    if (sim.ok) return route;
    last_failure = sim.failure;
    banned.insert({nodes[bad], nodes[bad + 1]});
  }
  return fail("no verified route after 60 tries (last swing failure: " + last_failure + ")");
}

Route grid_route(const Kinematics& kin, const search::ConfigTable& t, uint32_t target, double lift_m, int m,
                 double edge_margin_m, double swing_margin_m, std::string* failure) {
  const search::GridDefinition& g = t.id.grid;
  const int n = g.n;
  const auto fail = [&](const std::string& why) {
    if (failure) *failure = why;
    return Route{};
  };
  if (n % 2 == 0) return fail("the grid needs an odd n so that the home configuration is a grid point");
  search::GridCoords centre;
  centre.fill(n / 2);
  const uint32_t home = search::config_index(centre, n);
  if (!t.records[home].has(search::kFeasible)) return fail("the home configuration is not feasible on the grid");
  if (target >= t.records.size() || !t.records[target].has(search::kFeasible))
    return fail("the target configuration is not a feasible grid configuration");
  const IkResult start = stance_of(kin, g.feet_xy_m(centre), "the grid's home configuration");
  // The design's CoM sits on both diagonals at home (180-degree symmetry): margin 0, not negative.
  constexpr double kHomeSlack = 1e-6;
  std::set<std::pair<uint32_t, uint32_t>> banned;
  std::string last_failure;
  constexpr int kMaxAttempts = 60;
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    // Breadth-first: fewest moves; neighbours in a fixed order, so the route is deterministic.
    std::vector<uint32_t> parent(t.records.size(), search::kNoConfig);
    std::vector<uint8_t> seen(t.records.size(), 0);
    std::vector<uint32_t> queue{home};
    seen[home] = 1;
    for (std::size_t qi = 0; qi < queue.size() && !seen[target]; ++qi) {
      const uint32_t i = queue[qi];
      const search::ConfigRecord& ri = t.records[i];
      const search::GridCoords ci = search::grid_coords(i, n);
      const auto visit = [&](const search::GridCoords& cj, int f) {
        const uint32_t j = search::config_index(cj, n);
        if (seen[j] || !t.records[j].has(search::kFeasible)) return;
        if (t.records[j].margin_m[f - 1] < edge_margin_m || banned.count({i, j})) return;
        seen[j] = 1;
        parent[j] = i;
        queue.push_back(j);
      };
      // Foot 1 is the grid's anchor: moving it by d is the same layout as moving feet 2-4 by -d.
      if (ri.margin_m[0] >= (i == home ? -kHomeSlack : edge_margin_m)) {
        for (int dx = -(n - 1); dx <= n - 1; ++dx)
          for (int dy = -(n - 1); dy <= n - 1; ++dy) {
            if (dx == 0 && dy == 0) continue;
            search::GridCoords cj = ci;
            bool inside = true;
            for (int f = 0; f < 3; ++f) {
              cj[2 * f] -= dx;
              cj[2 * f + 1] -= dy;
              inside = inside && cj[2 * f] >= 0 && cj[2 * f] < n && cj[2 * f + 1] >= 0 && cj[2 * f + 1] < n;
            }
            if (inside) visit(cj, 1);
          }
      }
      for (int f = 2; f <= 4; ++f) {
        if (ri.margin_m[f - 1] < (i == home ? -kHomeSlack : edge_margin_m)) continue;
        for (int ix = 0; ix < n; ++ix)
          for (int iy = 0; iy < n; ++iy) {
            search::GridCoords cj = ci;
            cj[2 * (f - 2)] = ix;
            cj[2 * (f - 2) + 1] = iy;
            if (cj != ci) visit(cj, f);
          }
      }
    }
    if (!seen[target])
      return fail("no route of stable foot moves on the grid" + (last_failure.empty() ? "" : " (last swing failure: " + last_failure + ")"));
    const std::vector<uint32_t> nodes = path_from_parents(parent, home, target);
    // Grid coordinates are relative to foot 1 at its grid point; after a foot-1 move the world
    // frame is offset by that move.
    Route route;
    search::Vec2 offset{0.0, 0.0};
    for (std::size_t k = 1; k < nodes.size(); ++k) {
      const search::GridCoords a = search::grid_coords(nodes[k - 1], n), b = search::grid_coords(nodes[k], n);
      int changed = 0, foot = 0;
      for (int f = 2; f <= 4; ++f)
        if (a[2 * (f - 2)] != b[2 * (f - 2)] || a[2 * (f - 2) + 1] != b[2 * (f - 2) + 1]) {
          ++changed;
          foot = f;
        }
      if (changed == 1) {
        const search::Vec2 p = g.feet_xy_m(b)[foot - 1];
        route.push_back({foot, {p.x + offset.x, p.y + offset.y}});
      } else {
        offset.x -= (b[0] - a[0]) * g.spacing_m;
        offset.y -= (b[1] - a[1]) * g.spacing_m;
        route.push_back({1, {g.foot1_xy_m.x + offset.x, g.foot1_xy_m.y + offset.y}});
      }
    }
    std::size_t bad_move = 0;
    const Attempt sim = simulate_route(kin, start, route, lift_m, m, swing_margin_m, &bad_move);
    if (sim.ok) return route;
    last_failure = sim.failure;
    banned.insert({nodes[bad_move], nodes[bad_move + 1]});
  }
  return fail("no verified route after " + std::to_string(kMaxAttempts) + " tries (last swing failure: " + last_failure + ")");
}

namespace {

// dt_s: time between the planner's samples at time scale 1.
GeneratedSequence finish_sequence(GeneratedSequence s, const std::string& name, const Pose6& first, const Pose6& last,
                                  bool first_is_stand, const GenerateOptions& opt, double dt_s, const std::string& what) {
  if (s.poses.size() < 2) throw std::runtime_error(what + ": empty sequence");
  const double tol_first = first_is_stand ? kStandJoinToleranceRad : kJoinToleranceRad;
  const double tol_last = first_is_stand ? kJoinToleranceRad : kStandJoinToleranceRad;
  if (max_abs_diff(s.poses.front(), first) > tol_first || max_abs_diff(s.poses.back(), last) > tol_last)
    throw std::runtime_error(what + ": sequence does not join its end poses (mismatch " +
                             std::to_string(max_abs_diff(s.poses.front(), first)) + " / " +
                             std::to_string(max_abs_diff(s.poses.back(), last)) + " rad)");
  s.poses.front() = first;  // exact joins, as tables::validate requires
  s.poses.back() = last;
  std::vector<Pose6> keys;
  double segment_s = dt_s;
  s.keys = choose_sequence(s.poses, dt_s, opt.max_interp_error_deg, &keys, &segment_s);
  s.poses = std::move(keys);
  s.segment_s = segment_s;
  s.name = name;
  return s;
}

}  // namespace

GeneratedSet generate(const Kinematics& kin, const Selection& sel, const GenerateOptions& opt,
                      const std::string& robot_source, const std::string& selection_source,
                      const std::string& selection_text) {
  const gait::RobotDescription& d = kin.description();
  if (opt.dense_samples_per_part < 4 || opt.dense_samples_per_part % 2 != 0)
    throw std::runtime_error("dense_samples_per_part must be even and >= 4 (entry/exit routes use half of it), got " +
                             std::to_string(opt.dense_samples_per_part));
  if (sel.robot_hash != d.content_hash)
    throw std::runtime_error(selection_source + ": robot_hash " + sel.robot_hash + " was selected for another robot description than " +
                             robot_source + " (" + d.content_hash + "); rerun crawl6-tablegen select");
  GeneratedSet set;
  set.robot_hash = d.content_hash;
  set.robot_source = robot_source;
  set.selection_source = selection_source;
  {
    char opts[160];
    std::snprintf(opts, sizeof opts, "|%d|%.17g|%.17g|%.17g", opt.dense_samples_per_part, opt.max_interp_error_deg,
                  opt.move_duration_s, opt.min_sequence_margin_m);
    const std::string all = selection_text + opts;
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016" PRIx64, search::fnv1a64(all.data(), all.size()));
    set.search_hash = hex;
  }
  set.stand = to_pose(kin.home().q_rad);
  for (int j = 0; j < 6; ++j) {
    set.min_angle_rad[j] = d.servos[j].min_angle_rad;
    set.max_angle_rad[j] = d.servos[j].max_angle_rad;
  }
  const IkResult grid_home = stance_of(kin, sel.home_feet_m, selection_source + ": home_feet_m");
  const int seq_m = opt.dense_samples_per_part / 2;
  const double seq_dt_s = opt.move_duration_s / (3.0 * seq_m);

  for (const GaitSpec& g : sel.gaits) {
    const std::string what = "gait '" + g.name + "'";
    GeneratedGait out;
    out.spec = g;
    const search::CycleMotion motion = motion_of(g);
    search::PathOptions popt;
    popt.samples_per_part = opt.dense_samples_per_part;
    const search::PathResult path = search::evaluate_cycle(kin, g.initial_feet_m, g.sequence, motion, popt);
    if (!path.feasible) throw std::runtime_error(what + ": path no longer feasible: " + path.failure);
    std::vector<Pose6> dense, verify;
    for (std::size_t i = 0; i + 1 < path.samples.size(); ++i) dense.push_back(to_pose(path.samples[i].q_rad));
    // The error is measured on a 3x denser IK trajectory, so two thirds of its phases are ones
    // the keyframes were never taken from.
    search::PathOptions vopt = popt;
    vopt.samples_per_part = 3 * opt.dense_samples_per_part;
    const search::PathResult check = search::evaluate_cycle(kin, g.initial_feet_m, g.sequence, motion, vopt);
    if (!check.feasible) throw std::runtime_error(what + ": verification path not feasible: " + check.failure);
    for (std::size_t i = 0; i + 1 < check.samples.size(); ++i) verify.push_back(to_pose(check.samples[i].q_rad));
    out.keys = choose_periodic(dense, verify, opt.max_interp_error_deg, &out.keyframes);
    for (int k = 0; k < 4; ++k) out.transition_keyframe[k] = k * out.keys.keyframes / 4;
    out.closure_error_rad = path.closure_error_rad;
    out.cycle_step_m = g.step_m;
    if (g.spin) {
      const IkResult tp0 = stance_of(kin, g.initial_feet_m, what + " TP0");
      const double a = g.beta_rad, bx = tp0.base.position_m.x() - g.spin_centre_m.x,
                   by = tp0.base.position_m.y() - g.spin_centre_m.y;
      const double dx = (std::cos(a) - 1) * bx - std::sin(a) * by, dy = std::sin(a) * bx + (std::cos(a) - 1) * by;
      const double yaw = std::atan2(tp0.base.rotation(1, 0), tp0.base.rotation(0, 0));
      out.cycle_step_m = {std::cos(yaw) * dx + std::sin(yaw) * dy, -std::sin(yaw) * dx + std::cos(yaw) * dy};
    }
    out.avg_margin_m = path.avg_margin_m;
    out.min_margin_m = path.min_margin_m;

    // Entry = route 0 from the home stance; exit k = route k played backwards (quasi-static
    // motion is reversible: the same poses, the same stability).
    if (g.routes[0].empty()) throw std::runtime_error(what + ": the selection has no entry route (routes[0])");
    for (int k = 0; k < 4; ++k) {
      if (g.routes[k].empty()) continue;
      std::string why;
      GeneratedSequence r = play_route(kin, grid_home, g.routes[k], g.lift_height_m, seq_m, opt.min_sequence_margin_m, &why);
      if (!why.empty()) throw std::runtime_error(what + " route " + std::to_string(k) + ": " + why);
      const Pose6& tp = out.keyframes[out.transition_keyframe[k]];
      if (k == 0) out.entry = finish_sequence(r, g.name + "_entry", set.stand, tp, true, opt, seq_dt_s, what + " entry");
      std::reverse(r.poses.begin(), r.poses.end());
      std::reverse(r.foot_order.begin(), r.foot_order.end());
      out.exit[k] = finish_sequence(std::move(r), g.name + "_exit" + std::to_string(k), tp, set.stand, false, opt, seq_dt_s,
                                    what + " exit " + std::to_string(k));
    }
    set.gaits.push_back(std::move(out));
  }
  return set;
}

std::string emit_cpp(const GeneratedSet& set) {
  std::ostringstream o;
  o << "// generated by crawl6-tablegen from " << set.robot_source << " (robot " << set.robot_hash << ") and "
    << set.selection_source << " (search " << set.search_hash << "), do not edit\n";
  o << "// Regenerate: make tables (tools/tablegen); tests/tools/tablegen checks this file is up to date.\n";
  o << "#include \"firmware/builtin_tables.h\"\n\nnamespace crawl6::tables {\nnamespace {\n\n";
  for (const GeneratedGait& g : set.gaits) {
    const std::string id = ident(g.spec.name);
    o << "// " << g.spec.name << ": " << g.spec.description << "\n// sequence " << search::gait_name(g.spec.sequence)
      << ", " << g.keys.keyframes << " keyframes (max interpolation error " << num(g.keys.max_error_deg) << " deg vs "
      << g.keys.dense_samples << " IK samples), closure " << num(g.closure_error_rad) << " rad, average margin "
      << num(g.avg_margin_m) << " m, min margin " << num(g.min_margin_m) << " m\n";
    emit_poses(o, id + "Keys", g.keyframes);
    o << "\n";
    emit_sequence(o, id + "Entry", g.entry);
    for (int k = 0; k < 4; ++k)
      if (!g.exit[k].poses.empty()) emit_sequence(o, id + "Exit" + std::to_string(k), g.exit[k]);
    // Four steps turn each foot once by beta: the stance (and the body) turns by beta per cycle.
    const double rotation = g.spec.spin ? g.spec.beta_rad : 0.0;
    o << "constexpr GaitTable " << id << "{\n    \"" << g.spec.name << "\",\n    \"" << g.spec.description << "\",\n    "
      << num(g.spec.default_period_s) << ", " << num(g.spec.min_period_s) << ", " << num(g.spec.max_period_s) << ",\n    "
      << id << "Keys, " << g.keyframes.size() << ",\n    {" << g.transition_keyframe[0] << ", " << g.transition_keyframe[1]
      << ", " << g.transition_keyframe[2] << ", " << g.transition_keyframe[3] << "},\n    {" << num(g.cycle_step_m.x) << ", "
      << num(g.cycle_step_m.y) << "},\n    " << num(rotation) << ",\n    &" << id << "Entry,\n    {";
    for (int k = 0; k < 4; ++k)
      o << (k ? ", " : "") << (g.exit[k].poses.empty() ? std::string("nullptr") : "&" + id + "Exit" + std::to_string(k));
    o << "},\n    \"" << set.robot_hash << "\",\n    \"" << set.search_hash << "\"};\n\n";
  }
  o << "constexpr const GaitTable* kGaits[] = {";
  for (std::size_t i = 0; i < set.gaits.size(); ++i) o << (i ? ", " : "") << "&" << ident(set.gaits[i].spec.name);
  o << "};\n\n}  // namespace\n\nconst TableSet& builtin_table_set() {\n  static const TableSet set{\"" << set.robot_hash
    << "\", Pose{{";
  for (int j = 0; j < 6; ++j) o << (j ? ", " : "") << num(set.stand[j]);
  o << "}},\n      JointLimits{{";
  for (int j = 0; j < 6; ++j) o << (j ? ", " : "") << num(set.min_angle_rad[j]);
  o << "}, {";
  for (int j = 0; j < 6; ++j) o << (j ? ", " : "") << num(set.max_angle_rad[j]);
  o << "}},\n      kGaits, " << set.gaits.size() << "};\n  return set;\n}\n\n}  // namespace crawl6::tables\n";
  return o.str();
}

}  // namespace crawl6::tools::tablegen
