// Closed-chain FK and whole-robot IK by damped Newton on the link-length equations.
#include "gait/kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace crawl6::gait {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr int kLegEquations = kLinksPerLeg + 1;  // five links + |u| = 1
constexpr int kIkUnknowns = kServoCount + 6 + 3 * kLegCount;
constexpr int kIkEquations = kLegEquations * kLegCount;
static_assert(kIkUnknowns == kIkEquations, "whole-robot IK must be square");
using IkMatrix = Eigen::Matrix<double, kIkEquations, kIkUnknowns>;
using IkVector = Eigen::Matrix<double, kIkEquations, 1>;
// Backtracking halvings before a Newton step is taken anyway (it only matters far from a solution).
constexpr int kMaxHalvings = 12;

Matrix3d skew(const Vector3d& v) {
  Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

int sign_of(double v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); }

// Equations of one leg at rod pose (f, u) in B with the servo-side link ends P:
// g_k = (|d_k|^2 - L_k^2) / 2 with d_k = f + s_k u - P_k, g_5 = (u.u - 1) / 2.
template <typename Pin>
double leg_equations(const std::array<Pin, kLinksPerLeg>& pins, const Vector3d* p,
                     const Vector3d& f, const Vector3d& u, Vector3d* d, double* g) {
  double residual_m = 0.0;
  for (int k = 0; k < kLinksPerLeg; ++k) {
    d[k] = f + pins[k].rod_s_m * u - p[k];
    double n2 = d[k].squaredNorm();
    g[k] = 0.5 * (n2 - pins[k].length_m * pins[k].length_m);
    residual_m = std::max(residual_m, std::fabs(std::sqrt(n2) - pins[k].length_m));
  }
  g[kLinksPerLeg] = 0.5 * (u.squaredNorm() - 1.0);
  return residual_m;
}

// dg/d(f, u) of one leg (rows as in leg_equations).
template <typename Pin>
Matrix6d leg_closure_jacobian(const std::array<Pin, kLinksPerLeg>& pins, const Vector3d* d,
                              const Vector3d& u) {
  Matrix6d j;
  for (int k = 0; k < kLinksPerLeg; ++k) {
    j.block<1, 3>(k, 0) = d[k].transpose();
    j.block<1, 3>(k, 3) = pins[k].rod_s_m * d[k].transpose();
  }
  j.block<1, 3>(kLinksPerLeg, 0).setZero();
  j.block<1, 3>(kLinksPerLeg, 3) = u.transpose();
  return j;
}

void trig(const MotorAngles& q, double* c, double* s) {
  for (int i = 0; i < kServoCount; ++i) {
    c[i] = std::cos(q[i]);
    s[i] = std::sin(q[i]);
  }
}

Matrix3d exp_so3(const Vector3d& w) {
  double a = w.norm();
  if (a < 1e-300) return Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

}  // namespace

std::array<Vector3d, kLegCount> feet_on_floor(const std::array<Eigen::Vector2d, kLegCount>& xy,
                                              double foot_radius_m) {
  std::array<Vector3d, kLegCount> out;
  for (int i = 0; i < kLegCount; ++i) out[i] = Vector3d(xy[i].x(), xy[i].y(), foot_radius_m);
  return out;
}

std::string IkResult::problem() const {
  std::ostringstream os;
  if (!report.converged)
    os << "no solution: link residual " << report.residual_m << " m after " << report.iterations
       << " iterations (stance outside the mechanism's reach or too far from the start)";
  if (report.converged && !assembly_ok) {
    os << "solution on a wrong assembly mode (legs";
    for (int i = 0; i < kLegCount; ++i)
      if (!assembly[i].ok) os << " " << i + 1;
    os << ")";
  }
  if (!report.converged) return os.str();  // angles of a failed solve mean nothing
  for (const auto& v : limit_violations) {
    if (os.tellp() > 0) os << "; ";
    os << "servo " << v.servo_number << (v.angle_rad < v.limit_rad ? " below" : " above")
       << " its limit " << v.limit_rad << " by " << v.excess_rad << " rad";
  }
  return os.str();
}

