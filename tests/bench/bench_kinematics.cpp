// Benchmark of gait/kinematics: median time per FK solve and per transition-point IK solve, warm-started
// from a neighbouring configuration (one foot moved by one 15 mm grid step, as in the gait search's
// snake order) and from the home pose, with iterations and residuals; baseline: a nested IK
// (outer Newton on q + base pose over FK, finite-difference Jacobian), the usual approach without
// the whole-robot analytic Jacobian.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/statics.h"
#include "tests/support/source_tree.h"

using namespace crawl6::gait;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

namespace {

struct Stats {
  std::vector<double> time_us;
  std::vector<int> iterations;
  double worst_residual_m = 0;
  int failures = 0;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void print(const char* name, const Stats& s) {
  std::vector<double> it(s.iterations.begin(), s.iterations.end());
  std::printf("  %-44s median %7.2f us  iterations median %.0f max %.0f  residual max %.1e m%s\n",
              name, median(s.time_us), median(it), it.empty() ? 0.0 : *std::max_element(it.begin(), it.end()),
              s.worst_residual_m, s.failures ? "  (FAILURES)" : "");
  if (s.failures) std::printf("    %d solves did not converge\n", s.failures);
}

template <typename F>
double time_us(F&& f) {
  auto t0 = Clock::now();
  f();
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Simple deterministic generator (same run to run).
struct Rng {
  uint64_t s;
  double uniform() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  }
};

// Baseline IK: unknowns q (6) and base pose (6); residual = FK feet placed by the base pose minus the
// targets (12); Jacobian by central finite differences of FK (each FK warm-started).
IkResult nested_fd_ik(const Kinematics& k, const std::array<Vector3d, kLegCount>& target,
                      const IkResult& start, double tol_m) {
  MotorAngles q = start.q_rad;
  BasePose base = start.base;
  FkResult fk = k.forward(q, nullptr);
  auto residual = [&](const MotorAngles& qq, const BasePose& b, const FkResult& f) {
    Eigen::Matrix<double, 12, 1> r;
    for (int i = 0; i < kLegCount; ++i)
      r.segment<3>(3 * i) = b.position_m + b.rotation * f.legs[i].foot_centre_m - target[i];
    (void)qq;
    return r;
  };
  auto perturbed = [&](int j, double h, MotorAngles* qq, BasePose* b) {
    *qq = q;
    *b = base;
    if (j < 6) (*qq)[j] += h;
    else if (j < 9) b->position_m[j - 6] += h;
    else b->rotation = Eigen::AngleAxisd(h, Vector3d::Unit(j - 9)).toRotationMatrix() * base.rotation;
  };
  IkResult out;
  const double h = 1e-7;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix<double, 12, 1> r = residual(q, base, fk);
    out.report.residual_m = r.cwiseAbs().maxCoeff();
    if (out.report.residual_m < tol_m) break;
    Eigen::Matrix<double, 12, 12> j;
    for (int c = 0; c < 12; ++c) {
      MotorAngles qp, qm;
      BasePose bp, bm;
      perturbed(c, h, &qp, &bp);
      perturbed(c, -h, &qm, &bm);
      j.col(c) = (residual(qp, bp, k.forward(qp, &fk)) - residual(qm, bm, k.forward(qm, &fk))) / (2 * h);
    }
    Eigen::Matrix<double, 12, 1> dx = j.partialPivLu().solve(-r);
    for (int i = 0; i < 6; ++i) q[i] += dx[i];
    base.position_m += dx.segment<3>(6);
    Vector3d w = dx.segment<3>(9);
    if (w.norm() > 0) base.rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * base.rotation;
    fk = k.forward(q, &fk);
    ++out.report.iterations;
  }
  out.report.converged = out.report.residual_m < tol_m;
  out.q_rad = q;
  out.base = base;
  out.legs = fk.legs;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path =
      argc > 1 ? argv[1] : crawl6::test::source_dir(CRAWL6_SOURCE_DIR_DEFAULT) + "/gait/robots/reference.json";
  RobotDescription d = load_robot_description(path);
  Kinematics k(d);
  std::printf("bench_kinematics: %s (hash %s)\n", path.c_str(), d.content_hash.c_str());

  // A walk over transition-point stances: foot 1 fixed at (0.11, 0.11) (thesis 3.2), each step moves
  // one coordinate of feet 2-4 by one 15 mm grid step inside the thesis's search box; steps that
  // leave the joint limits are undone. Each stance is the neighbour of the next.
  const double grid_m = 0.015;
  const double lo[6] = {-0.17, 0.05, -0.17, -0.17, 0.05, -0.17};
  const double hi[6] = {-0.05, 0.17, -0.05, -0.05, 0.17, -0.05};
  double xy[6] = {-0.095, 0.095, -0.095, -0.095, 0.095, -0.095};
  Rng rng{12345};
  std::vector<std::array<Vector3d, kLegCount>> targets;
  std::vector<IkResult> solutions;
  IkResult prev;
  bool have_prev = false;
  while (targets.size() < 2000) {
    double trial[6];
    std::copy(xy, xy + 6, trial);
    int c = static_cast<int>(rng.uniform() * 6);
    trial[c] += rng.uniform() < 0.5 ? -grid_m : grid_m;
    if (trial[c] < lo[c] - 1e-9 || trial[c] > hi[c] + 1e-9) continue;
    std::array<Vector2d, kLegCount> feet_xy = {Vector2d(0.11, 0.11), Vector2d(trial[0], trial[1]),
                                               Vector2d(trial[2], trial[3]), Vector2d(trial[4], trial[5])};
    auto feet = feet_on_floor(feet_xy, d.rod.foot_radius_m);
    IkResult r = k.solve_stance(feet, have_prev ? &prev : nullptr);
    if (!r.feasible()) continue;
    std::copy(trial, trial + 6, xy);
    targets.push_back(feet);
    solutions.push_back(r);
    prev = r;
    have_prev = true;
  }
  const size_t n = targets.size();
  std::printf("%zu feasible transition-point stances (grid walk, %.0f mm steps)\n", n, grid_m * 1e3);

