// Optimisation driver of crawl6-design (see optimize.h).
#include "tools/design/optimize.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <deque>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <nlopt.hpp>

#include "gait/robot_description.h"
#include "gait/search/grid.h"
#include "tools/design/geometry.h"
#include "tools/design/journal.h"
#include "tools/gait/progress.h"

namespace crawl6::tools::design {
namespace {

const std::map<std::string, nlopt::algorithm>& global_map() {
  static const std::map<std::string, nlopt::algorithm> m = {{"GN_CRS2_LM", nlopt::GN_CRS2_LM},
                                                           {"GN_ISRES", nlopt::GN_ISRES},
                                                           {"GN_DIRECT_L", nlopt::GN_DIRECT_L},
                                                           {"GN_DIRECT_L_RAND", nlopt::GN_DIRECT_L_RAND},
                                                           {"GN_ESCH", nlopt::GN_ESCH}};
  return m;
}
const std::map<std::string, nlopt::algorithm>& local_map() {
  static const std::map<std::string, nlopt::algorithm> m = {{"LN_BOBYQA", nlopt::LN_BOBYQA},
                                                           {"LN_COBYLA", nlopt::LN_COBYLA},
                                                           {"LN_SBPLX", nlopt::LN_SBPLX},
                                                           {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}};
  return m;
}
nlopt::algorithm lookup(const std::map<std::string, nlopt::algorithm>& m, const std::string& name, const char* what) {
  auto it = m.find(name);
  if (it != m.end()) return it->second;
  std::string list;
  for (const auto& [k, v] : m) list += (list.empty() ? "" : ", ") + k;
  throw std::runtime_error(std::string(what) + " '" + name + "': unknown (allowed: " + list + ")");
}

struct StopRun {
  int code;
};

struct Evaluated {
  int n;
  std::vector<double> x;  // free values
  Metrics m;
  int order;
};

class Driver {
 public:
  Driver(const Settings& s, const nlohmann::json& tmpl, const RunOptions& o, const Evaluator& eval)
      : s_(s), o_(o), eval_(eval), ref_(extract_params(tmpl)),
        journal_(o.journal_path, run_identity(s, tmpl, o), o.resume),
        line_(o.progress ? stderr : nullptr, "design evaluations",
              static_cast<uint64_t>(2 + o.global_evals + o.survivors + o.local_evals), ::isatty(2) == 1) {}

  std::vector<double> to_x(const double* u) const {
    std::vector<double> x(s_.free.size());
    for (size_t k = 0; k < x.size(); ++k) x[k] = s_.free[k].min + u[k] * (s_.free[k].max - s_.free[k].min);
    return x;
  }
  std::vector<double> to_u(const std::vector<double>& x) const {
    std::vector<double> u(x.size());
    for (size_t k = 0; k < x.size(); ++k) u[k] = (x[k] - s_.free[k].min) / (s_.free[k].max - s_.free[k].min);
    return u;
  }
  std::vector<double> reference_x() const {
    std::vector<double> x;
    for (const FreeParam& f : s_.free) x.push_back(ref_[f.index]);
    return x;
  }

  const Evaluated& evaluate(const std::vector<double>& x, int n) {
    Metrics m;
    if (journal_.find(n, x, &m)) {
      ++replayed_;
    } else {
      if (o_.stop && o_.stop->load()) throw StopRun{130};
      if (o_.stop_after > 0 && new_ >= o_.stop_after) throw StopRun{3};
      m = eval_(full_params(s_, ref_, x), n);
      journal_.add(n, x, m);
      ++new_;
    }
    m.objective = objective_value(m, s_.weights, s_.spin);
    all_.push_back({n, x, m, static_cast<int>(all_.size())});
    line_.update(all_.size());
    return all_.back();
  }