Kinematics::Kinematics(const RobotDescription& description) : d_(description) {
  for (int leg = 0; leg < kLegCount; ++leg) {
    for (int k = 0; k < kLinksPerLeg; ++k) {
      const LinkDescription& l = d_.legs[leg].links[k];
      const ServoDescription& s = d_.servos[l.servo_idx];
      Pin& p = pins_[leg][k];
      p.servo_idx = l.servo_idx;
      p.axis = s.axis;
      // Rodrigues split so P(q) = c + v cos q + w sin q + h (1 - cos q), with c on the axis.
      Vector3d r = l.servo_point_at_q0_m - s.axis_point_m;
      p.c = s.axis_point_m;
      p.v = r;
      p.w = s.axis.cross(r);
      p.h = s.axis * s.axis.dot(r);
      p.rod_s_m = l.rod_s_m;
      p.length_m = l.length_m;
    }
  }
  // Solve the standing pose from the file's design guess; its signs define the reference assembly
  // mode (thesis 3.4.2, mode (a)). Reference signs of 0 accept any sign while finding it.
  MotorAngles q_d = d_.standing_pose_rad;
  double c[kServoCount], sn[kServoCount];
  trig(q_d, c, sn);
  home_fk_.report.converged = true;
  for (int leg = 0; leg < kLegCount; ++leg) {
    Vector3d p[kLinksPerLeg];
    pins_at(leg, c, sn, p, nullptr);
    Vector3d f = d_.legs[leg].foot_centre_at_standing_pose_m;
    Vector3d u = d_.legs[leg].rod_direction_at_standing_pose;
    SolveReport rep = solve_leg(leg, p, SolveOptions{}, &f, &u);
    const std::string where = d_.source + ": legs[" + std::to_string(leg) + "]: ";
    if (!rep.converged)
      throw std::runtime_error(where + "does not assemble at standing_pose_rad (link residual " +
                               std::to_string(rep.residual_m) + " m)");
    fill_leg_pose(leg, c, sn, f, u, &home_fk_.legs[leg]);
    AssemblyCheck a = check_assembly(leg, home_fk_.legs[leg]);
    if (!a.rod_up) throw std::runtime_error(where + "rod points down at the standing pose");
    if (a.closure_det_sign == 0 || a.triple_sign == 0)
      throw std::runtime_error(where + "singular at the standing pose");
    reference_det_sign_[leg] = a.closure_det_sign;
    reference_triple_sign_[leg] = a.triple_sign;
    home_fk_.assembly[leg] = check_assembly(leg, home_fk_.legs[leg]);
    home_fk_.leg_reports[leg] = rep;
    home_fk_.report.iterations = std::max(home_fk_.report.iterations, rep.iterations);
    home_fk_.report.residual_m = std::max(home_fk_.report.residual_m, rep.residual_m);
  }
  home_fk_.assembly_ok = true;
  home_.q_rad = q_d;
  home_.base.position_m = Vector3d(0, 0, d_.standing_base_height_m);
  home_.legs = home_fk_.legs;
  home_.report = home_fk_.report;
  home_.assembly = home_fk_.assembly;
  home_.assembly_ok = true;
  home_.limit_violations = limit_violations(q_d);
}

void Kinematics::pins_at(int leg, const double* cq, const double* sq, Vector3d* p,
                         Vector3d* dp_dq) const {
  for (int k = 0; k < kLinksPerLeg; ++k) {
    const Pin& pin = pins_[leg][k];
    double c = cq[pin.servo_idx], s = sq[pin.servo_idx];
    p[k] = pin.c + pin.v * c + pin.w * s + pin.h * (1.0 - c);
    if (dp_dq) dp_dq[k] = -pin.v * s + pin.w * c + pin.h * s;  // = axis x (P - c)
  }
}

Vector3d Kinematics::servo_point_m(int leg, int link, const MotorAngles& q) const {
  double c[kServoCount], s[kServoCount];
  trig(q, c, s);
  Vector3d p[kLinksPerLeg];
  pins_at(leg, c, s, p, nullptr);
  return p[link];
}

std::vector<LimitViolation> Kinematics::limit_violations(const MotorAngles& q) const {
  std::vector<LimitViolation> out;
  for (int i = 0; i < kServoCount; ++i) {
    const ServoDescription& s = d_.servos[i];
    if (q[i] < s.min_angle_rad)
      out.push_back({s.number, q[i], s.min_angle_rad, s.min_angle_rad - q[i]});
    else if (q[i] > s.max_angle_rad)
      out.push_back({s.number, q[i], s.max_angle_rad, q[i] - s.max_angle_rad});
  }
  return out;
}

