// Combined-workspace evaluation of one candidate geometry, split over ranks (see evaluate.h).
#include "tools/design/evaluate.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/config_eval.h"
#include "gait/search/config_table.h"
#include "gait/search/grid.h"
#include "gait/search/path_eval.h"
#include "gait/search/sample_eval.h"
#include "gait/search/stance_solver.h"
#include "gait/statics.h"

namespace crawl6::tools::design {
namespace {

namespace g = crawl6::gait;
namespace gs = crawl6::gait::search;
constexpr double kPi = 3.14159265358979323846;
constexpr int kSingularitySamples = 64;  // feasible grid configurations checked for Type-1/Type-2

// Layout of the small results every rank adds into (owners write, others leave zero).
constexpr int kPerSequence = 5;  // margin, has, mx, my, feasible count
constexpr int kSpinBase = kSequenceCount * kPerSequence;
constexpr int kSingBase = kSpinBase + 4;
constexpr int kSmallCount = kSingBase + 2;

Metrics rejected(int status, const std::string& why, int n) {
  Metrics m;
  m.status = status;
  m.problem = why;
  m.n = n;
  m.objective = objective_value(m, Weights{}, SpinSettings{});  // the penalty does not depend on the weights
  return m;
}

}  // namespace

Metrics evaluate_description(const nlohmann::json& dj, const Settings& s, int n, const Collective& c, int threads) {
  // Every rank runs the same checks on the same bytes, so all take the same branch before any
  // collective call.
  g::RobotDescription d;
  try {
    d = g::parse_robot_description(dj.dump(1), "candidate");
  } catch (const std::exception& e) {
    return rejected(1, e.what(), n);
  }
  std::unique_ptr<g::Kinematics> kin;
  try {
    kin = std::make_unique<g::Kinematics>(d);
  } catch (const std::exception& e) {
    return rejected(1, std::string("standing pose: ") + e.what(), n);
  }
  Metrics m;
  m.n = n;
  g::MotorAngles q_stand;
  for (int i = 0; i < g::kServoCount; ++i) q_stand[i] = d.standing_pose_rad[i];
  const g::SingularityReport home_sing = kin->singularities(q_stand, kin->home_fk());
  m.type1_standing = home_sing.type1_condition;
  m.type2_standing = home_sing.type2_condition_max;
  if (!(m.type1_standing <= s.checks.max_type1_condition) || !(m.type2_standing <= s.checks.max_type2_condition)) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "standing pose near-singular: Type-1 condition %.4g (max %.4g), Type-2 %.4g (max %.4g)",
                  m.type1_standing, s.checks.max_type1_condition, m.type2_standing, s.checks.max_type2_condition);
    Metrics r = rejected(2, buf, n);
    r.type1_standing = m.type1_standing;
    r.type2_standing = m.type2_standing;
    return r;
  }

  const g::ClearanceReport cl = g::self_clearance(d, kin->home().legs);
  if (!cl.ok) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "standing pose self-clearance %.4f m < %.4f m (legs %d/%d)", cl.min_clearance_m,
                  d.min_clearance_m, cl.leg_a + 1, cl.leg_b + 1);
    return rejected(2, buf, n);
  }

  // Configuration evaluation: chunk k by rank k % size; the records of the others stay zero and
  // the bitwise or over ranks assembles the table (exact: chunks do not overlap).
  gs::GridParams gp;
  gp.n = n;
  const gs::GridDefinition grid = gs::make_grid(d, gp);
  gs::ConfigTable t = gs::make_table(gs::TableIdentity{d.content_hash, grid});
  for (size_t k = 0; k < t.chunks.size(); ++k) t.chunk_done[k] = static_cast<int>(k % c.size) == c.rank ? 0 : 1;
  gs::EvalOptions eo;
  eo.threads = threads;
  gs::evaluate_configs(&t, gs::stance_solver_factory(*kin), eo);
  if (c.or_bytes) c.or_bytes(t.records.data(), t.records.size() * sizeof(gs::ConfigRecord));
  std::fill(t.chunk_done.begin(), t.chunk_done.end(), 1);
  m.grid_configs = t.records.size();
  for (const gs::ConfigRecord& r : t.records) m.feasible_configs += r.has(gs::kFeasible);
  m.step_spacing_m = grid.spacing_m;

  double small[kSmallCount] = {};
  // Sample evaluation: sequence i by rank i % size.
  const auto& seqs = gs::all_gait_sequences();
  for (int i = 0; i < kSequenceCount; ++i) {
    if (i % c.size != c.rank) continue;
    gs::SampleOptions so;
    so.gaits = {seqs[i]};
    so.threads = threads;
    const gs::SampleResult res = gs::evaluate_samples(t, so);
    double* out = small + kPerSequence * i;
    for (const gs::SampleCell& cell : res.cells) {
      if (cell.feasible == 0 || (cell.step.mx == 0 && cell.step.my == 0)) continue;  // standing still is no gait
      out[4] += static_cast<double>(cell.feasible);
      if (out[1] == 0.0 || cell.best_margin_m > out[0]) {
        out[0] = cell.best_margin_m;
        out[1] = 1.0;
        out[2] = cell.step.mx;
        out[3] = cell.step.my;
      }
    }
  }
  // Spins: anticlockwise by rank 6 % size, clockwise by rank 7 % size; thesis lift-off criterion
  // with the whole path feasible, refined off the grid from the grid centre.
  if (s.spin.starts > 0) {
    for (int dir = 0; dir < 2; ++dir) {
      if ((kSequenceCount + dir) % c.size != c.rank) continue;
      gs::GridCoords centre;
      centre.fill(n / 2);
      gs::SpinRefineOptions ro;
      ro.objective = gs::SpinObjective::liftoff;
      ro.starts = s.spin.starts;
      ro.samples_per_part = s.spin.samples_per_part;
      gs::PathOptions po;
      po.samples_per_part = s.spin.samples_per_part;
      const double beta = (dir == 0 ? 1.0 : -1.0) * s.spin.beta_deg * kPi / 180.0;
      const gs::SpinRefinement r = gs::refine_spin(*kin, grid.feet_xy_m(centre), gs::parse_gait(dir == 0 ? "1234" : "1432"),
                                                   beta, ro, po, threads);
      small[kSpinBase + 2 * dir] = r.found ? 1.0 : 0.0;
      small[kSpinBase + 2 * dir + 1] = r.found ? r.best.transition_margin_m : 0.0;
    }
  }
  // Singularity distance over the feasible set: an evenly strided sample of feasible configurations.
  if (8 % c.size == c.rank && m.feasible_configs > 0) {
    const uint64_t stride = std::max<uint64_t>(1, m.feasible_configs / kSingularitySamples);
    std::vector<double> t1;
    double t2 = 0.0;
    uint64_t seen = 0;
    for (const gs::ConfigRecord& r : t.records) {
      if (!r.has(gs::kFeasible)) continue;
      if (seen++ % stride != 0) continue;
      g::MotorAngles q;
      for (int i = 0; i < g::kServoCount; ++i) q[i] = r.motor_rad[i];
      const g::FkResult fk = kin->forward(q);
      if (!fk.report.converged || !fk.assembly_ok) continue;
      const g::SingularityReport sr = kin->singularities(q, fk);
      t1.push_back(sr.type1_condition);
      t2 = std::max(t2, sr.type2_condition_max);
    }
    if (!t1.empty()) {
      std::sort(t1.begin(), t1.end());
      small[kSingBase] = t1[static_cast<size_t>(0.9 * static_cast<double>(t1.size() - 1))];
      small[kSingBase + 1] = t2;
    }
  }
  if (c.sum) c.sum(small, kSmallCount);

  for (int i = 0; i < kSequenceCount; ++i) {
    const double* in = small + kPerSequence * i;
    m.sequence_feasible[i] = static_cast<uint64_t>(in[4]);
    m.feasible_samples += m.sequence_feasible[i];
    m.sequence_margin_m[i] = in[1] != 0.0 ? in[0] : 0.0;
    if (in[1] != 0.0 && (m.best_sequence < 0 || in[0] > m.transition_margin_m)) {
      m.best_sequence = i;
      m.transition_margin_m = in[0];
      m.best_mx = static_cast<int>(in[2]);
      m.best_my = static_cast<int>(in[3]);
    }
  }
  for (int dir = 0; dir < 2; ++dir) {
    m.spin_found[dir] = small[kSpinBase + 2 * dir] != 0.0;
    m.spin_margin_m[dir] = small[kSpinBase + 2 * dir + 1];
  }
  m.type1_p90_feasible = small[kSingBase];
  m.type2_max_feasible = small[kSingBase + 1];
  m.objective = objective_value(m, s.weights, s.spin);
  return m;
}

