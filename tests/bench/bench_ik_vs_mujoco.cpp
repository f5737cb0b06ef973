// Our transition-point IK against MuJoCo used as the thesis used it (3.4.3, Table 3.5): feet welded
// to mocap targets, settled until every foot is within 1 mm and the base has stopped; time and
// accuracy on the same 1,000 feasible grid configurations: 50 runs of 20 consecutive feasible
// configurations in snake order, one run starting at a fixed-seed random point of each 1/50 of the
// snake order, so the sample spans the whole grid and not only the extreme stances at its corner.
// Both methods visit the sample in that order and warm-start from the previous configuration, as
// the thesis did along the snake (a run's first configuration starts from the last run's end).
// MuJoCo settles two chains of 25 runs on two threads (each chain starts at the placement pose, and
// so does our IK there); times are the measuring thread's CPU time, for both methods, so that
// neither the second thread nor other load on the machine enters the figures.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <mujoco/mujoco.h>

#include "gait/kinematics.h"
#include "gait/mjcf/mjcf.h"
#include "gait/robot_description.h"
#include "gait/search/grid.h"
#include "host_sim/mujoco_model.h"

using namespace crawl6;

namespace {

constexpr std::size_t kConfigs = 1000;
constexpr int kRuns = 50;                 // runs of consecutive snake-order configurations
constexpr std::size_t kPerRun = kConfigs / kRuns;
constexpr std::uint64_t kSampleSeed = 20240614;  // fixed: every run of the bench sees one sample
constexpr int kChains = 2;                // MuJoCo threads, each settling kRuns / kChains runs in order
constexpr double kFootTolM = 1e-3;        // thesis 3.3.1 convergence criterion
constexpr double kBaseSettledMS = 1e-3;   // base speed below which it counts as settled
constexpr double kMaxSettleS = 2.0;       // give up on a configuration after this much sim time

std::atomic<int> mujoco_warnings{0};

double thread_cpu_us() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
}