AssemblyCheck Kinematics::check_assembly(int leg, const LegPose& pose) const {
  Vector3d d[kLinksPerLeg];
  for (int k = 0; k < kLinksPerLeg; ++k) d[k] = pose.rod_point_m[k] - pose.servo_point_m[k];
  Matrix6d j = leg_closure_jacobian(pins_[leg], d, pose.rod_direction);
  AssemblyCheck a;
  a.rod_up = pose.rod_direction.z() > 0;
  a.closure_det_sign = sign_of(j.partialPivLu().determinant());
  a.triple_sign = sign_of(d[kAUpper].cross(d[kBUpper]).dot(d[kTop]));
  auto matches = [](int sign, int ref) { return sign != 0 && (ref == 0 || sign == ref); };
  a.ok = a.rod_up && matches(a.closure_det_sign, reference_det_sign_[leg]) &&
         matches(a.triple_sign, reference_triple_sign_[leg]);
  return a;
}

// Damped Newton for one leg's rod pose (f, u) in B, given the servo-side link ends p.
SolveReport Kinematics::solve_leg(int leg, const Vector3d* p, const SolveOptions& opt, Vector3d* f_io,
                                  Vector3d* u_io) const {
  Vector3d f = *f_io, u = u_io->normalized();
  Vector3d d[kLinksPerLeg];
  Vector6d g;
  SolveReport rep;
  double res = leg_equations(pins_[leg], p, f, u, d, g.data());
  while (res >= opt.tolerance_m && rep.iterations < opt.max_iterations) {
    Vector6d dx = leg_closure_jacobian(pins_[leg], d, u).partialPivLu().solve(-g);
    double gn = g.norm(), t = 1.0;
    for (int h = 0;; ++h, t *= 0.5) {
      Vector3d f1 = f + t * dx.head<3>();
      Vector3d u1 = (u + t * dx.tail<3>()).normalized();
      Vector3d d1[kLinksPerLeg];
      Vector6d g1;
      double res1 = leg_equations(pins_[leg], p, f1, u1, d1, g1.data());
      if (g1.norm() < gn || h == kMaxHalvings) {
        f = f1;
        u = u1;
        g = g1;
        res = res1;
        for (int k = 0; k < kLinksPerLeg; ++k) d[k] = d1[k];
        break;
      }
    }
    ++rep.iterations;
  }
  rep.residual_m = res;
  rep.converged = res < opt.tolerance_m;
  *f_io = f;
  *u_io = u;
  return rep;
}

void Kinematics::fill_leg_pose(int leg, const double* c, const double* s, const Vector3d& f,
                               const Vector3d& u, LegPose* pose) const {
  pose->foot_centre_m = f;
  pose->rod_direction = u;
  pins_at(leg, c, s, pose->servo_point_m.data(), nullptr);
  for (int k = 0; k < kLinksPerLeg; ++k) pose->rod_point_m[k] = f + pins_[leg][k].rod_s_m * u;
}

FkResult Kinematics::forward(const MotorAngles& q, const FkResult* warm,
                             const SolveOptions& opt) const {
  const FkResult& start = warm ? *warm : home_fk_;
  double c[kServoCount], s[kServoCount];
  trig(q, c, s);
  FkResult out;
  out.report.converged = true;
  out.assembly_ok = true;
  for (int leg = 0; leg < kLegCount; ++leg) {
    Vector3d p[kLinksPerLeg];
    pins_at(leg, c, s, p, nullptr);
    Vector3d f = start.legs[leg].foot_centre_m, u = start.legs[leg].rod_direction;
    SolveReport rep = solve_leg(leg, p, opt, &f, &u);
    fill_leg_pose(leg, c, s, f, u, &out.legs[leg]);
    out.assembly[leg] = check_assembly(leg, out.legs[leg]);
    if (warm && opt.retry_cold_on_wrong_branch && (!rep.converged || !out.assembly[leg].ok)) {
      // A far warm start can jump to another branch; the standing pose is on the reference one.
      int spent = rep.iterations;
      f = home_fk_.legs[leg].foot_centre_m;
      u = home_fk_.legs[leg].rod_direction;
      rep = solve_leg(leg, p, opt, &f, &u);
      rep.iterations += spent;
      fill_leg_pose(leg, c, s, f, u, &out.legs[leg]);
      out.assembly[leg] = check_assembly(leg, out.legs[leg]);
    }
    out.leg_reports[leg] = rep;
    out.report.iterations = std::max(out.report.iterations, rep.iterations);
    out.report.residual_m = std::max(out.report.residual_m, rep.residual_m);
    out.report.converged = out.report.converged && rep.converged;
    out.assembly_ok = out.assembly_ok && out.assembly[leg].ok;
  }
  return out;
}