double objective_value(const Metrics& m, const Weights& w, const SpinSettings& spin) {
  if (m.status != 0) return -1000.0;
  const double missing = spin.missing_margin_mm;
  const double tp_mm = m.best_sequence >= 0 ? 1000.0 * m.transition_margin_m : missing;
  const double feas_pct = m.grid_configs ? 100.0 * static_cast<double>(m.feasible_configs) / static_cast<double>(m.grid_configs) : 0.0;
  double spin_mm = 0.0;
  if (spin.starts > 0) {
    spin_mm = std::numeric_limits<double>::infinity();
    for (int dir = 0; dir < 2; ++dir) spin_mm = std::min(spin_mm, m.spin_found[dir] ? 1000.0 * m.spin_margin_m[dir] : missing);
  }
  const double t1 = std::max({1.0, m.type1_standing, m.type1_p90_feasible});
  const double t2 = std::max({1.0, m.type2_standing, m.type2_max_feasible});
  return w.transition_margin_per_mm * tp_mm + w.feasible_per_percent * feas_pct + w.spin_margin_per_mm * spin_mm -
         w.type1_per_decade * std::log10(t1) - w.type2_per_decade * std::log10(t2);
}

std::string metrics_to_text(const Metrics& m) {
  std::ostringstream os;
  char b[64];
  auto d = [&](double v) {
    std::snprintf(b, sizeof b, "%a ", v);
    os << b;
  };
  os << m.status << ' ' << m.n << ' ' << m.feasible_configs << ' ' << m.grid_configs << ' ' << m.feasible_samples << ' '
     << m.best_sequence << ' ' << m.best_mx << ' ' << m.best_my << ' ' << m.spin_found[0] << ' ' << m.spin_found[1] << ' ';
  d(m.objective);
  d(m.transition_margin_m);
  d(m.step_spacing_m);
  for (double v : m.sequence_margin_m) d(v);
  for (uint64_t v : m.sequence_feasible) os << v << ' ';
  d(m.spin_margin_m[0]);
  d(m.spin_margin_m[1]);
  d(m.type1_standing);
  d(m.type2_standing);
  d(m.type1_p90_feasible);
  d(m.type2_max_feasible);
  std::string why = m.problem;
  std::replace(why.begin(), why.end(), '\n', ' ');
  os << '|' << why;
  return os.str();
}