  // Design checks on the same stances (design note: Type-1 condition median 3.2, p99 4.8; about 2 %
  // of reachable stances closer than 5 mm between neighbouring top links).
  {
    std::vector<double> cond;
    int close = 0;
    for (size_t i = 0; i < n; ++i) {
      FkResult f = k.forward(solutions[i].q_rad, nullptr);
      cond.push_back(k.singularities(solutions[i].q_rad, f).type1_condition);
      close += !self_clearance(d, solutions[i].legs).ok;
    }
    std::sort(cond.begin(), cond.end());
    std::printf("design checks over these stances: Type-1 condition median %.2f p99 %.2f max %.2f; "
                "clearance < %.0f mm in %.1f %%\n",
                cond[n / 2], cond[n * 99 / 100], cond.back(), d.min_clearance_m * 1e3, 100.0 * close / n);
  }
  Stats fk_warm, fk_home, ik_warm, ik_home, ik_fd;
  std::vector<FkResult> fks(n);
  for (size_t i = 0; i < n; ++i) fks[i] = k.forward(solutions[i].q_rad);
  const int passes = 3;
  for (int pass = 0; pass < passes; ++pass) {
    for (size_t i = 1; i < n; ++i) {
      const MotorAngles& q = solutions[i].q_rad;
      FkResult f;
      fk_warm.time_us.push_back(time_us([&] { f = k.forward(q, &fks[i - 1]); }));
      if (pass == 0) {
        fk_warm.iterations.push_back(f.report.iterations);
        fk_warm.worst_residual_m = std::max(fk_warm.worst_residual_m, f.report.residual_m);
        fk_warm.failures += !f.report.converged || !f.assembly_ok;
      }
      fk_home.time_us.push_back(time_us([&] { f = k.forward(q); }));
      if (pass == 0) {
        fk_home.iterations.push_back(f.report.iterations);
        fk_home.worst_residual_m = std::max(fk_home.worst_residual_m, f.report.residual_m);
        fk_home.failures += !f.report.converged || !f.assembly_ok;
      }
      IkResult r;
      ik_warm.time_us.push_back(time_us([&] { r = k.solve_stance(targets[i], &solutions[i - 1]); }));
      if (pass == 0) {
        ik_warm.iterations.push_back(r.report.iterations);
        ik_warm.worst_residual_m = std::max(ik_warm.worst_residual_m, r.report.residual_m);
        ik_warm.failures += !r.report.converged || !r.assembly_ok;
      }
      ik_home.time_us.push_back(time_us([&] { r = k.solve_stance(targets[i]); }));
      if (pass == 0) {
        ik_home.iterations.push_back(r.report.iterations);
        ik_home.worst_residual_m = std::max(ik_home.worst_residual_m, r.report.residual_m);
        ik_home.failures += !r.report.converged || !r.assembly_ok;
      }
      if (pass == 0 && i % 4 == 1) {  // the baseline is slow: every 4th stance, one pass
        ik_fd.time_us.push_back(
            time_us([&] { r = nested_fd_ik(k, targets[i], solutions[i - 1], 1e-10); }));
        ik_fd.iterations.push_back(r.report.iterations);
        ik_fd.worst_residual_m = std::max(ik_fd.worst_residual_m, r.report.residual_m);
        ik_fd.failures += !r.report.converged;
      }
    }
  }
  // Stepping phase: foot 1 lifted in 1 mm steps to 30 mm, each solve warm from the previous one.
  Stats step;
  for (size_t i = 0; i < n; i += 10) {
    IkResult prev_step = solutions[i];
    for (int mm = 1; mm <= 30; ++mm) {
      Vector3d swing = targets[i][0] + Vector3d(0, 0, 0.001 * mm);
      IkResult r;
      step.time_us.push_back(time_us([&] { r = k.solve_step(solutions[i], 0, swing, &prev_step); }));
      step.iterations.push_back(r.report.iterations);
      step.worst_residual_m = std::max(step.worst_residual_m, r.report.residual_m);
      step.failures += !r.report.converged || !r.assembly_ok;
      prev_step = r;
    }
  }
  std::printf("forward kinematics (4 legs, 6x6 Newton each, tolerance 1e-12 m):\n");
  print("FK warm from neighbouring stance", fk_warm);
  print("FK from home pose", fk_home);
  std::printf("transition-point IK (24 unknowns, analytic Jacobian, tolerance 1e-12 m):\n");
  print("IK warm from neighbouring stance", ik_warm);
  print("IK from home pose (yaw/translation fitted)", ik_home);
  print("stepping-phase IK, swing foot +1 mm, warm", step);
  std::printf("baseline:\n");
  print("nested IK, FD Jacobian, warm from neighbour", ik_fd);
  std::printf("ratios: IK home/warm %.2fx, baseline/IK warm %.1fx, FK home/warm %.2fx\n",
              median(ik_home.time_us) / median(ik_warm.time_us),
              median(ik_fd.time_us) / median(ik_warm.time_us),
              median(fk_home.time_us) / median(fk_warm.time_us));
  bool goal = median(ik_warm.time_us) <= 20.0 && ik_warm.worst_residual_m <= 1e-9 && !ik_warm.failures;
  std::printf("goal (warm IK <= 20 us, residual <= 1e-9 m): %s\n", goal ? "met" : "NOT met");
  return 0;
}
