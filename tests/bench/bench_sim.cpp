// bench_sim: real-time factor of the full host simulation (daemon core + PCA9685 fake + servo
// model + MuJoCo at 1e-4 s + per-tick recording) on one thread, against bare mj_step of the same
// model standing in the same run, and the simulation's walking goals. Goal: >= 4x real time.
// Every 1e-4 s run is then replayed: its own mj_steps alone, with the ctrl each step had (final
// state checked bit for bit), i.e. the physics floor of that walk; walking costs the solver more
// than standing (sliding contacts on the elliptic cone), so that floor is below the standing figure.
// The last lines are the worst real-time factor of the 1e-4 s runs against the goal, and the worst
// physics floor of the same runs.
//
// Without a compiled-in crawl gait: the IK step-in-place TEST FIXTURE of tests/host_sim (the
// stand pose alone would leave the solver idle and flatter the figure).
// Wall time on a shared machine includes other processes; the thread CPU time is the one-core figure.
// Then the walking goals, each from its own run (3 cycles, spins 10): the default crawl at
// a 20 s and a 10 s cycle (and 20 s at a 2e-4 s time step), every spin gait at its default cycle,
// and every arc (turning crawl) for the crawl's cycles: progress and turn against its table.
// --profile: MuJoCo's per-stage timers and the model sizes of both models, then exit.
// --chain-model: the goal figures on the chains model (the one before the translating rods).
// --cone pyramidal: all of it on MuJoCo's friction pyramid instead of the ellipse (crawl6-sim --cone).
// Usage: bench_sim [--cycles N] [--spin-cycles N] [--profile] [--chain-model] [--cone elliptic|pyramidal]
// (default 3 cycles, spins 10: on the pyramid their turn scattered from cycle to cycle, so the worst,
// best and mean are printed)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
#include "tables/builtin_tables.h"
#include "tests/host_sim/step_fixture.h"
#include "tests/support/source_tree.h"

using namespace crawl6;

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double wall_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The model the scenarios run on: the simulation's default, or the chains (--chain-model).
// --cone pyramidal: every model of this run on MuJoCo's friction pyramid (default: the ellipse).
gait::mjcf::FrictionCone g_cone = gait::mjcf::FrictionCone::kElliptic;

gait::mjcf::MjcfOptions model_options(const gait::RobotDescription& robot, bool chain) {
  gait::mjcf::MjcfOptions o = host_sim::default_simulation_config(robot).mjcf;
  o.cone = g_cone;
  if (chain) {  // the model before (same as MjcfOptions{} apart from the time step)
    o.rod_mount = gait::mjcf::RodMount::kChain;
    o.explicit_contact_pairs = false;
    o.visual_geoms = true;
  }
  return o;
}

// Worst real-time factor (CPU) of the 1e-4 s runs, for the closing line.
double g_worst_rtf = 1e9;
// Worst real-time factor of the same runs' physics replayed alone (NaN once a replay differed).
double g_worst_floor_rtf = 1e9;

