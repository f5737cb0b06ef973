// Stability margin under servo-angle errors: sensitivities, linearised worst case, cycle summary and
// the candidate ranking built on them.
#include "gait/search/robustness.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <Eigen/Geometry>

#include "gait/search/path_eval.h"
#include "gait/statics.h"

namespace crawl6::gait::search {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double cross2(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// The plane of the stance feet, normal toward +z of B, with an in-plane basis.
struct Plane {
  Vector3d origin, e1, e2, n;
  Vector2d project(const Vector3d& p) const { return {(p - origin).dot(e1), (p - origin).dot(e2)}; }
};

Plane plane_of(const std::array<Vector3d, 3>& f) {
  Plane pl;
  pl.origin = f[0];
  pl.n = (f[1] - f[0]).cross(f[2] - f[0]);
  const double len = pl.n.norm();
  pl.n = len > 0 ? Vector3d(pl.n / len) : Vector3d::UnitZ();
  if (pl.n.z() < 0) pl.n = -pl.n;
  const Vector3d a = f[1] - f[0];
  pl.e1 = (a - a.dot(pl.n) * pl.n).normalized();
  pl.e2 = pl.n.cross(pl.e1);
  return pl;
}

std::array<int, 3> stance_legs(int swing_leg) {
  return {(swing_leg + 1) % kLegCount, (swing_leg + 2) % kLegCount, (swing_leg + 3) % kLegCount};
}

// The 12 geometric inputs of placed_margin: three stance feet, then the CoM (B).
using Geometry = Eigen::Matrix<double, 12, 1>;

PlacedMargin placed_from(const Geometry& x) {
  return placed_margin({x.segment<3>(0), x.segment<3>(3), x.segment<3>(6)}, x.segment<3>(9));
}

}  // namespace

PlacedMargin placed_margin(const std::array<Vector3d, 3>& feet, const Vector3d& com) {
  const Plane pl = plane_of(feet);
  const std::array<Vector2d, 3> t{pl.project(feet[0]), pl.project(feet[1]), pl.project(feet[2])};
  const Vector2d c = pl.project(com);
  PlacedMargin out;
  out.margin_m = closest_edge_margin_m(c, t);
  const double orient = cross2(t[1] - t[0], t[2] - t[0]) >= 0 ? 1.0 : -1.0;
  for (int e = 0; e < 3; ++e) {
    const Vector2d& a = t[e];
    const Vector2d& b = t[(e + 1) % 3];
    const double len = (b - a).norm();
    out.edge_m[e] = len > 0 ? orient * cross2(b - a, c - a) / len : 0.0;
  }
  return out;
}

PlacedMargin margin_at(const Kinematics& kin, const MotorAngles& q, int swing_leg, const FkResult* warm) {
  const FkResult fk = kin.forward(q, warm);
  if (!fk.report.converged) return {kNaN, {kNaN, kNaN, kNaN}};
  const Vector3d com = centre_of_mass_base_m(kin.description(), q, fk.legs);
  const std::array<int, 3> legs = stance_legs(swing_leg);
  return placed_margin({fk.legs[legs[0]].foot_centre_m, fk.legs[legs[1]].foot_centre_m, fk.legs[legs[2]].foot_centre_m},
                       com);
}

SampleRobustness sample_robustness(const Kinematics& kin, const MotorAngles& q, int swing_leg, bool four_down,
                                   const RobustnessOptions& opt) {
  const RobotDescription& d = kin.description();
  SampleRobustness out;
  out.four_down = four_down;
  const FkResult fk = kin.forward(q);
  if (!fk.report.converged) {
    out.margin_m = out.worst_margin_m = out.support_margin_m = kNaN;
    return out;
  }
  const std::array<int, 3> legs = stance_legs(swing_leg);
  Geometry x;
  for (int i = 0; i < 3; ++i) x.segment<3>(3 * i) = fk.legs[legs[i]].foot_centre_m;
  x.segment<3>(9) = centre_of_mass_base_m(d, q, fk.legs);
  const PlacedMargin m0 = placed_from(x);
  out.margin_m = m0.margin_m;

  // d(inputs)/dq: the feet from the analytic foot Jacobian; the CoM (which also moves with the rod
  // directions and the passive links) by central differences of forward kinematics.
  Eigen::Matrix<double, 12, kServoCount> dx_dq;
  const Matrix12x6 jf = kin.foot_jacobian(q, fk);
  for (int i = 0; i < 3; ++i) dx_dq.block<3, kServoCount>(3 * i, 0) = jf.block<3, kServoCount>(3 * legs[i], 0);
  for (int k = 0; k < kServoCount; ++k) {
    MotorAngles qp = q, qm = q;
    qp[k] += opt.com_step_rad;
    qm[k] -= opt.com_step_rad;
    const FkResult fp = kin.forward(qp, &fk), fm = kin.forward(qm, &fk);
    dx_dq.block<3, 1>(9, k) = (centre_of_mass_base_m(d, qp, fp.legs) - centre_of_mass_base_m(d, qm, fm.legs)) /
                              (2 * opt.com_step_rad);
  }
  // d(margin, edge distances)/d(inputs) by central differences of the (cheap) placement.
  Eigen::Matrix<double, 4, 12> dg_dx;
  for (int j = 0; j < 12; ++j) {
    Geometry xp = x, xm = x;
    xp[j] += opt.geometry_step_m;
    xm[j] -= opt.geometry_step_m;
    const PlacedMargin p = placed_from(xp), m = placed_from(xm);
    dg_dx(0, j) = (p.margin_m - m.margin_m) / (2 * opt.geometry_step_m);
    for (int e = 0; e < 3; ++e) dg_dx(1 + e, j) = (p.edge_m[e] - m.edge_m[e]) / (2 * opt.geometry_step_m);
  }
  const Eigen::Matrix<double, 4, kServoCount> dg_dq = dg_dx * dx_dq;
  for (int k = 0; k < kServoCount; ++k) out.dmargin_dq_m_per_rad[k] = dg_dq(0, k);
  const Eigen::Vector4d spread = dg_dq.cwiseAbs().rowwise().sum() * opt.servo_error_rad;
  out.worst_margin_m = m0.margin_m - spread[0];
  for (int e = 0; e < 3; ++e) out.worst_margin_m = std::min(out.worst_margin_m, m0.edge_m[e] - spread[1 + e]);

  if (!four_down) {
    out.support_margin_m = m0.margin_m;
  } else {
    // Four feet down: the loaded support is their hull (in the stance feet's plane).
    const Plane pl = plane_of({x.segment<3>(0), x.segment<3>(3), x.segment<3>(6)});
    const Vector2d pts[4] = {pl.project(x.segment<3>(0)), pl.project(x.segment<3>(3)), pl.project(x.segment<3>(6)),
                             pl.project(fk.legs[swing_leg].foot_centre_m)};
    out.support_margin_m = support_margin_m(pl.project(x.segment<3>(9)), pts, 4);
  }
  return out;
}

CycleRobustness evaluate_robustness(const Kinematics& kin, const PathResult& path, const RobustnessOptions& opt,
                                    std::vector<SampleRobustness>* per_sample) {
  CycleRobustness out;
  if (per_sample) per_sample->clear();
  if (path.samples.empty()) return out;
  const double inf = std::numeric_limits<double>::infinity();
  out.nominal_worst_margin_m = out.robust_worst_margin_m = inf;
  out.min_liftoff_margin_m = out.robust_min_liftoff_margin_m = inf;
  int tipping = 0, swing = 0, robust_tipping = 0;
  double worst_spread = -1.0;
  std::array<int, kFeet> liftoff_sample{};
  liftoff_sample.fill(-1);
  for (size_t i = 0; i < path.samples.size(); ++i) {
    const PathSample& s = path.samples[i];
    const bool down = s.swing_foot_m.z <= 1e-12;
    const SampleRobustness r = sample_robustness(kin, s.q_rad, s.swing_foot - 1, down, opt);
    if (per_sample) per_sample->push_back(r);
    if (!std::isfinite(r.margin_m)) {
      out.robust_worst_margin_m = out.nominal_worst_margin_m = -inf;
      continue;
    }
    out.nominal_worst_margin_m = std::min(out.nominal_worst_margin_m, r.margin_m);
    tipping += r.support_margin_m < 0;
    if (!down) {
      ++swing;
      robust_tipping += r.worst_margin_m < 0;
    }
    if (r.worst_margin_m < out.robust_worst_margin_m) {
      out.robust_worst_margin_m = r.worst_margin_m;
      out.worst_phase = s.cycle_phase;
      worst_spread = -1.0;
      for (int k = 0; k < kServoCount; ++k) {
        const double a = std::fabs(r.dmargin_dq_m_per_rad[k]);
        if (a > worst_spread) {
          worst_spread = a;
          out.worst_servo = k + 1;
        }
      }
    }
    // Lift-off of step k: the sample before its first one in the air (s = 0 of the cycle, the
    // previous step's touch-down = this transition, or the end of a lift-off slide).
    if (!down && liftoff_sample[s.step] < 0) liftoff_sample[s.step] = static_cast<int>(i) - 1;
  }
  for (int k = 0; k < kFeet; ++k) {
    const int at = std::max(0, liftoff_sample[k]);
    const SampleRobustness r = sample_robustness(kin, path.samples[at].q_rad, path.gait[k] - 1, true, opt);
    out.liftoff_margin_m[k] = std::isfinite(r.margin_m) ? r.margin_m : -inf;
    out.robust_liftoff_margin_m[k] = std::isfinite(r.worst_margin_m) ? r.worst_margin_m : -inf;
    out.min_liftoff_margin_m = std::min(out.min_liftoff_margin_m, out.liftoff_margin_m[k]);
    out.robust_min_liftoff_margin_m = std::min(out.robust_min_liftoff_margin_m, out.robust_liftoff_margin_m[k]);
    out.edge_lifts += out.robust_liftoff_margin_m[k] < opt.edge_lift_threshold_m;
  }
  out.edge_lift_threshold_m = opt.edge_lift_threshold_m;
  out.tipping_fraction = static_cast<double>(tipping) / path.samples.size();
  out.robust_tipping_fraction = swing > 0 ? static_cast<double>(robust_tipping) / swing : 0.0;
  out.evaluated = true;
  return out;
}

const char* ranking_name(PathRanking r) { return r == PathRanking::robust ? "robust" : "nominal"; }

bool parse_ranking(const char* text, PathRanking* out) {
  if (std::strcmp(text, "nominal") == 0) {
    *out = PathRanking::nominal;
    return true;
  }
  if (std::strcmp(text, "robust") == 0) {
    *out = PathRanking::robust;
    return true;
  }
  return false;
}

bool ranks_before(const PathResult& x, const PathResult& y, PathRanking ranking) {
  if (x.feasible != y.feasible) return x.feasible;
  if (ranking == PathRanking::robust && x.robustness.evaluated && y.robustness.evaluated) {
    const CycleRobustness& a = x.robustness;
    const CycleRobustness& b = y.robustness;
    // Edge lifts, graded: the worst lift-off margin under the box, capped at the threshold (every
    // candidate that lifts all feet clear of it ties here).
    const double la = std::min(a.robust_min_liftoff_margin_m, a.edge_lift_threshold_m);
    const double lb = std::min(b.robust_min_liftoff_margin_m, b.edge_lift_threshold_m);
    if (la != lb) return la > lb;
    if (a.robust_worst_margin_m != b.robust_worst_margin_m) return a.robust_worst_margin_m > b.robust_worst_margin_m;
    if (x.min_margin_m != y.min_margin_m) return x.min_margin_m > y.min_margin_m;
  }
  if (x.avg_margin_m != y.avg_margin_m) return x.avg_margin_m > y.avg_margin_m;
  return x.initial < y.initial;
}

}  // namespace crawl6::gait::search