Matrix12x6 Kinematics::foot_jacobian(const MotorAngles& q, const FkResult& fk) const {
  double c[kServoCount], s[kServoCount];
  trig(q, c, s);
  Matrix12x6 jf = Matrix12x6::Zero();
  for (int leg = 0; leg < kLegCount; ++leg) {
    Vector3d p[kLinksPerLeg], dp[kLinksPerLeg], d[kLinksPerLeg];
    pins_at(leg, c, s, p, dp);
    const LegPose& pose = fk.legs[leg];
    Eigen::Matrix<double, kLegEquations, kServoCount> jq =
        Eigen::Matrix<double, kLegEquations, kServoCount>::Zero();
    for (int k = 0; k < kLinksPerLeg; ++k) {
      d[k] = pose.foot_centre_m + pins_[leg][k].rod_s_m * pose.rod_direction - p[k];
      jq(k, pins_[leg][k].servo_idx) += -d[k].dot(dp[k]);
    }
    // Implicit function theorem: J_x dx + J_q dq = 0.
    Eigen::Matrix<double, kLegEquations, kServoCount> dx =
        leg_closure_jacobian(pins_[leg], d, pose.rod_direction).partialPivLu().solve(-jq);
    jf.block<3, kServoCount>(3 * leg, 0) = dx.topRows<3>();
  }
  return jf;
}

SingularityReport Kinematics::singularities(const MotorAngles& q, const FkResult& fk) const {
  SingularityReport r;
  const double rod_m = d_.rod.length_m;
  for (int leg = 0; leg < kLegCount; ++leg) {
    const LegPose& pose = fk.legs[leg];
    // Dimensionless closure Jacobian: rows per unit link length, rod direction scaled by rod length.
    Matrix6d j;
    for (int k = 0; k < kLinksPerLeg; ++k) {
      Vector3d dhat = (pose.rod_point_m[k] - pose.servo_point_m[k]).normalized();
      j.block<1, 3>(k, 0) = dhat.transpose();
      j.block<1, 3>(k, 3) = (pins_[leg][k].rod_s_m / rod_m) * dhat.transpose();
    }
    j.block<1, 3>(kLinksPerLeg, 0).setZero();
    j.block<1, 3>(kLinksPerLeg, 3) = pose.rod_direction.transpose();
    Vector6d sv = Eigen::JacobiSVD<Matrix6d>(j).singularValues();
    r.type2_condition[leg] =
        sv[5] > 0 ? sv[0] / sv[5] : std::numeric_limits<double>::infinity();
    r.type2_condition_max = std::max(r.type2_condition_max, r.type2_condition[leg]);
  }
  // Rigid-body motions of the four feet: translations and rotations about the B origin.
  Eigen::Matrix<double, 12, 6> rigid;
  for (int leg = 0; leg < kLegCount; ++leg) {
    rigid.block<3, 3>(3 * leg, 0).setIdentity();
    rigid.block<3, 3>(3 * leg, 3) = -skew(fk.legs[leg].foot_centre_m);
  }
  Eigen::HouseholderQR<Eigen::Matrix<double, 12, 6>> qr(rigid);
  Eigen::Matrix<double, 12, 6> basis =
      qr.householderQ() * Eigen::Matrix<double, 12, 6>::Identity();
  Matrix12x6 jf = foot_jacobian(q, fk);
  Matrix12x6 shape = jf - basis * (basis.transpose() * jf);
  // Dynamic size: GCC 12 warns (falsely) about the fixed-size 12x6 JacobiSVD under -Werror.
  r.type1_singular_values = Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(shape)).singularValues();
  r.type1_condition = r.type1_singular_values[5] > 0
                          ? r.type1_singular_values[0] / r.type1_singular_values[5]
                          : std::numeric_limits<double>::infinity();
  return r;
}