  // One NLopt stage maximising the objective on grid n from unit-box start u0.
  void stage(nlopt::algorithm alg, int budget, int n, std::vector<double> u0, bool local) {
    if (budget <= 0) return;
    nlopt::opt opt(alg, static_cast<unsigned>(u0.size()));
    opt.set_lower_bounds(std::vector<double>(u0.size(), 0.0));
    opt.set_upper_bounds(std::vector<double>(u0.size(), 1.0));
    opt.set_maxeval(budget);
    if (!local && o_.population > 0) opt.set_population(static_cast<unsigned>(o_.population));
    if (local) {
      opt.set_initial_step(o_.local_step);
      opt.set_xtol_rel(1e-4);
    }
    nlopt::srand(o_.seed);
    pending_stop_ = 0;
    opt.set_max_objective(
        [](unsigned dim, const double* u, double*, void* self) -> double {
          auto* d = static_cast<Driver*>(self);
          if (d->pending_stop_) throw nlopt::forced_stop();
          try {
            return d->evaluate(d->to_x(u), d->n_).m.objective;
          } catch (const StopRun& s) {
            d->pending_stop_ = s.code;
            throw nlopt::forced_stop();
          }
          (void)dim;
        },
        this);
    n_ = n;
    double f = 0.0;
    try {
      opt.optimize(u0, f);
    } catch (const nlopt::forced_stop&) {
    } catch (const nlopt::roundoff_limited&) {
    }
    if (pending_stop_) throw StopRun{pending_stop_};
  }

  RunResult run() {
    RunResult r;
    r.exit_code = 0;
    try {
      const std::vector<double> xr = reference_x();
      evaluate(xr, s_.screen_n);
      stage(lookup(global_map(), o_.global_algorithm, "--global"), o_.global_evals, s_.screen_n, to_u(xr), false);
      const size_t global_end = all_.size();
      // Survivors: the best distinct screen candidates, on the full grid (the reference always).
      std::vector<const Evaluated*> screen;
      for (size_t i = 0; i < global_end; ++i)
        if (all_[i].n == s_.screen_n && all_[i].m.status == 0) screen.push_back(&all_[i]);
      std::stable_sort(screen.begin(), screen.end(),
                       [](const Evaluated* a, const Evaluated* b) { return a->m.objective > b->m.objective; });
      std::vector<std::vector<double>> picks;
      for (const Evaluated* e : screen) {
        if (static_cast<int>(picks.size()) >= o_.survivors) break;
        if (std::find(picks.begin(), picks.end(), e->x) == picks.end()) picks.push_back(e->x);
      }
      const std::vector<double> survivors_copy = xr;
      r.reference_full = evaluate(survivors_copy, s_.full_n).m;
      for (const auto& x : picks) evaluate(x, s_.full_n);
      std::printf("screen (n = %d, %s): %zu evaluations, best objective %.3f; %zu survivors on n = %d\n", s_.screen_n,
                  o_.global_algorithm.c_str(), global_end, screen.empty() ? 0.0 : screen.front()->m.objective, picks.size(),
                  s_.full_n);
      const Evaluated* best = best_full();
      std::printf("survivors: best full-grid objective %.3f (reference %.3f)\n", best->m.objective, r.reference_full.objective);
      const int local_n = o_.local_n > 0 ? o_.local_n : s_.full_n;
      const size_t local_begin = all_.size();
      stage(lookup(local_map(), o_.local_algorithm, "--local"), o_.local_evals, local_n, to_u(best->x), true);
      if (local_n != s_.full_n) {
        // The local stage ran on a coarser grid: its best point is judged on the full grid.
        const Evaluated* lb = nullptr;
        for (size_t i = local_begin; i < all_.size(); ++i)
          if (all_[i].n == local_n && (!lb || all_[i].m.objective > lb->m.objective)) lb = &all_[i];
        if (lb) {
          const std::vector<double> x = lb->x;
          evaluate(x, s_.full_n);
        }
      }
      best = best_full();
      std::printf("local (n = %d, %s): best full-grid objective %.3f\n", local_n, o_.local_algorithm.c_str(), best->m.objective);
      r.best_full = best->m;
      r.best_params = full_params(s_, ref_, best->x);
    } catch (const StopRun& s) {
      r.exit_code = s.code;
    }
    line_.finish(all_.size());
    r.new_evaluations = new_;
    r.replayed = replayed_;
    return r;
  }