// The thesis model: bars as bodies on connect constraints, Table 3.5 solver parameters, 1 ms step,
// free base without floor, four mocap bodies welded to the foot-sphere centres.
std::string thesis_model(const gait::RobotDescription& d, const gait::Kinematics& kin) {
  gait::mjcf::MjcfOptions o;
  o.bar_model = gait::mjcf::BarModel::kBodies;
  o.passive_joint = gait::mjcf::PassiveJoint::kBall;  // the thesis: spherical joints, free rod spin
  o.floor = false;
  o.timestep_s = 1e-3;
  o.chain = {0.002, 1.0, {0.99, 0.999, 0.001, 0.1, 2.0}};
  std::string xml = gait::mjcf::generate_mjcf(d, o);
  std::string bodies, welds;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d f = kin.home().foot_centre_world_m(i);
    char b[256];
    std::snprintf(b, sizeof b, "    <body name=\"target%d\" mocap=\"true\" pos=\"%.9g %.9g %.9g\"/>\n", i + 1, f.x(), f.y(), f.z());
    bodies += b;
    std::snprintf(b, sizeof b,
                  "    <weld body1=\"target%d\" body2=\"leg%d_rod\" solref=\"0.002 1\" solimp=\"0.9 0.99 0.001 0.1 2\"/>\n",
                  i + 1, i + 1);
    welds += b;
  }
  xml.insert(xml.find("<worldbody>") + std::string("<worldbody>\n").size(), bodies);
  xml.insert(xml.find("</equality>"), welds);
  return xml;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string src = argc > 1 ? argv[1] : CRAWL6_SOURCE_DIR_DEFAULT;
  const gait::RobotDescription d = gait::load_robot_description(src + "/gait/robots/reference.json");
  const gait::Kinematics kin(d);
  const gait::search::GridDefinition grid = gait::search::make_grid(d, gait::search::GridParams{});

  // Run r starts at a random snake index of the r-th 1/kRuns of the snake order (or where run r-1
  // ended, if that is later) and takes the next kPerRun configurations our IK finds feasible; a run
  // that reaches the end of the order goes on at its unvisited beginning, before run 0.
  const std::uint64_t n_configs = grid.config_count(), stratum = n_configs / kRuns;
  std::mt19937_64 rng(kSampleSeed);
  std::uint64_t run_start[kRuns];
  for (int run = 0; run < kRuns; ++run) run_start[run] = run * stratum + rng() % stratum;
  std::uint64_t k = 0, end = n_configs;  // next snake index to visit, and where to stop
  bool wrapped = false;
  std::vector<std::array<Eigen::Vector3d, 4>> targets;
  std::vector<gait::IkResult> ours;
  std::vector<double> our_us;
  std::size_t run_first[kRuns + 1];  // index in targets of each run's first configuration
  int short_runs = 0;
  double centre_steps = 0.0;  // mean |grid coordinate - grid centre|, in grid steps: 0 centre, (n-1)/2 edge
  {
    gait::IkResult prev = kin.home();
    for (int run = 0; run < kRuns; ++run) {
      if (run % (kRuns / kChains) == 0) prev = kin.home();  // a chain starts at the placement pose
      run_first[run] = targets.size();
      std::size_t taken = 0;
      if (!wrapped) k = std::max(k, run_start[run]);
      while (taken < kPerRun) {
        if (k == end) {
          if (wrapped) break;
          wrapped = true;
          k = 0;
          end = run_start[0];
          continue;
        }
        const gait::search::GridCoords g = gait::search::snake_coords(k++, grid.n);
        const auto xy = grid.feet_xy_m(g);
        std::array<Eigen::Vector2d, 4> c;
        for (int i = 0; i < 4; ++i) c[i] = {xy[i].x, xy[i].y};
        const auto t = gait::feet_on_floor(c, d.rod.foot_radius_m);
        const double t0 = thread_cpu_us();
        gait::IkResult r = kin.solve_stance(t, &prev);
        const double us = thread_cpu_us() - t0;
        if (!r.feasible()) continue;
        prev = r;
        targets.push_back(t);
        ours.push_back(r);
        our_us.push_back(us);
        for (int a : g) centre_steps += std::fabs(a - 0.5 * (grid.n - 1)) / gait::search::kGridDims;
        ++taken;
      }
      if (taken < kPerRun) ++short_runs;
    }
  }
  run_first[kRuns] = targets.size();
  centre_steps /= static_cast<double>(targets.size());

  host_sim::MujocoErrorScope errors;
  // Both chains may warn at once; the scope's log is not thread-safe, so count here instead.
  mju_user_warning = [](const char*) { ++mujoco_warnings; };
  const host_sim::ModelPtr m = host_sim::load_model_from_xml(thesis_model(d, kin));
  int qadr[6], act[6], foot_site[4], mocap[4];
  for (int s = 0; s < 6; ++s) {
    const std::string n = "servo" + std::to_string(s + 1);
    qadr[s] = m->jnt_qposadr[host_sim::id_of(m.get(), mjOBJ_JOINT, n)];
    act[s] = host_sim::id_of(m.get(), mjOBJ_ACTUATOR, n);
  }
  for (int i = 0; i < 4; ++i) {
    foot_site[i] = host_sim::id_of(m.get(), mjOBJ_SITE, "foot" + std::to_string(i + 1));
    mocap[i] = m->body_mocapid[host_sim::id_of(m.get(), mjOBJ_BODY, "target" + std::to_string(i + 1))];
  }
  const int base_dof = m->jnt_dofadr[host_sim::id_of(m.get(), mjOBJ_JOINT, "base")];
  const int placement = mj_name2id(m.get(), mjOBJ_KEY, "placement");

  const std::size_t n = targets.size();
  std::vector<double> mj_us(n), mj_steps(n), q_err_deg(n), foot_err_mm(n);
  std::vector<char> settled(n, 0);
  std::vector<double> end_foot_mm(n), end_base_mm_s(n);  // where the settling loop stopped
  // Settles configurations [begin, end) in order on its own mjData, from the placement keyframe.
  auto settle_chain = [&](std::size_t begin, std::size_t end) {
    host_sim::DataPtr data(mj_makeData(m.get()));
    mjData* dd = data.get();
    mj_resetDataKeyframe(m.get(), dd, placement);
    for (std::size_t c = begin; c < end; ++c) {
      // The thesis moved the mocap targets in the floor frame and let the free base follow.
      for (int i = 0; i < 4; ++i)
        for (int a = 0; a < 3; ++a) dd->mocap_pos[3 * mocap[i] + a] = targets[c][i][a];
      const double t0 = thread_cpu_us();
      int steps = 0;
      while (steps * m->opt.timestep < kMaxSettleS) {
        for (int s = 0; s < 6; ++s) dd->ctrl[act[s]] = dd->qpos[qadr[s]];  // motors free, as in the thesis
        mj_step(m.get(), dd);
        ++steps;
        double worst = 0.0;
        for (int i = 0; i < 4; ++i) {
          double e2 = 0.0;
          for (int a = 0; a < 3; ++a) e2 += std::pow(dd->site_xpos[3 * foot_site[i] + a] - targets[c][i][a], 2);
          worst = std::max(worst, std::sqrt(e2));
        }
        const double v = std::sqrt(std::pow(dd->qvel[base_dof], 2) + std::pow(dd->qvel[base_dof + 1], 2) +
                                   std::pow(dd->qvel[base_dof + 2], 2));
        end_foot_mm[c] = worst * 1e3;
        end_base_mm_s[c] = v * 1e3;
        if (worst < kFootTolM && v < kBaseSettledMS) {
          settled[c] = 1;
          break;
        }
      }
      mj_us[c] = thread_cpu_us() - t0;
      mj_steps[c] = steps;
      // Accuracy of MuJoCo's angles: our exact FK of them against the targets' foot layout.
      gait::MotorAngles q{};
      double dq = 0.0;
      for (int s = 0; s < 6; ++s) {
        q[s] = dd->qpos[qadr[s]];
        dq = std::max(dq, std::fabs(q[s] - ours[c].q_rad[s]));
      }
      q_err_deg[c] = dq * 180.0 / M_PI;
      const gait::FkResult fk = kin.forward(q);
      const gait::FkResult fk_ours = kin.forward(ours[c].q_rad);
      double fe = 0.0;
      for (int i = 0; i < 4; ++i) fe = std::max(fe, (fk.legs[i].foot_centre_m - fk_ours.legs[i].foot_centre_m).norm());
      foot_err_mm[c] = fe * 1e3;
    }
  };
  // Chains of whole runs, one thread each (the thesis settled one configuration after another;
  // a chain's first run starts from the placement keyframe instead of the previous run's end).
  std::vector<std::thread> threads;
  std::vector<std::string> failures(kChains);
  for (int ch = 0; ch < kChains; ++ch) {
    const std::size_t begin = run_first[ch * kRuns / kChains], end = run_first[(ch + 1) * kRuns / kChains];
    threads.emplace_back([&, ch, begin, end] {
      try {
        settle_chain(begin, end);
      } catch (const std::exception& e) {
        failures[ch] = e.what();
      }
    });
  }
  for (auto& t : threads) t.join();
  for (const std::string& f : failures) {
    if (!f.empty()) {
      std::fprintf(stderr, "bench_ik_vs_mujoco: %s\n", f.c_str());
      return 1;
    }
  }
  const int unsettled = static_cast<int>(std::count(settled.begin(), settled.end(), 0));
  // Split by outcome: what settling costs when it succeeds, and where MuJoCo stops when it does not.
  std::vector<double> ok_us, ok_steps, stuck_foot_mm;
  int stopped = 0;  // not settled although the base had stopped: the feet rest off target
  for (std::size_t c = 0; c < n; ++c) {
    if (settled[c]) {
      ok_us.push_back(mj_us[c]);
      ok_steps.push_back(mj_steps[c]);
    } else {
      stuck_foot_mm.push_back(end_foot_mm[c]);
      if (end_base_mm_s[c] < kBaseSettledMS * 1e3) ++stopped;
    }
  }
  std::vector<double> our_res;
  for (const gait::IkResult& r : ours) our_res.push_back(r.report.residual_m);

  std::printf("IK vs MuJoCo as in the thesis (weld-to-mocap settling, Table 3.5, 1 ms step) on %zu feasible grid\n"
              "configurations: %d runs of %zu in snake order from fixed-seed random starts across the grid"
              " (%d runs short),\n  mean distance from the grid centre %.2f of %.1f steps\n",
              targets.size(), kRuns, kPerRun, short_runs, centre_steps, 0.5 * (grid.n - 1));
  std::printf("  ours:   median %.1f us per configuration (warm-started), max residual %.2e m, feet exact\n",
              median(our_us), *std::max_element(our_res.begin(), our_res.end()));
  std::printf("  MuJoCo: median %.0f us per configuration (%.0f steps), p99 %.0f us, %d of %zu not settled in %.0f s\n"
              "          (settled = every foot within 1 mm of its target and the base slower than 1 mm/s)\n",
              median(mj_us), median(mj_steps), pct(mj_us, 0.99), unsettled, targets.size(), kMaxSettleS);
  if (!ok_us.empty())
    std::printf("  MuJoCo settled (%zu): median %.0f us (%.0f steps), %.0fx ours\n", ok_us.size(), median(ok_us),
                median(ok_steps), median(ok_us) / median(our_us));
  if (unsettled > 0)
    std::printf("  MuJoCo not settled (%d): base stopped in %d, worst foot still off target by median %.2f mm, max %.2f mm\n",
                unsettled, stopped, median(stuck_foot_mm), *std::max_element(stuck_foot_mm.begin(), stuck_foot_mm.end()));
  std::printf("  MuJoCo angles vs exact IK: median %.3f deg, p99 %.3f deg, max %.3f deg\n", median(q_err_deg),
              pct(q_err_deg, 0.99), *std::max_element(q_err_deg.begin(), q_err_deg.end()));
  std::printf("  foot shape error of MuJoCo's angles (exact FK, base frame): median %.2f mm, p99 %.2f mm, max %.2f mm\n",
              median(foot_err_mm), pct(foot_err_mm, 0.99), *std::max_element(foot_err_mm.begin(), foot_err_mm.end()));
  std::printf("  time ratio MuJoCo / ours (medians over all, thread CPU time; unsettled ones cost the %.0f s cap): %.0fx\n",
              kMaxSettleS, median(mj_us) / median(our_us));
  if (mujoco_warnings > 0) std::printf("  MuJoCo warnings while settling: %d\n", mujoco_warnings.load());
  return 0;
}