namespace {

// Unknowns of the whole-robot IK. Base updates are in B: p += R dp_b, R = R exp(dtheta).
struct IkState {
  MotorAngles q;
  Vector3d p;
  Matrix3d r;
  std::array<Vector3d, kLegCount> u;
};

// Newton step of the whole-robot IK, -J^-1 g, exploiting its structure: each rod direction u_i
// appears only in its own leg's six rows. Per leg, Gaussian elimination (partial pivoting) of the
// 6x3 u-block leaves three rows that fix du_i and three free of u; the latter from all legs form a
// 12x12 system in q and the base pose. Same step as a dense 24x24 LU at a fraction of the cost.
IkVector newton_step(const IkMatrix& j, const IkVector& g) {
  constexpr int kZ = kServoCount + 6;  // q and base pose
  constexpr int kCols = 3 + kZ + 1;    // [J_u | J_z | g]
  using Rows = Eigen::Matrix<double, kLegEquations, kCols, Eigen::RowMajor>;
  Eigen::Matrix<double, 3 * kLegCount, kZ> a;
  Eigen::Matrix<double, 3 * kLegCount, 1> b;
  std::array<Rows, kLegCount> m;
  for (int leg = 0; leg < kLegCount; ++leg) {
    const int row = kLegEquations * leg;
    Rows& ml = m[leg];
    ml.leftCols<3>() = j.block<kLegEquations, 3>(row, kZ + 3 * leg);
    ml.middleCols<kZ>(3) = j.block<kLegEquations, kZ>(row, 0);
    ml.col(kCols - 1) = g.segment<kLegEquations>(row);
    for (int c = 0; c < 3; ++c) {
      int pivot;
      ml.col(c).tail(kLegEquations - c).cwiseAbs().maxCoeff(&pivot);
      if (pivot) ml.row(c).swap(ml.row(c + pivot));
      for (int r = c + 1; r < kLegEquations; ++r) {
        double factor = ml(r, c) / ml(c, c);
        ml.row(r).tail(kCols - c) -= factor * ml.row(c).tail(kCols - c);
      }
    }
    a.middleRows<3>(3 * leg) = ml.block<3, kZ>(3, 3);
    b.segment<3>(3 * leg) = ml.block<3, 1>(3, kCols - 1);
  }
  IkVector dx;
  Eigen::Matrix<double, kZ, 1> dz = a.partialPivLu().solve(-b);
  dx.head<kZ>() = dz;
  for (int leg = 0; leg < kLegCount; ++leg) {
    const Rows& ml = m[leg];
    Vector3d du;
    for (int c = 2; c >= 0; --c) {
      double rhs = -ml(c, kCols - 1) - ml.block<1, kZ>(c, 3).dot(dz.transpose());
      for (int c2 = c + 1; c2 < 3; ++c2) rhs -= ml(c, c2) * du[c2];
      du[c] = rhs / ml(c, c);
    }
    dx.segment<3>(kZ + 3 * leg) = du;
  }
  return dx;
}

}  // namespace

