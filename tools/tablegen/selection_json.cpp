// tablegen's JSON files: the selection file (written by select, read by generate) and the gait
// requests file; every bad field is refused with the file and the field's path.
#include "tools/tablegen/selection_json.h"

#include <cmath>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace crawl6::tools::tablegen {

using nlohmann::json;

namespace {

// For the record: how the gait was ranked and how its margin stands servo errors.
json robustness_to_json(const GaitSpec& g) {
  const search::CycleRobustness& r = g.robustness;
  return {{"ranking", search::ranking_name(g.ranking)},
          {"nominal_worst_margin_m", r.nominal_worst_margin_m},
          {"robust_worst_margin_m", r.robust_worst_margin_m},
          {"tipping_fraction", r.tipping_fraction},
          {"robust_tipping_fraction", r.robust_tipping_fraction},
          {"liftoff_margin_m", r.liftoff_margin_m},
          {"robust_liftoff_margin_m", r.robust_liftoff_margin_m},
          {"edge_lifts", r.edge_lifts},
          {"worst_servo", r.worst_servo},
          {"worst_phase", r.worst_phase}};
}

void robustness_from_json(const json& j, GaitSpec* g) {
  if (!j.is_object()) return;
  search::CycleRobustness& r = g->robustness;
  if (j.contains("ranking") && j["ranking"].is_string())
    search::parse_ranking(j["ranking"].get<std::string>().c_str(), &g->ranking);
  r.nominal_worst_margin_m = j.value("nominal_worst_margin_m", 0.0);
  r.robust_worst_margin_m = j.value("robust_worst_margin_m", 0.0);
  r.tipping_fraction = j.value("tipping_fraction", 0.0);
  r.robust_tipping_fraction = j.value("robust_tipping_fraction", 0.0);
  r.liftoff_margin_m = j.value("liftoff_margin_m", r.liftoff_margin_m);
  r.robust_liftoff_margin_m = j.value("robust_liftoff_margin_m", r.robust_liftoff_margin_m);
  r.edge_lifts = j.value("edge_lifts", 0);
  r.worst_servo = j.value("worst_servo", 0);
  r.worst_phase = j.value("worst_phase", 0.0);
  r.evaluated = true;
}

json route_to_json(const Route& r) {
  json moves = json::array();
  for (const FootMove& mv : r) moves.push_back({{"foot", mv.foot}, {"to_m", {mv.to_m.x, mv.to_m.y}}});
  return moves;
}

// A list of {foot, to_m}; rw names it in errors.
Route route_from_json(const json& r, const std::string& rw) {
  if (!r.is_array()) throw std::runtime_error(rw + ": a list of {foot, to_m}");
  Route out;
  for (std::size_t m = 0; m < r.size(); ++m) {
    const std::string mw = rw + "[" + std::to_string(m) + "]";
    FootMove mv;
    if (!r[m].contains("foot") || !r[m]["foot"].is_number_integer() || r[m]["foot"].get<int>() < 1 || r[m]["foot"].get<int>() > 4)
      throw std::runtime_error(mw + ".foot: 1..4");
    mv.foot = r[m]["foot"].get<int>();
    if (!r[m].contains("to_m") || !r[m]["to_m"].is_array() || r[m]["to_m"].size() != 2 || !r[m]["to_m"][0].is_number() ||
        !r[m]["to_m"][1].is_number())
      throw std::runtime_error(mw + ".to_m: [x, y] in m");
    mv.to_m = {r[m]["to_m"][0].get<double>(), r[m]["to_m"][1].get<double>()};
    out.push_back(mv);
  }
  return out;
}

json gait_to_json(const GaitSpec& g) {
  json feet = json::array();
  for (const auto& f : g.initial_feet_m) feet.push_back({f.x, f.y});
  json j = {{"name", g.name},
            {"description", g.description},
            {"kind", g.arc ? "arc" : g.spin ? "spin" : "crawl"},
            {"sequence", search::gait_name(g.sequence)},
            {"initial_feet_m", feet},
            {"lift_height_m", g.lift_height_m},
            {"period_s", {{"default", g.default_period_s}, {"min", g.min_period_s}, {"max", g.max_period_s}}},
            {"search", {{"avg_margin_m", g.avg_margin_m}, {"min_margin_m", g.min_margin_m}}}};
  if (g.robustness.evaluated) j["search"]["robustness"] = robustness_to_json(g);
  const search::CycleMotion motion = motion_of(g);
  if (motion.slides(0) || motion.slides(1) || motion.slides(2) || motion.slides(3)) {  // written only when used, so gaits without slides keep their entries
    json sl = json::array();
    for (const auto& d : g.lift_slide_m) sl.push_back({d.x, d.y});
    j["lift_slide_m"] = sl;
  }
  j["routes"] = json::array();
  for (const Route& r : g.routes) j["routes"].push_back(route_to_json(r));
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

json parse(const std::string& text_in, const std::string& source) {
  try {
    return json::parse(text_in);
  } catch (const json::exception& e) {
    throw std::runtime_error(source + ": not JSON: " + e.what());
  }
}

// `format`, `version` 1 and a non-empty `gaits` list: what both files start with.
void check_header(const json& j, const std::string& format, const std::string& source) {
  if (!j.is_object() || j.value("format", "") != format)
    throw std::runtime_error(source + ": format: expected \"" + format + "\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    throw std::runtime_error(source + ": version: only version 1 is understood");
  if (!j.contains("gaits") || !j["gaits"].is_array() || j["gaits"].empty())
    throw std::runtime_error(source + ": gaits: missing or empty");
}

bool valid_name(const std::string& name) {
  return !name.empty() && name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == std::string::npos;
}

// The keys a requests file's gait may have; anything else is a typo the file's author should hear of.
void only_known_keys(const json& e, const std::set<std::string>& known, const std::string& where) {
  for (auto it = e.begin(); it != e.end(); ++it)
    if (!known.count(it.key())) throw std::runtime_error(where + "." + it.key() + ": unknown key");
}

// An optional boolean key, false when absent.
bool optional_flag(const json& e, const std::string& key, const std::string& where) {
  if (!e.contains(key)) return false;
  if (!e[key].is_boolean()) throw std::runtime_error(where + "." + key + ": true or false");
  return e[key].get<bool>();
}

// Swing height of the foot contact point (crawls and spins): [0.01, 0.06] m, default 0.03.
void read_lift_height(const json& e, const std::string& w, GaitRequest* r) {
  if (!e.contains("lift_height_m")) return;
  r->lift_height_m = number(e, "lift_height_m", w);
  if (!(r->lift_height_m >= 0.01 && r->lift_height_m <= 0.06))
    throw std::runtime_error(w + ".lift_height_m: must be in [0.01, 0.06] m, got " + std::to_string(r->lift_height_m));
}

GaitRequest request_from_json(const json& e, const std::string& w) {
  if (!e.is_object()) throw std::runtime_error(w + ": an object {name, description, kind, sequence, ...}");
  GaitRequest r;
  r.name = text(e, "name", w);
  if (!valid_name(r.name)) throw std::runtime_error(w + ".name: use [a-z0-9_]+, got \"" + r.name + "\"");
  r.description = text(e, "description", w);
  const std::string kind = text(e, "kind", w);
  if (kind != "crawl" && kind != "spin" && kind != "arc")
    throw std::runtime_error(w + ".kind: crawl, spin or arc, got \"" + kind + "\"");
  r.spin = kind == "spin";
  r.arc = kind == "arc";
  r.sequence = text(e, "sequence", w);
  search::GaitSequence seq{};
  try {
    seq = search::parse_gait(r.sequence);
  } catch (const std::invalid_argument& ex) {
    throw std::runtime_error(w + ".sequence: " + ex.what());
  }
  if (e.contains("ranking")) {
    if (!e["ranking"].is_string() || !search::parse_ranking(e["ranking"].get<std::string>().c_str(), &r.ranking))
      throw std::runtime_error(w + ".ranking: \"robust\" or \"nominal\"");
    r.has_ranking = true;
  }
  if (e.contains("choose")) {
    const std::string c = e["choose"].is_string() ? e["choose"].get<std::string>() : std::string();
    if (c != "first" && c != "quickest_routes")
      throw std::runtime_error(w + ".choose: \"first\" or \"quickest_routes\"");
    r.quickest_routes = c == "quickest_routes";
  }
  if (e.contains("candidate")) {
    if (!e["candidate"].is_number_integer() || e["candidate"].get<int>() < 1 || e["candidate"].get<int>() > 10000)
      throw std::runtime_error(w + ".candidate: the rank (1 = first) of the candidate to keep, an integer in [1, 10000]");
    if (e.contains("choose")) throw std::runtime_error(w + ".candidate: give either candidate or choose, not both");
    r.candidate = e["candidate"].get<int>();
  }
  if (r.arc) {
    only_known_keys(e, {"name", "description", "kind", "sequence", "step", "turn_deg", "lift_slides", "lift_height_m", "ranking",
                        "choose", "candidate", "note"}, w);
    const std::string sw = w + ".step: [mx, 0] in grid steps along the body's x axis, mx a non-zero integer";
    if (!e.contains("step") || !e["step"].is_array() || e["step"].size() != 2 || !e["step"][0].is_number_integer() ||
        !e["step"][1].is_number_integer() || e["step"][0].get<int>() == 0 || e["step"][1].get<int>() != 0)
      throw std::runtime_error(sw);
    r.step = {e["step"][0].get<int>(), 0};
    r.beta_deg = number(e, "turn_deg", w);
    if (r.beta_deg == 0.0 || std::fabs(r.beta_deg) > 45.0)
      throw std::runtime_error(w + ".turn_deg: turn per cycle in degrees, > 0 left (anticlockwise), < 0 right, "
                               "magnitude in (0, 45], got " + std::to_string(r.beta_deg));
    if (seq[0] != 1) throw std::runtime_error(w + ".sequence: an arc's sequence starts with foot 1, got \"" + r.sequence + "\"");
    r.lift_slides = optional_flag(e, "lift_slides", w);
    read_lift_height(e, w, &r);
    return r;
  }
  if (!r.spin) {
    only_known_keys(e, {"name", "description", "kind", "sequence", "step", "lift_height_m", "ranking", "choose", "candidate", "note"}, w);
    const std::string sw = w + ".step: [mx, my] in grid steps, integers, not both 0";
    if (!e.contains("step") || !e["step"].is_array() || e["step"].size() != 2 || !e["step"][0].is_number_integer() ||
        !e["step"][1].is_number_integer())
      throw std::runtime_error(sw);
    r.step = {e["step"][0].get<int>(), e["step"][1].get<int>()};
    if (r.step.mx == 0 && r.step.my == 0) throw std::runtime_error(sw);
    read_lift_height(e, w, &r);
    return r;
  }
  only_known_keys(e, {"name", "description", "kind", "sequence", "beta_deg", "lift_slides", "lift_slide_target_mm", "lift_height_m", "objective",
                      "ranking", "choose", "candidate", "note"}, w);
  r.beta_deg = number(e, "beta_deg", w);
  if (r.beta_deg == 0.0 || std::fabs(r.beta_deg) > 45.0) throw std::runtime_error(w + ".beta_deg: must be in (0, 45] in magnitude");
  // The grid's turning sense of a spin sequence (search::refine_spin): the sign must agree.
  if ((seq[1] == 2) != (r.beta_deg > 0))
    throw std::runtime_error(w + ".beta_deg: sequence 1234 turns anticlockwise (beta_deg > 0), 1432 clockwise (< 0)");
  r.lift_slides = optional_flag(e, "lift_slides", w);
  if (e.contains("lift_slide_target_mm")) {
    const double mm = number(e, "lift_slide_target_mm", w);
    if (!(mm >= 1.0 && mm <= 15.0)) throw std::runtime_error(w + ".lift_slide_target_mm: must be in [1, 15] mm");
    r.lift_slide_target_m = mm * 1e-3;
  }
  read_lift_height(e, w, &r);
  if (e.contains("objective")) {
    const std::string o = e["objective"].is_string() ? e["objective"].get<std::string>() : "";
    if (o == "cycle") r.objective = search::SpinObjective::cycle;
    else if (o == "liftoff") r.objective = search::SpinObjective::liftoff;
    else throw std::runtime_error(w + ".objective: \"cycle\" or \"liftoff\"");
  }
  return r;
}

}  // namespace

std::string selection_to_json(const Selection& s) {
  json j = {{"format", "crawl6 gait selection"}, {"version", s.format_version}, {"robot_hash", s.robot_hash}};
  j["home_feet_m"] = json::array();
  for (const auto& f : s.home_feet_m) j["home_feet_m"].push_back({f.x, f.y});
  j["gaits"] = json::array();
  for (const auto& g : s.gaits) j["gaits"].push_back(gait_to_json(g));
  if (!s.switches.empty()) {  // written only when there are any, so older selections read the same
    j["switches"] = json::array();
    for (const SwitchSpec& w : s.switches)
      j["switches"].push_back(
          {{"from", w.from}, {"from_tp", w.from_tp}, {"to", w.to}, {"to_tp", w.to_tp}, {"route", route_to_json(w.route)}});
  }
  return j.dump(1) + "\n";
}

Selection selection_from_json(const std::string& text_in, const std::string& source) {
  const json j = parse(text_in, source);
  check_header(j, "crawl6 gait selection", source);
  Selection s;
  s.robot_hash = text(j, "robot_hash", source);
  s.home_feet_m = feet_xy(j, "home_feet_m", source + ": ");
  for (std::size_t i = 0; i < j["gaits"].size(); ++i) {
    const json& e = j["gaits"][i];
    const std::string w = source + ": gaits[" + std::to_string(i) + "]";
    GaitSpec g;
    g.name = text(e, "name", w);
    if (!valid_name(g.name))
      throw std::runtime_error(w + ".name: use [a-z0-9_]+, got \"" + g.name + "\"");
    g.description = text(e, "description", w);
    const std::string kind = text(e, "kind", w);
    if (kind != "crawl" && kind != "spin" && kind != "arc")
      throw std::runtime_error(w + ".kind: crawl, spin or arc, got \"" + kind + "\"");
    g.spin = kind == "spin" || kind == "arc";
    g.arc = kind == "arc";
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
      if (e["search"].contains("robustness")) robustness_from_json(e["search"]["robustness"], &g);
    }
    if (!e.contains("routes") || !e["routes"].is_array() || e["routes"].size() != 4)
      throw std::runtime_error(w + ".routes: four lists of foot moves (home -> transition point k)");
    for (int k = 0; k < 4; ++k) g.routes[k] = route_from_json(e["routes"][k], w + ".routes[" + std::to_string(k) + "]");
    if (g.routes[0].empty()) throw std::runtime_error(w + ".routes[0]: the entry route must not be empty");
    for (const auto& other : s.gaits)
      if (other.name == g.name) throw std::runtime_error(w + ".name: \"" + g.name + "\" appears twice");
    s.gaits.push_back(g);
  }
  if (j.contains("switches")) {
    if (!j["switches"].is_array()) throw std::runtime_error(source + ": switches: a list of {from, from_tp, to, to_tp, route}");
    for (std::size_t i = 0; i < j["switches"].size(); ++i) {
      const json& e = j["switches"][i];
      const std::string w = source + ": switches[" + std::to_string(i) + "]";
      SwitchSpec sw;
      sw.from = text(e, "from", w);
      sw.to = text(e, "to", w);
      const auto known = [&](const std::string& name, const char* key) {
        for (const auto& g : s.gaits)
          if (g.name == name) return;
        throw std::runtime_error(w + "." + key + ": \"" + name + "\" is not a gait of this selection");
      };
      known(sw.from, "from");
      known(sw.to, "to");
      if (sw.from == sw.to) throw std::runtime_error(w + ".to: a switch needs two different gaits, got \"" + sw.to + "\" twice");
      for (const char* key : {"from_tp", "to_tp"}) {
        if (!e.contains(key) || !e[key].is_number_integer() || e[key].get<int>() < 0 || e[key].get<int>() > 3)
          throw std::runtime_error(w + "." + key + ": a transition point 0..3");
      }
      sw.from_tp = e["from_tp"].get<int>();
      sw.to_tp = e["to_tp"].get<int>();
      if (!e.contains("route")) throw std::runtime_error(w + ".route: missing");
      sw.route = route_from_json(e["route"], w + ".route");
      for (const SwitchSpec& o : s.switches)
        if (o.from == sw.from && o.from_tp == sw.from_tp && o.to == sw.to)
          throw std::runtime_error(w + ": a second switch " + sw.from + " TP" + std::to_string(sw.from_tp) + " -> " + sw.to);
      s.switches.push_back(sw);
    }
  }
  return s;
}

std::vector<GaitRequest> requests_from_json(const std::string& text_in, const std::string& source) {
  const json j = parse(text_in, source);
  check_header(j, "crawl6 gait requests", source);
  std::vector<GaitRequest> out;
  for (std::size_t i = 0; i < j["gaits"].size(); ++i) {
    const std::string w = source + ": gaits[" + std::to_string(i) + "]";
    GaitRequest r = request_from_json(j["gaits"][i], w);
    for (const GaitRequest& other : out)
      if (other.name == r.name) throw std::runtime_error(w + ".name: \"" + r.name + "\" appears twice");
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace crawl6::tools::tablegen
