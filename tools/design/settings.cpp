// TOML bounds/weights file of crawl6-design: every key checked, errors name file, key and range.
#include "tools/design/settings.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <toml++/toml.h>

#include "tools/design/geometry.h"

namespace crawl6::tools::design {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

struct Ctx {
  const std::string& src;
  [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
    throw std::runtime_error(src + ": " + key + ": " + msg);
  }
  void only(const toml::table& t, const std::string& path, std::initializer_list<const char*> allowed) const {
    for (const auto& [k, v] : t) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || k.str() == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(path.empty() ? std::string(k.str()) : path + "." + std::string(k.str()), "unknown key (allowed: " + list + ")");
      }
    }
  }
  double number(const toml::table& t, const std::string& path, const char* key, double def, double lo, double hi) const {
    const toml::node* n = t.get(key);
    const std::string k = path + "." + key;
    if (!n) return def;
    double v;
    if (auto f = n->value_exact<double>()) v = *f;
    else if (auto i = n->value_exact<int64_t>()) v = static_cast<double>(*i);
    else fail(k, "must be a number");
    if (!(v >= lo && v <= hi)) fail(k, num(v) + " outside the allowed range [" + num(lo) + ", " + num(hi) + "]");
    return v;
  }
  int integer(const toml::table& t, const std::string& path, const char* key, int def, int lo, int hi) const {
    const toml::node* n = t.get(key);
    const std::string k = path + "." + key;
    if (!n) return def;
    auto i = n->value_exact<int64_t>();
    if (!i) fail(k, "must be an integer");
    if (*i < lo || *i > hi) fail(k, std::to_string(*i) + " outside the allowed range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(*i);
  }
  const toml::table* section(const toml::table& root, const char* key) const {
    const toml::node* n = root.get(key);
    if (!n) return nullptr;
    if (!n->is_table()) fail(key, "must be a table ([" + std::string(key) + "])");
    return n->as_table();
  }
};

}  // namespace

Settings parse_settings(const std::string& text, const std::string& source, const std::vector<double>& ref) {
  Settings s;
  s.source = source;
  s.text = text;
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw std::runtime_error(os.str());
  }
  const Ctx c{source};
  c.only(root, "", {"grid", "weights", "spin", "checks", "parameters"});
  if (const toml::table* g = c.section(root, "grid")) {
    c.only(*g, "grid", {"screen_n", "full_n"});
    s.screen_n = c.integer(*g, "grid", "screen_n", s.screen_n, 3, 9);
    s.full_n = c.integer(*g, "grid", "full_n", s.full_n, 3, 11);
    if (s.full_n < s.screen_n)
      c.fail("grid.full_n", std::to_string(s.full_n) + " must be >= grid.screen_n = " + std::to_string(s.screen_n));
  }
  if (const toml::table* w = c.section(root, "weights")) {
    c.only(*w, "weights", {"transition_margin_per_mm", "feasible_per_percent", "spin_margin_per_mm", "type1_per_decade",
                           "type2_per_decade"});
    Weights& W = s.weights;
    W.transition_margin_per_mm = c.number(*w, "weights", "transition_margin_per_mm", W.transition_margin_per_mm, 0, 1e3);
    W.feasible_per_percent = c.number(*w, "weights", "feasible_per_percent", W.feasible_per_percent, 0, 1e3);
    W.spin_margin_per_mm = c.number(*w, "weights", "spin_margin_per_mm", W.spin_margin_per_mm, 0, 1e3);
    W.type1_per_decade = c.number(*w, "weights", "type1_per_decade", W.type1_per_decade, 0, 1e3);
    W.type2_per_decade = c.number(*w, "weights", "type2_per_decade", W.type2_per_decade, 0, 1e3);
  }
  if (const toml::table* sp = c.section(root, "spin")) {
    c.only(*sp, "spin", {"beta_deg", "starts", "samples_per_part", "missing_margin_mm"});
    s.spin.beta_deg = c.number(*sp, "spin", "beta_deg", s.spin.beta_deg, 0.5, 45.0);
    s.spin.starts = c.integer(*sp, "spin", "starts", s.spin.starts, 0, 1000);
    s.spin.samples_per_part = c.integer(*sp, "spin", "samples_per_part", s.spin.samples_per_part, 2, 100);
    s.spin.missing_margin_mm = c.number(*sp, "spin", "missing_margin_mm", s.spin.missing_margin_mm, -1e3, 0);
  }
  if (const toml::table* ch = c.section(root, "checks")) {
    c.only(*ch, "checks", {"max_type1_condition", "max_type2_condition"});
    s.checks.max_type1_condition = c.number(*ch, "checks", "max_type1_condition", s.checks.max_type1_condition, 1, 1e12);
    s.checks.max_type2_condition = c.number(*ch, "checks", "max_type2_condition", s.checks.max_type2_condition, 1, 1e12);
  }
  const auto& specs = param_specs();
  if (const toml::table* pt = c.section(root, "parameters")) {
    std::vector<bool> seen(specs.size(), false);
    for (const auto& [k, v] : *pt) {
      const std::string key = "parameters." + std::string(k.str());
      const int idx = param_index(std::string(k.str()));
      if (idx < 0) c.fail(key, "unknown parameter (crawl6-design --list-params shows them)");
      seen[idx] = true;
      const ParamSpec& sp = specs[idx];
      const toml::table* b = v.as_table();
      if (!b) c.fail(key, "must be a table { min = ..., max = ... } or { fixed = ... }");
      c.only(*b, key, {"min", "max", "fixed"});
      if (b->get("fixed")) {
        if (b->get("min") || b->get("max")) c.fail(key, "give either fixed or min/max, not both");
        s.fixed.push_back({idx, c.number(*b, key, "fixed", 0.0, sp.hard_min, sp.hard_max)});
        continue;
      }
      if (!b->get("min") || !b->get("max")) c.fail(key, "needs both min and max");
      FreeParam f;
      f.index = idx;
      f.min = c.number(*b, key, "min", 0.0, sp.hard_min, sp.hard_max);
      f.max = c.number(*b, key, "max", 0.0, sp.hard_min, sp.hard_max);
      if (!(f.min < f.max)) c.fail(key, "min " + num(f.min) + " must be < max " + num(f.max));
      if (!(ref[idx] >= f.min && ref[idx] <= f.max))
        c.fail(key, "[" + num(f.min) + ", " + num(f.max) + "] must contain the template's value " + num(ref[idx]));
      s.free.push_back(f);
    }
    std::sort(s.free.begin(), s.free.end(), [](const FreeParam& a, const FreeParam& b) { return a.index < b.index; });
  }
  if (s.free.empty()) c.fail("parameters", "no free parameter (give at least one { min, max })");
  return s;
}

Settings load_settings(const std::string& path, const std::vector<double>& reference) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open bounds file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_settings(ss.str(), path, reference);
}

std::vector<double> full_params(const Settings& s, const std::vector<double>& reference,
                                const std::vector<double>& free_values) {
  std::vector<double> p = reference;
  for (const auto& [i, v] : s.fixed) p[i] = v;
  for (size_t k = 0; k < s.free.size(); ++k) p[s.free[k].index] = free_values.at(k);
  return p;
}

}  // namespace crawl6::tools::design