  const Evaluated* best_full() const {
    const Evaluated* best = nullptr;
    for (const Evaluated& e : all_)
      if (e.n == s_.full_n && (!best || e.m.objective > best->m.objective)) best = &e;
    return best;
  }

 private:
  const Settings& s_;
  const RunOptions& o_;
  const Evaluator& eval_;
  std::vector<double> ref_;
  Journal journal_;
  crawl6::tools::gait::ProgressLine line_;
  std::deque<Evaluated> all_;  // stable addresses: survivors point into it
  int new_ = 0, replayed_ = 0, n_ = 0, pending_stop_ = 0;
};

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string step_text(const Metrics& m) {
  if (m.best_sequence < 0) return "none";
  const auto& g = crawl6::gait::search::all_gait_sequences()[m.best_sequence];
  char b[120];
  std::snprintf(b, sizeof b, "[%d,%d,%d,%d] step (%.4f, %.4f) m", g[0], g[1], g[2], g[3], m.best_mx * m.step_spacing_m,
                m.best_my * m.step_spacing_m);
  return b;
}

void write_report(const std::string& path, const Settings& s, const RunOptions& o, const std::vector<double>& ref,
                  const RunResult& r) {
  std::ostringstream md;
  const Metrics& a = r.reference_full;
  const Metrics& b = r.best_full;
  md << "# crawl6-design: " << o.name << " against " << o.template_name << "\n\n";
  md << "Generated by crawl6-design (bounds " << s.source << ", global " << o.global_algorithm << " " << o.global_evals
     << " evaluations on n = " << s.screen_n << ", " << o.survivors << " survivors and local " << o.local_algorithm << " "
     << o.local_evals << " evaluations on n = " << (o.local_n > 0 ? o.local_n : s.full_n) << ", seed " << o.seed
     << "; every figure below on n = " << s.full_n << ").\n\n";
  md << "| figure (grid n = " << s.full_n << ") | reference | v2 |\n|---|---|---|\n";
  auto row = [&](const std::string& name, const std::string& x, const std::string& y) {
    md << "| " << name << " | " << x << " | " << y << " |\n";
  };
  row("objective", fmt("%.3f", a.objective), fmt("%.3f", b.objective));
  row("best transition-point margin, mm (straight gaits, all six sequences)", fmt("%.2f", 1000 * a.transition_margin_m),
      fmt("%.2f", 1000 * b.transition_margin_m));
  row("... its gait and step", step_text(a), step_text(b));
  const auto& seqs = crawl6::gait::search::all_gait_sequences();
  for (int i = 0; i < kSequenceCount; ++i) {
    char name[80];
    std::snprintf(name, sizeof name, "best margin of [%d,%d,%d,%d], mm (feasible samples)", seqs[i][0], seqs[i][1], seqs[i][2],
                  seqs[i][3]);
    auto cell = [&](const Metrics& m) {
      return m.sequence_feasible[i] ? fmt("%.2f", 1000 * m.sequence_margin_m[i]) + " (" + std::to_string(m.sequence_feasible[i]) + ")"
                                    : std::string("none");
    };
    row(name, cell(a), cell(b));
  }
  auto pct = [](const Metrics& m) {
    return std::to_string(m.feasible_configs) + " of " + std::to_string(m.grid_configs) + " (" +
           fmt("%.1f", m.grid_configs ? 100.0 * m.feasible_configs / m.grid_configs : 0.0) + " %)";
  };
  row("feasible configurations", pct(a), pct(b));
  row("feasible samples (all sequences, non-zero steps)", std::to_string(a.feasible_samples), std::to_string(b.feasible_samples));
  auto spin = [](const Metrics& m, int d) { return m.spin_found[d] ? fmt("%.2f", 1000 * m.spin_margin_m[d]) : std::string("none found"); };
  row("spin anticlockwise [1,2,3,4] worst lift-off margin, mm", spin(a, 0), spin(b, 0));
  row("spin clockwise [1,4,3,2] worst lift-off margin, mm", spin(a, 1), spin(b, 1));
  row("Type-1 condition at the standing pose", fmt("%.3g", a.type1_standing), fmt("%.3g", b.type1_standing));
  row("Type-1 condition, 90th percentile over feasible configurations", fmt("%.3g", a.type1_p90_feasible),
      fmt("%.3g", b.type1_p90_feasible));
  row("Type-2 condition at the standing pose (worst leg)", fmt("%.3g", a.type2_standing), fmt("%.3g", b.type2_standing));
  row("Type-2 condition, worst over sampled feasible configurations", fmt("%.3g", a.type2_max_feasible),
      fmt("%.3g", b.type2_max_feasible));
  md << "\nSpins: refine_spin (lift-off objective), " << s.spin.starts << " starts, beta " << s.spin.beta_deg
     << " deg per step, from the grid centre.\n\n| parameter | reference | v2 | bounds |\n|---|---|---|---|\n";
  const auto& specs = param_specs();
  for (size_t i = 0; i < specs.size(); ++i) {
    std::string bounds = "fixed";
    for (const FreeParam& f : s.free)
      if (f.index == static_cast<int>(i)) bounds = "[" + fmt("%.6g", f.min) + ", " + fmt("%.6g", f.max) + "]";
    md << "| " << specs[i].name << " | " << fmt("%.6g", ref[i]) << " | " << fmt("%.6g", r.best_params[i]) << " | " << bounds << " |\n";
  }
  std::ofstream out(path);
  out << md.str();
  if (!out) throw std::runtime_error(path + ": cannot write report");
}

}  // namespace

std::vector<std::string> global_algorithms() {
  std::vector<std::string> v;
  for (const auto& [k, a] : global_map()) v.push_back(k);
  return v;
}
std::vector<std::string> local_algorithms() {
  std::vector<std::string> v;
  for (const auto& [k, a] : local_map()) v.push_back(k);
  return v;
}

std::string run_identity(const Settings& s, const nlohmann::json& tmpl, const RunOptions& o) {
  std::ostringstream os;
  os << s.text << '\n' << tmpl.dump() << '\n' << o.global_algorithm << ' ' << o.local_algorithm << ' ' << o.population << ' '
     << o.seed << ' ' << o.survivors << ' ' << fmt("%a", o.local_step);
  return crawl6::gait::fnv1a64_hex(os.str());
}

RunResult run_design(const Settings& s, const nlohmann::json& tmpl, const RunOptions& o, const Evaluator& eval) {
  lookup(global_map(), o.global_algorithm, "--global");
  lookup(local_map(), o.local_algorithm, "--local");
  Driver d(s, tmpl, o, eval);
  RunResult r = d.run();
  if (r.exit_code != 0) return r;
  if (!o.out_json.empty()) {
    nlohmann::json out = build_description(tmpl, r.best_params);
    out["name"] = o.name;
    nlohmann::json notes = nlohmann::json::array();
    notes.push_back("Generated by crawl6-design from " + o.template_name + " with " + s.source +
                    "; edit the bounds and rerun rather than editing this file. Geometry, standing pose and base CoM are the "
                    "optimiser's; masses, capsules, limits and channels are the template's.");
    for (const auto& n : tmpl.value("notes", nlohmann::json::array())) notes.push_back(n);
    out["notes"] = notes;
    const std::string text = out.dump(1) + "\n";
    crawl6::gait::parse_robot_description(text, o.out_json);  // must load like any description
    std::ofstream f(o.out_json);
    f << text;
    if (!f) throw std::runtime_error(o.out_json + ": cannot write");
  }
  if (!o.report.empty()) write_report(o.report, s, o, extract_params(tmpl), r);
  return r;
}

}  // namespace crawl6::tools::design