// All 24 equations of the whole-robot IK at (q, base p, r, rod directions u); with `j_out` also
// their Jacobian (columns: q, dp_b, dtheta, u_1..u_4). Only the entries of its sparsity pattern
// are written, the same ones every time: the caller zeroes the matrix once.
double Kinematics::stance_equations(const std::array<Vector3d, kLegCount>& target, const MotorAngles& q,
                                    const Vector3d& base_p, const Matrix3d& base_r,
                                    const std::array<Vector3d, kLegCount>& rod_u, double* g_out,
                                    double* j_out) const {
  Eigen::Map<IkVector> g(g_out);
  Eigen::Map<IkMatrix> jm(j_out);  // not touched when j_out is null
  Eigen::Map<IkMatrix>* j = j_out ? &jm : nullptr;
  double c[kServoCount], sn[kServoCount];
  trig(q, c, sn);
  double res = 0.0;
  for (int leg = 0; leg < kLegCount; ++leg) {
    Vector3d p[kLinksPerLeg], dp[kLinksPerLeg], d[kLinksPerLeg];
    pins_at(leg, c, sn, p, j ? dp : nullptr);
    Vector3d f = base_r.transpose() * (target[leg] - base_p);
    double gl[kLegEquations];
    res = std::max(res, leg_equations(pins_[leg], p, f, rod_u[leg], d, gl));
    const int row = kLegEquations * leg;
    for (int k = 0; k < kLegEquations; ++k) g[row + k] = gl[k];
    if (!j) continue;
    const int ucol = kServoCount + 6 + 3 * leg;
    for (int k = 0; k < kLinksPerLeg; ++k) {
      (*j)(row + k, pins_[leg][k].servo_idx) = -d[k].dot(dp[k]);
      j->block<1, 3>(row + k, kServoCount) = -d[k].transpose();         // f = R^T(F - p) - dp_b
      j->block<1, 3>(row + k, kServoCount + 3) = d[k].cross(f).transpose();  // df = f x dtheta
      j->block<1, 3>(row + k, ucol) = pins_[leg][k].rod_s_m * d[k].transpose();
    }
    j->block<1, 3>(row + kLinksPerLeg, ucol) = rod_u[leg].transpose();
  }
  return res;
}

IkResult Kinematics::predict_stance(const std::array<Vector3d, kLegCount>& target, const IkResult& from) const {
  IkVector g;
  IkMatrix j = IkMatrix::Zero();
  std::array<Vector3d, kLegCount> u;
  for (int i = 0; i < kLegCount; ++i) u[i] = from.legs[i].rod_direction;
  stance_equations(target, from.q_rad, from.base.position_m, from.base.rotation, u, g.data(), j.data());
  const IkVector dx = newton_step(j, g);
  // The same update as solve_stance_from's full step.
  IkResult out;
  out.q_rad = from.q_rad;
  for (int k = 0; k < kServoCount; ++k) out.q_rad[k] += dx[k];
  out.base.position_m = from.base.position_m + from.base.rotation * dx.segment<3>(kServoCount);
  out.base.rotation = from.base.rotation * exp_so3(dx.segment<3>(kServoCount + 3));
  for (int i = 0; i < kLegCount; ++i)
    out.legs[i].rod_direction = (u[i] + dx.segment<3>(kServoCount + 6 + 3 * i)).normalized();
  return out;
}

IkResult Kinematics::solve_stance(const std::array<Vector3d, kLegCount>& target,
                                  const IkResult* warm, const SolveOptions& opt) const {
  IkResult r = solve_stance_from(target, warm, opt);
  if (warm && opt.retry_cold_on_wrong_branch && !(r.report.converged && r.assembly_ok)) {
    int spent = r.report.iterations;
    r = solve_stance_from(target, nullptr, opt);
    r.report.iterations += spent;
  }
  return r;
}