bool metrics_from_text(const std::string& text, Metrics* out) {
  const size_t bar = text.find('|');
  if (bar == std::string::npos) return false;
  std::istringstream in(text.substr(0, bar));
  Metrics m;
  auto d = [&](double* v) {
    std::string w;
    if (!(in >> w)) return false;
    char* end = nullptr;
    *v = std::strtod(w.c_str(), &end);
    return end && *end == 0;
  };
  if (!(in >> m.status >> m.n >> m.feasible_configs >> m.grid_configs >> m.feasible_samples >> m.best_sequence >> m.best_mx >>
        m.best_my >> m.spin_found[0] >> m.spin_found[1]))
    return false;
  bool ok = d(&m.objective) && d(&m.transition_margin_m) && d(&m.step_spacing_m);
  for (double& v : m.sequence_margin_m) ok = ok && d(&v);
  for (uint64_t& v : m.sequence_feasible) ok = ok && static_cast<bool>(in >> v);
  ok = ok && d(&m.spin_margin_m[0]) && d(&m.spin_margin_m[1]) && d(&m.type1_standing) && d(&m.type2_standing) &&
       d(&m.type1_p90_feasible) && d(&m.type2_max_feasible);
  if (!ok) return false;
  m.problem = text.substr(bar + 1);
  *out = m;
  return true;
}

}  // namespace crawl6::tools::design