struct DataFree {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
struct Recording {
  std::unique_ptr<mjData, DataFree> start;
  std::vector<mjtNum> ctrl;          // nu per step
  std::vector<std::uint8_t> limp;    // per step, bit k: servo k limp (the servo model zeroes its kp)
};
static_assert(gait::kServoCount <= 8, "one bit per servo in Recording::limp");

// Each servo's actuator kp as the servo model had it at a step with limp bits `limp`.
void apply_limp(host_sim::Simulation& sim, std::uint8_t limp) {
  for (int k = 0; k < gait::kServoCount; ++k)
    host_sim::set_actuator_kp(sim.robot().model(), sim.robot().index().actuator[k],
                              (limp >> k) & 1u ? 0.0 : sim.servos().powered_kp(k));
}

std::uint8_t limp_bits(const host_sim::Simulation& sim) {
  std::uint8_t bits = 0;
  for (int k = 0; k < gait::kServoCount; ++k)
    if (sim.servos().limp(k)) bits |= static_cast<std::uint8_t>(1u << k);
  return bits;
}

// The physics floor of a real walk: the run's own mj_steps again on a copy of its first state,
// each step with the ctrl the servo model gave it, and nothing else (no daemon, servo model or
// recording). The final state must equal the simulation's bit for bit (same mjModel, same
// inputs), which shows it is the same physics; then full / replay is what the rest costs.
// Returns the replay's real-time factor (CPU), NaN when it did not reproduce the run.
double replay_physics(host_sim::Simulation& sim, const Recording& rec, double full_us) {
  mjModel* m = sim.robot().model();
  if (!rec.start || m->nu == 0) return std::nan("");
  std::unique_ptr<mjData, DataFree> d(mj_copyData(nullptr, m, rec.start.get()));
  const std::size_t steps = rec.ctrl.size() / static_cast<std::size_t>(m->nu);
  // The simulation runs mj_forward after each tick's steps (its samples), which also refreshes
  // the solver's warm start: the replay does the same to stay on the same trajectory.
  const std::size_t steps_per_tick = static_cast<std::size_t>(std::lround(sim.tick_period_s() / m->opt.timestep));
  const std::uint8_t limp_end = limp_bits(sim);
  const double c0 = thread_cpu_s();
  for (std::size_t i = 0; i < steps; ++i) {
    std::copy(rec.ctrl.begin() + i * m->nu, rec.ctrl.begin() + (i + 1) * m->nu, d->ctrl);
    if (i == 0 || rec.limp[i] != rec.limp[i - 1]) apply_limp(sim, rec.limp[i]);
    mj_step(m, d.get());
    if ((i + 1) % steps_per_tick == 0) mj_forward(m, d.get());
  }
  const double cpu = thread_cpu_s() - c0;
  apply_limp(sim, limp_end);
  const mjData* end = sim.robot().data();
  const bool same = std::equal(d->qpos, d->qpos + m->nq, end->qpos) && std::equal(d->qvel, d->qvel + m->nv, end->qvel);
  const double replay_us = 1e6 * cpu / static_cast<double>(steps);
  std::printf("physics:  the same %zu steps replayed alone (mj_step with their ctrl, mj_forward per tick; final state %s): %.1f us/step, "
              "real-time factor %.2fx on one core = the physics floor of this walk; the full simulation costs %.2fx "
              "that (daemon, PCA9685 fake, servo model, samples, and recording the replay)\n",
              steps, same ? "identical bit for bit" : "DIFFERENT (not the same physics)", replay_us,
              static_cast<double>(steps) * m->opt.timestep / cpu, full_us / replay_us);
  return same ? static_cast<double>(steps) * m->opt.timestep / cpu : std::nan("");
}

// One scenario on a fresh simulation: its summary, and its speed against the bare physics.
// replay: also step this run's own physics alone afterwards (see replay_physics).
host_sim::Summary run(const gait::RobotDescription& robot, const tables::TableSet& set, host_sim::ScenarioConfig sc,
                      double bare_us, bool chain, double timestep_s = 1e-4, bool replay = false) {
  sc.settle_s = 0.5;
  sc.hold_after_s = 0.5;
  host_sim::SimulationConfig config = host_sim::default_simulation_config(robot);
  config.mjcf = model_options(robot, chain);
  config.mjcf.timestep_s = timestep_s;
  host_sim::Simulation sim(config, set);
  // The state before the first step, then every step's ctrl and limp servos, for replay_physics
  // (recording them is part of the full run's time, a few ns per step).
  Recording rec;
  if (replay) {
    sim.set_on_physics_step([&rec, &sim](const mjData& d) {
      if (!rec.start) rec.start.reset(mj_copyData(nullptr, sim.robot().model(), &d));
      rec.ctrl.insert(rec.ctrl.end(), d.ctrl, d.ctrl + sim.robot().model()->nu);
      rec.limp.push_back(limp_bits(sim));
    });
  }
  const double c0 = thread_cpu_s(), w0 = wall_s();
  const host_sim::Summary s = host_sim::run_scenario(sim, sc);
  const double cpu = thread_cpu_s() - c0, wall = wall_s() - w0;
  const double full_us = 1e6 * cpu / static_cast<double>(sim.physics_steps());
  if (replay) {
    const double floor_rtf = replay_physics(sim, rec, full_us);
    g_worst_floor_rtf = std::isnan(floor_rtf) ? floor_rtf : std::min(g_worst_floor_rtf, floor_rtf);
  }
  std::printf("\n%s", host_sim::format_summary(s, false).c_str());
  if (timestep_s == 1e-4) g_worst_rtf = std::min(g_worst_rtf, sim.time_s() / cpu);
  std::printf("speed:    %.1f s simulated, %lld steps: %.1f us/step CPU = %.2fx bare physics; real-time factor "
              "%.2fx on one core (CPU time), %.2fx wall (goal >= %.0fx on one core at 1e-4 s) -> %s\n",
              sim.time_s(), static_cast<long long>(sim.physics_steps()), full_us, full_us / bare_us, sim.time_s() / cpu,
              sim.time_s() / wall, host_sim::kRealTimeGoal,
              timestep_s != 1e-4                              ? "other time step, for comparison"
              : sim.time_s() / cpu >= host_sim::kRealTimeGoal ? "met"
                                                              : "NOT met");
  return s;
}

// Monotonic (vDSO) for the stage timers: the thread CPU clock is a system call, ~0.5 us each.
mjtNum timer_us() { return 1e6 * wall_s(); }

// Per-stage CPU time of bare mj_step on `model` (MuJoCo's own timers through mjcb_time), with the
// model's sizes: where the physics time goes.
void profile(const char* label, host_sim::RobotModel& model, int steps) {
  mjModel* m = model.model();
  mjData* d = model.data();
  mjcb_time = timer_us;
  for (int i = 0; i < mjNTIMER; ++i) d->timer[i] = mjTimerStat{};
  int nefc_max = 0, ncon_max = 0;
  for (int i = 0; i < steps; ++i) {
    mj_step(m, d);
    nefc_max = std::max(nefc_max, d->nefc);
    ncon_max = std::max(ncon_max, d->ncon);
  }
  mjcb_time = nullptr;
  std::printf("profile %s: nbody %d, njnt %d, nv %d, ngeom %d (in the broad phase %d), neq %d, ntendon %d, nefc <= %d, "
              "ncon <= %d, solver iterations last step %d\n",
              label, m->nbody, m->njnt, m->nv, m->ngeom,
              static_cast<int>(std::count_if(m->geom_contype, m->geom_contype + m->ngeom, [](int c) { return c != 0; })) +
                  static_cast<int>(std::count_if(m->geom_conaffinity, m->geom_conaffinity + m->ngeom,
                                                 [](int c) { return c != 0; })),
              m->neq, m->ntendon, nefc_max, ncon_max, d->solver_iter);
  static const char* const kNames[mjNTIMER] = {"step", "forward", "inverse", "position", "velocity", "actuation",
                                               "acceleration", "constraint", "pos_kinematics", "pos_inertia",
                                               "pos_collision", "pos_make", "pos_project"};
  const double step_us = d->timer[mjTIMER_STEP].duration / steps;
  for (int i = 0; i < mjNTIMER; ++i) {
    if (d->timer[i].number == 0) continue;
    std::printf("  %-15s %7.2f us/step %5.1f%%\n", kNames[i], d->timer[i].duration / steps,
                100 * d->timer[i].duration / steps / step_us);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::int64_t cycles = 3, spin_cycles = 10;
  bool profile_only = false;
  bool chain = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--cycles") == 0 && i + 1 < argc) {
      cycles = std::atoll(argv[++i]);
    } else if (std::strcmp(argv[i], "--spin-cycles") == 0 && i + 1 < argc) {
      spin_cycles = std::atoll(argv[++i]);
    } else if (std::strcmp(argv[i], "--profile") == 0) {
      profile_only = true;
    } else if (std::strcmp(argv[i], "--chain-model") == 0) {
      chain = true;
    } else if (std::strcmp(argv[i], "--cone") == 0 && i + 1 < argc && std::strcmp(argv[i + 1], "pyramidal") == 0) {
      g_cone = gait::mjcf::FrictionCone::kPyramidal;
      ++i;
    } else if (std::strcmp(argv[i], "--cone") == 0 && i + 1 < argc && std::strcmp(argv[i + 1], "elliptic") == 0) {
      ++i;
    } else {
      std::fprintf(stderr, "usage: bench_sim [--cycles N] [--spin-cycles N] [--profile] [--chain-model] [--cone elliptic|pyramidal]\n");
      return 2;
    }
  }
  try {
    const gait::RobotDescription robot = gait::load_robot_description(
        crawl6::test::source_dir(CRAWL6_SOURCE_DIR_DEFAULT) + "/gait/robots/reference.json");
    const gait::Kinematics kin(robot);
    host_sim::MujocoErrorScope errors;

    // Baseline: bare physics, actuators holding the standing pose, the chains and the simulation's
    // model in alternating 0.4 s slices (so both see the same load on a shared machine), 2 s each.
    host_sim::RobotModel bare_models[2] = {host_sim::RobotModel(robot, model_options(robot, true)),
                                           host_sim::RobotModel(robot, model_options(robot, false))};
    const char* const bare_names[2] = {"chains (--chain-model)", "simulation model"};
    double bare_cpu_s[2] = {0, 0}, bare_wall_s[2] = {0, 0};
    const int slice_steps = 4000, slices = 5;
    for (int r = 0; r < slices; ++r) {
      for (int k = 0; k < 2; ++k) {
        const double c0 = thread_cpu_s(), w0 = wall_s();
        for (int i = 0; i < slice_steps; ++i) mj_step(bare_models[k].model(), bare_models[k].data());
        bare_cpu_s[k] += thread_cpu_s() - c0;
        bare_wall_s[k] += wall_s() - w0;
      }
    }
    const int bare_steps = slice_steps * slices;
    for (int k = 0; k < 2; ++k) {
      const mjModel* m = bare_models[k].model();
      std::printf("bare mj_step, %s (nv %d, %d equality rows, timestep %g s): %.1f us/step CPU (%.1f wall), "
                  "real-time factor %.2fx CPU\n",
                  bare_names[k], m->nv, m->neq, m->opt.timestep, 1e6 * bare_cpu_s[k] / bare_steps,
                  1e6 * bare_wall_s[k] / bare_steps, bare_steps * m->opt.timestep / bare_cpu_s[k]);
    }
    std::printf("simulation model vs chains: %.2fx faster per step (same slices)\n", bare_cpu_s[0] / bare_cpu_s[1]);
    const double bare_us = 1e6 * bare_cpu_s[chain ? 0 : 1] / bare_steps;
    if (chain) std::printf("goal figures below on the CHAINS (--chain-model)\n");
    {
      host_sim::RobotModel before(robot, model_options(robot, true));
      profile("chains (kChain, broad phase, visual geoms; --chain-model)", before, 5000);
      host_sim::RobotModel after(robot, model_options(robot, false));
      profile("simulation default (kSlides, foot-floor pairs, no visual geoms)", after, 5000);
    }
    if (profile_only) return 0;

    const tables::TableSet& builtin = tables::builtin_table_set();
    const std::string crawl = host_sim::default_gait_name(builtin);
    if (crawl.empty()) {
      // Speed only: the step-in-place TEST FIXTURE (no goal figures without generated gaits).
      test::StepInPlaceFixture fixture(kin);
      host_sim::ScenarioConfig sc;
      sc.gait = "step_in_place";
      sc.cycles = cycles;
      std::printf("no crawl gait compiled in: benchmarking the step-in-place TEST FIXTURE\n");
      return run(robot, fixture.set, sc, bare_us, chain).completed ? 0 : 1;
    }
    bool ok = true;
    // Walking goals: crawl >= 95% of the step per cycle at 20 s (and still stable at 10 s), spin
    // >= 80% of the rotation per cycle, foot-space error <= 5 mm, no fall, >= 4x real time.
    // The third run: 20 s again at twice the time step (speed vs the same figures).
    struct Case {
      double period_s, timestep_s;
    };
    for (const Case& k : {Case{20.0, 1e-4}, Case{10.0, 1e-4}, Case{20.0, 2e-4}}) {
      const double period_s = k.period_s, timestep_s = k.timestep_s;
      const bool replay = timestep_s == 1e-4;
      host_sim::ScenarioConfig sc;
      sc.gait = crawl;
      sc.cycles = cycles;
      sc.period_s = period_s;
      const host_sim::Summary s = run(robot, builtin, sc, bare_us, chain, timestep_s, replay);
      ok = ok && s.completed;
      const double step_m = std::hypot(s.commanded_step_m[0], s.commanded_step_m[1]);
      double worst = 1e9;
      for (const host_sim::CycleFigures& c : s.cycles) {
        worst = std::min(worst, (c.dx_m * s.commanded_step_m[0] + c.dy_m * s.commanded_step_m[1]) / (step_m * step_m));
      }
      std::printf("  goal crawl >= 95%% of the step per cycle at %g s (time step %g s): worst cycle %.0f%% -> %s; falls %d "
                  "(goal 0); foot-space error %.2f mm (goal <= 5) -> %s\n",
                  period_s, timestep_s, 100 * worst, worst >= 0.95 ? "met" : "NOT met", s.falls, 1e3 * s.max_foot_space_error_m,
                  s.max_foot_space_error_m <= 5e-3 ? "met" : "NOT met");
    }
    for (std::size_t i = 0; i < builtin.gait_count; ++i) {
      const tables::GaitTable& g = *builtin.gaits[i];
      if (g.rotation_rad == 0.0) continue;
      const double step_m = std::hypot(g.step_m[0], g.step_m[1]);
      host_sim::ScenarioConfig sc;
      sc.gait = g.name;
      const bool arc = step_m > 0.02;  // a turning crawl; a spin turns on the spot
      sc.cycles = arc ? cycles : spin_cycles;
      const host_sim::Summary s = run(robot, builtin, sc, bare_us, chain, 1e-4, true);
      ok = ok && s.completed;
      if (arc) {
        // Achieved over the whole cycles against the table's step and turn per cycle.
        double along_m = 0.0, turn_rad = 0.0;
        for (const host_sim::CycleFigures& c : s.cycles) {
          along_m += (c.dx_m * g.step_m[0] + c.dy_m * g.step_m[1]) / step_m;
          turn_rad += c.dyaw_rad;
        }
        const double n = s.cycles.empty() ? 1.0 : static_cast<double>(s.cycles.size());
        const double progress = along_m / (n * step_m), turn = turn_rad / (n * g.rotation_rad);
        const auto within = [](double f) { return f >= 0.8 && f <= 1.2; };
        std::printf("  goal arc %s (%zu cycles): progress %.0f%% and turn %.0f%% of the table's %.1f mm and %+.1f deg per "
                    "cycle, each 80-120%% -> %s\n",
                    g.name, s.cycles.size(), 100 * progress, 100 * turn, 1e3 * step_m,
                    g.rotation_rad * 180 / 3.14159265358979323846, within(progress) && within(turn) ? "met" : "NOT met");
        continue;
      }
      double worst = 1e9, best = -1e9, sum = 0.0;
      std::string each;
      for (const host_sim::CycleFigures& c : s.cycles) {
        const double f = c.dyaw_rad / g.rotation_rad;
        worst = std::min(worst, f);
        best = std::max(best, f);
        sum += f;
        each += (each.empty() ? "" : " ") + std::to_string(static_cast<int>(std::lround(100 * f)));
      }
      const double mean = s.cycles.empty() ? 0.0 : sum / s.cycles.size();
      std::printf("  spin %s, %zu cycles, %% of the table's rotation (%+.1f deg) per cycle: %s\n", g.name, s.cycles.size(),
                  g.rotation_rad * 180 / 3.14159265358979323846, each.c_str());
      std::printf("  goal spin >= 80%% per cycle: worst cycle %.1f%% -> %s (best %.1f%%, mean over the cycles %.1f%%)\n",
                  100 * worst, worst >= 0.8 ? "met" : "NOT met", 100 * best, 100 * mean);
    }
    std::printf("\nreal-time factor of the full simulation at 1e-4 s, worst run: %.2fx on one core (CPU time); goal >= "
                "%.0fx -> %s\n",
                g_worst_rtf, host_sim::kRealTimeGoal, g_worst_rtf >= host_sim::kRealTimeGoal ? "met" : "NOT met");
    std::printf("physics floor: the same runs' mj_steps alone, worst run: %.2fx on one core (no code of ours can make the "
                "full simulation faster than its physics)\n",
                g_worst_floor_rtf);
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_sim: %s\n", e.what());
    return 1;
  }
}