IkResult Kinematics::solve_stance_from(const std::array<Vector3d, kLegCount>& target,
                                       const IkResult* warm, const SolveOptions& opt) const {
  IkState x;
  if (warm) {
    x.q = warm->q_rad;
    x.p = warm->base.position_m;
    x.r = warm->base.rotation;
    for (int i = 0; i < kLegCount; ++i) x.u[i] = warm->legs[i].rod_direction;
  } else {
    // Gauge of the cold start: best-fit yaw and translation of the home feet onto the targets
    // (2-D Procrustes), so a stance given in any heading starts near its solution.
    Vector3d home_mean = Vector3d::Zero(), target_mean = Vector3d::Zero();
    for (int i = 0; i < kLegCount; ++i) {
      home_mean += home_.foot_centre_world_m(i) / kLegCount;
      target_mean += target[i] / kLegCount;
    }
    double sc = 0, ss = 0;
    for (int i = 0; i < kLegCount; ++i) {
      Vector3d a = home_.foot_centre_world_m(i) - home_mean, b = target[i] - target_mean;
      sc += a.x() * b.x() + a.y() * b.y();
      ss += a.x() * b.y() - a.y() * b.x();
    }
    Matrix3d yaw = Eigen::AngleAxisd(std::atan2(ss, sc), Vector3d::UnitZ()).toRotationMatrix();
    x.q = home_.q_rad;
    x.r = yaw * home_.base.rotation;
    x.p = target_mean + yaw * (home_.base.position_m - home_mean);
    for (int i = 0; i < kLegCount; ++i) x.u[i] = home_.legs[i].rod_direction;
  }

  auto evaluate = [&](const IkState& s, IkVector* g, IkMatrix* j) {
    return stance_equations(target, s.q, s.p, s.r, s.u, g->data(), j ? j->data() : nullptr);
  };
  auto step = [](const IkState& s, const IkVector& dx, double t) {
    IkState n = s;
    for (int i = 0; i < kServoCount; ++i) n.q[i] += t * dx[i];
    n.p += s.r * (t * dx.segment<3>(kServoCount));
    n.r = s.r * exp_so3(t * dx.segment<3>(kServoCount + 3));
    for (int i = 0; i < kLegCount; ++i)
      n.u[i] = (s.u[i] + t * dx.segment<3>(kServoCount + 6 + 3 * i)).normalized();
    return n;
  };

  IkResult out;
  IkVector g;
  IkMatrix j_a = IkMatrix::Zero(), j_b = IkMatrix::Zero();
  IkMatrix* j = &j_a;
  IkMatrix* j1 = &j_b;
  double res = evaluate(x, &g, j);
  while (res >= opt.tolerance_m && out.report.iterations < opt.max_iterations) {
    IkVector dx = newton_step(*j, g);
    double gn = g.norm(), t = 1.0;
    int halvings = 0;
    for (int h = 0;; ++h, t *= 0.5) {
      // The full step is nearly always taken, so its trial computes the Jacobian it will need
      // next. Halved trials (a diverging solve tries up to twelve per iteration) evaluate the
      // equations alone, and the Jacobian of the one that is taken is computed then: the same
      // numbers at a fraction of the cost.
      IkState x1 = step(x, dx, t);
      IkVector g1;
      double res1 = evaluate(x1, &g1, h == 0 ? j1 : nullptr);
      if (g1.norm() < gn || h == kMaxHalvings) {
        if (h != 0) evaluate(x1, &g1, j1);
        x = x1;
        g = g1;
        std::swap(j, j1);
        res = res1;
        halvings = h;
        break;
      }
    }
    ++out.report.iterations;
    if (res < opt.tolerance_m) break;
    if (halvings > 0 && opt.stall_after_iterations > 0 && out.report.iterations > opt.stall_after_iterations) {
      out.report.stalled = true;
      break;
    }
    if (opt.stall_beyond_limits_rad > 0 && res < opt.stall_residual_m) {
      for (int i = 0; i < kServoCount && !out.report.stalled; ++i) {
        const ServoDescription& s = d_.servos[i];
        out.report.stalled = std::max(s.min_angle_rad - x.q[i], x.q[i] - s.max_angle_rad) > opt.stall_beyond_limits_rad;
      }
      if (out.report.stalled) break;
    }
  }
  out.report.residual_m = res;
  out.report.converged = res < opt.tolerance_m;
  out.q_rad = x.q;
  out.base.position_m = x.p;
  out.base.rotation = x.r;
  out.assembly_ok = !out.report.stalled;  // a given-up solve is not worth the assembly check
  double c[kServoCount], sn[kServoCount];
  trig(x.q, c, sn);
  for (int leg = 0; leg < kLegCount; ++leg) {
    fill_leg_pose(leg, c, sn, x.r.transpose() * (target[leg] - x.p), x.u[leg], &out.legs[leg]);
    if (out.report.stalled) continue;
    out.assembly[leg] = check_assembly(leg, out.legs[leg]);
    out.assembly_ok = out.assembly_ok && out.assembly[leg].ok;
  }
  out.limit_violations = limit_violations(x.q);
  return out;
}

IkResult Kinematics::solve_step(const IkResult& stance, int swing_leg,
                                const Vector3d& swing_foot_centre_world_m, const IkResult* warm,
                                const SolveOptions& options) const {
  if (swing_leg < 0 || swing_leg >= kLegCount)
    throw std::invalid_argument("solve_step: swing_leg must be in [0, 3], got " +
                                std::to_string(swing_leg));
  std::array<Vector3d, kLegCount> target;
  for (int i = 0; i < kLegCount; ++i) target[i] = stance.foot_centre_world_m(i);
  target[swing_leg] = swing_foot_centre_world_m;
  return solve_stance(target, warm ? warm : &stance, options);
}

}  // namespace crawl6::gait
