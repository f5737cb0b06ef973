// crawl6-sim: the daemon's real-time core walks a simulated robot (MuJoCo), lockstep and
// deterministic. With no arguments (`make sim`): walk the default crawl gait 3 cycles from the
// home pose, print the summary, write CSV + plots.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "firmware/command_handler.h"
#include "firmware/config.h"
#include "firmware/core_config.h"
#include "host_sim/drive_script.h"
#include "host_sim/output.h"
#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
#include "host_sim/switch_matrix.h"
#include "tables/builtin_tables.h"
#ifdef CRAWL6_SIM_FRAMES
#include "host_sim/render.h"
#endif
#ifdef CRAWL6_SIM_VIEW
#include "host_sim/viewer.h"
#endif
#include "units/units.h"

namespace {

using namespace crawl6;

std::string default_robot_path() {
  const char* env = std::getenv("CRAWL6_SOURCE_DIR");
  return std::string(env ? env : CRAWL6_SOURCE_DIR_DEFAULT) + "/gait/robots/reference.json";
}

void list_gaits(const tables::TableSet& set) {
  std::printf("compiled-in gaits (robot %s):\n", set.robot_hash);
  if (set.gait_count == 0) std::printf("  none (stand-only table set)\n");
  for (std::size_t i = 0; i < set.gait_count; ++i) {
    const tables::GaitTable& g = *set.gaits[i];
    std::printf("  %-20s period %g s [%g, %g], step (%g, %g) m, rotation %g deg: %s\n", g.name, g.default_period_s,
                g.min_period_s, g.max_period_s, g.step_m[0], g.step_m[1], units::deg_from_rad(g.rotation_rad), g.description);
  }
}

// Every command-line option, with its default.
struct SimArgs {
  std::string robot_path = default_robot_path();
  std::string gait_name;
  std::int64_t cycles = 3;
  double period_s = 0.0;
  double friction = 0.3;
  double timestep_s = 1e-4;
  std::vector<std::string> offsets;
  std::string out_dir = "build/sim-out";
  bool realtime = false;
  bool no_plots = false;
  bool stand_only = false;
  bool list = false;
  bool chain_model = false;
  std::string cone = "elliptic";
  double stand_s = 5.0;
  double noise_us = 0.0;
  double servo_lag_ms = 20.0;
  double deadband_deg = 0.5;
  std::string deadband_steps = "independent";
  double pwm_freq_hz = 50.0;
  double loop_rate_hz = 50.0;
  std::uint64_t seed = 1;
  double estop_at_s = -1, i2c_fault_at_s = -1, stop_at_s = -1;
  std::string frames_dir;
  int frame_every_ticks = 5;
  bool video = false, view = false;
  // Not an option: CRAWL6_SIM_VIEW_CLOSE_AT (simulated s) closes the --view window as a user
  // would (the tests' scripted close); < 0 = never.
  double view_close_at_s = -1.0;
  std::string script_path;        // --script: timed drive commands instead of the scenario
  double heading_trim_deg = 0.0;  // --heading-trim: the calibration's heading_trim_deg_per_cycle
  bool switch_matrix = false;     // --switch-matrix: time every switch and stop, no physics
  int phases = 40;
  std::string csv_path;
  std::string switch_command = "walk";
  bool no_rewind = false;
  bool no_hurry = false;
};

void add_options(CLI::App& app, SimArgs& a) {
  app.add_option("--robot", a.robot_path, "robot description JSON")->capture_default_str()->check(CLI::ExistingFile);
  app.add_option("--gait", a.gait_name, "gait to walk (default: the compiled-in crawl gait; see --list)");
  app.add_option("--cycles", a.cycles, "gait cycles to walk")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--period", a.period_s, "cycle time in s (default: the gait's own)")->check(CLI::Range(0.1, 600.0));
  app.add_option("--friction", a.friction, "foot-floor sliding friction")->capture_default_str()->check(CLI::Range(0.01, 3.0));
  app.add_option("--timestep", a.timestep_s, "physics time step in s (must divide the 20 ms tick)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 2e-3));
  app.add_option("--servo-offset", a.offsets, "SERVO=DEG: servo-side horn offset (miscalibration), repeatable");
  app.add_option("--out", a.out_dir, "output directory (CSV, summary, plots)")->capture_default_str();
  app.add_flag("--realtime", a.realtime, "pace the simulation to the wall clock (results are identical)");
  app.add_flag("--no-plots", a.no_plots, "skip the gnuplot PNGs");
  app.add_flag("--stand", a.stand_only, "stand scenario (no gait) even when a crawl gait is compiled in");
  app.add_option("--stand-time", a.stand_s, "stand scenario: seconds to hold")->capture_default_str()->check(CLI::Range(0.1, 600.0));
  app.add_option("--pulse-noise", a.noise_us, "servo pulse jitter, standard deviation in us")->check(CLI::Range(0.0, 100.0));
  app.add_option("--servo-lag", a.servo_lag_ms,
                 "servo response time constant in ms (first-order lag to each new setpoint; 0 = every setpoint "
                 "change is a full-torque jump)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 200.0));
  app.add_option("--deadband", a.deadband_deg,
                 "the servos' dead zone in deg (crawl6d's motion.deadband_deg is set to match; 0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  app.add_option("--deadband-steps", a.deadband_steps,
                 "crawl6d's motion.deadband_steps: independent (each servo its own staircase) or synchronous (the "
                 "servos step in the same ticks; firmware/deadband.h)")
      ->capture_default_str()
      ->check(CLI::IsMember({"independent", "synchronous"}));
  app.add_option("--pwm-freq", a.pwm_freq_hz,
                 "crawl6d's pwm.freq_hz: the servo frame rate (finer PWM counts above 50 Hz; only for servos rated for it)")
      ->capture_default_str()
      ->check(CLI::Range(24.0, 333.0));
  app.add_option("--loop-rate", a.loop_rate_hz,
                 "crawl6d's loop.rate_hz: control ticks per second (the slew limit stays the same in rad/s)")
      ->capture_default_str()
      ->check(CLI::Range(10.0, 200.0));
  app.add_option("--seed", a.seed, "seed of the pulse jitter")->capture_default_str();
  app.add_option("--estop-at", a.estop_at_s, "press the e-stop at this simulated time (s)")->check(CLI::Range(0.0, 1e5));
  app.add_option("--i2c-fault-at", a.i2c_fault_at_s, "every I2C transfer NACKs from this simulated time (s)")
      ->check(CLI::Range(0.0, 1e5));
  app.add_option("--stop-at", a.stop_at_s, "send `stop` at this simulated time (s)")->check(CLI::Range(0.0, 1e5));
  app.add_option("--cone", a.cone,
                 "friction cone of the foot-floor contacts: elliptic (mu in every direction) or pyramidal (MuJoCo's "
                 "default: mu along two world axes, mu/sqrt(2) between them; ~20% faster)")
      ->capture_default_str()
      ->check(CLI::IsMember({"elliptic", "pyramidal"}));
  app.add_flag("--chain-model", a.chain_model,
               "rods on the full passive-joint chains (MjcfOptions kChain, the broad-phase collision) instead of "
               "the exact translating-rod model (the model before; ~1.4x slower per step)");
  app.add_flag("--list", a.list, "list the compiled-in gaits and exit");
  app.add_option("--script", a.script_path,
                 "run timed drive commands from FILE instead of the scenario (lines `[at T] COMMAND [for N cycles | for "
                 "S s]`, `repeat N` ... `end`; see host_sim/README.md); prints per-line progress and turn vs "
                 "commanded and the closure error, plots the path to script_path.png")
      ->check(CLI::ExistingFile);
  app.add_option("--heading-trim", a.heading_trim_deg,
                 "--script: the calibration's heading_trim_deg_per_cycle (deg per cycle, anticlockwise +)")
      ->check(CLI::Range(-30.0, 30.0));
  app.add_flag("--switch-matrix", a.switch_matrix,
               "no physics: the daemon's Controller on the compiled-in tables at 20 ms ticks times every gait "
               "switch (stand and each gait to each other gait, from --phases command phases of a cycle: seconds "
               "to the new gait's first cycle tick) and every stop (seconds to standing); prints the matrix");
  app.add_option("--phases", a.phases, "--switch-matrix: command phases per cycle, evenly spaced from phase 0")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--csv", a.csv_path, "--switch-matrix: also write every timed run to FILE (one line a run)");
  app.add_option("--switch-command", a.switch_command,
                 "--switch-matrix: command the new gait with walk, or with drive (renewed every half deadman, as a "
                 "client keeping it alive; a stop is then drive 0 0)")
      ->capture_default_str()
      ->check(CLI::IsMember({"walk", "drive"}));
  app.add_flag("--no-rewind", a.no_rewind,
               "--switch-matrix: the controller never rewinds to the transition point just passed (only the ones "
               "ahead), for comparison");
  app.add_flag("--no-hurry", a.no_hurry,
               "--switch-matrix: the controller walks on to the transition point ahead at the gait's period instead "
               "of hurrying there at the rewind's pace when that is sooner, for comparison");
  app.add_option("--frames", a.frames_dir, "render top and side views to DIR/top_NNNNN.png, DIR/side_NNNNN.png");
  app.add_option("--frame-every", a.frame_every_ticks, "--frames: one frame every N ticks (5 = 10 frames/s)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_flag("--video", a.video, "assemble the --frames into DIR/top.mp4 and DIR/side.mp4 with ffmpeg");
  app.add_flag("--view", a.view,
               "interactive MuJoCo window on the run (needs a display and a build with GLFW), paced to the wall "
               "clock; camera follows the robot: left drag rotates, right drag pans, scroll zooms; Space pauses, "
               "Esc or closing the window ends the run early (outputs still written, the summary says so)");
}

// --view, --frames and --video against this build and host, checked before anything
// runs; reads CRAWL6_SIM_VIEW_CLOSE_AT into a->view_close_at_s. False after printing why.
bool output_options_usable(SimArgs* a) {
  if (a->view) {
#ifndef CRAWL6_SIM_VIEW
    std::fprintf(stderr,
                 "crawl6-sim: --view is not available in this build: it was built without GLFW (install "
                 "libglfw3-dev and reconfigure); use --frames DIR [--video] for pictures and an MP4\n");
    return false;
#else
    if (!host_sim::display_named()) {
      std::fprintf(stderr,
                   "crawl6-sim: --view needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); for headless "
                   "runs use --frames DIR [--video]\n");
      return false;
    }
    if (!a->frames_dir.empty()) {
      std::fprintf(stderr, "crawl6-sim: --view and --frames cannot be combined (one OpenGL context each); pick one\n");
      return false;
    }
    if (const char* env = std::getenv("CRAWL6_SIM_VIEW_CLOSE_AT")) {
      char* end = nullptr;
      a->view_close_at_s = std::strtod(env, &end);
      if (end == env || *end != '\0' || !(a->view_close_at_s >= 0)) {
        std::fprintf(stderr, "crawl6-sim: CRAWL6_SIM_VIEW_CLOSE_AT='%s': expected simulated seconds >= 0\n", env);
        return false;
      }
    }
#endif
  }
#ifndef CRAWL6_SIM_FRAMES
  if (!a->frames_dir.empty() || a->video) {
    std::fprintf(stderr, "crawl6-sim: --frames/--video are not available in this build (no EGL or zlib found)\n");
    return false;
  }
#endif
  if (a->video && a->frames_dir.empty()) {
    std::fprintf(stderr, "crawl6-sim: --video needs --frames DIR\n");
    return false;
  }
  if (a->video && std::system("command -v ffmpeg > /dev/null 2>&1") != 0) {
    std::fprintf(stderr,
                 "crawl6-sim: --video is not available on this host: ffmpeg is not installed (apt-get install "
                 "ffmpeg); --frames alone writes the PNGs\n");
    return false;
  }
  return true;
}

// The model, servo and deadband options on the description's defaults.
host_sim::SimulationConfig simulation_config(const SimArgs& a, const gait::RobotDescription& robot) {
  host_sim::SimulationConfig config = host_sim::default_simulation_config(robot);
  config.mjcf.timestep_s = a.timestep_s;
  config.mjcf.floor_friction = a.friction;
  config.mjcf.visual_geoms = !a.frames_dir.empty() || a.view;  // only the pictures need them
  config.mjcf.cone = a.cone == "pyramidal" ? gait::mjcf::FrictionCone::kPyramidal : gait::mjcf::FrictionCone::kElliptic;
  if (a.chain_model) {
    config.mjcf.rod_mount = gait::mjcf::RodMount::kChain;
    config.mjcf.explicit_contact_pairs = false;
  }
  config.realtime = a.realtime && !a.view;  // the viewer paces itself (pauses must not be caught up)
  config.servos.pulse_noise_us = a.noise_us;
  config.servos.seed = a.seed;
  config.servos.response_time_s = a.servo_lag_ms * 1e-3;
  config.servos.deadband_rad = units::rad_from_deg(a.deadband_deg);
  config.core.deadband.deadband_rad = units::rad_from_deg(a.deadband_deg);
  config.pwm_freq_hz = a.pwm_freq_hz;
  config.loop_rate_hz = a.loop_rate_hz;
  config.core.deadband.steps =
      a.deadband_steps == "synchronous" ? firmware::DeadbandSteps::synchronous : firmware::DeadbandSteps::independent;
  return config;
}

// --servo-offset SERVO=DEG, each into its servo's horn offset. False after printing which is wrong.
bool apply_servo_offsets(const std::vector<std::string>& offsets, host_sim::SimulationConfig* config) {
  for (const std::string& o : offsets) {
    const std::size_t eq = o.find('=');
    int servo = 0;
    double deg = 0;
    std::size_t used = 0;
    try {
      if (eq == std::string::npos) throw std::invalid_argument("no =");
      servo = std::stoi(o.substr(0, eq), &used);
      if (used != eq) throw std::invalid_argument("servo");
      deg = std::stod(o.substr(eq + 1), &used);
      if (used != o.size() - eq - 1) throw std::invalid_argument("deg");
    } catch (const std::exception&) {
      std::fprintf(stderr, "crawl6-sim: --servo-offset '%s': expected SERVO=DEG, e.g. 3=1.5\n", o.c_str());
      return false;
    }
    if (servo < 1 || servo > gait::kServoCount || !(std::abs(deg) <= 20.0)) {
      std::fprintf(stderr, "crawl6-sim: --servo-offset '%s': servo must be 1..6 and DEG within [-20, 20]\n", o.c_str());
      return false;
    }
    config->servos.servos[servo - 1].offset_rad = units::rad_from_deg(deg);
  }
  return true;
}

// Timing of the scenario and the gait it walks: --gait, else the default crawl gait, else (none
// compiled in, or --stand) standing. False after printing why when --gait is not compiled in.
bool scenario_config(const SimArgs& a, const tables::TableSet& set, host_sim::ScenarioConfig* sc) {
  sc->cycles = a.cycles;
  sc->period_s = a.period_s;
  sc->stand_s = a.stand_s;
  sc->estop_at_s = a.estop_at_s;
  sc->i2c_fault_at_s = a.i2c_fault_at_s;
  sc->stop_at_s = a.stop_at_s;
  if (a.stand_only) return true;
  if (a.gait_name.empty()) {
    sc->gait = host_sim::default_gait_name(set);
    if (sc->gait.empty()) {
      std::printf(
          "crawl6-sim: NOTE: no crawl gait is compiled into this build (table set has %zu gaits): running the "
          "STAND scenario instead. Generate gait tables (tools/gait) and rebuild to walk.\n\n",
          set.gait_count);
    }
    return true;
  }
  if (tables::find_gait(set, a.gait_name.c_str()) < 0) {
    std::fprintf(stderr, "crawl6-sim: --gait '%s' is not compiled in\n", a.gait_name.c_str());
    list_gaits(set);
    return false;
  }
  sc->gait = a.gait_name;
  return true;
}

// sim.csv, summary.txt and the plots in --out; the summary and where everything went on stdout.
void write_outputs(const SimArgs& a, const host_sim::Simulation& sim, const host_sim::Summary& summary) {
  host_sim::make_directories(a.out_dir);
  host_sim::write_csv(sim, a.out_dir + "/sim.csv");
  host_sim::write_summary(summary, a.out_dir + "/summary.txt");
  std::printf("%s", host_sim::format_summary(summary, true).c_str());
  if (!host_sim::MujocoErrorScope::warnings().empty()) {
    std::printf("MuJoCo warnings:\n%s", host_sim::MujocoErrorScope::warnings().c_str());
  }
  std::printf("outputs:  %s/sim.csv, %s/summary.txt\n", a.out_dir.c_str(), a.out_dir.c_str());
  if (!a.no_plots) {
    std::string why;
    const std::vector<std::string> pngs = host_sim::write_plots(a.out_dir, &why);
    if (pngs.empty()) {
      std::printf("plots:    not written: %s\n", why.c_str());
    } else {
      std::printf("plots:   ");
      for (const std::string& p : pngs) std::printf(" %s", p.c_str());
      std::printf("\n");
    }
  }
}

#ifdef CRAWL6_SIM_FRAMES
// --video: the top and side frames of --frames into an MP4 each. False after printing the failed command.
bool assemble_videos(const SimArgs& a, double loop_rate_hz) {
  const double fps = loop_rate_hz / a.frame_every_ticks;
  for (const char* view_name : {"top", "side"}) {
    const std::string cmd = "ffmpeg -loglevel error -y -framerate " + std::to_string(fps) + " -i '" + a.frames_dir +
                            "/" + view_name + "_%05d.png' -pix_fmt yuv420p '" + a.frames_dir + "/" + view_name + ".mp4'";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "crawl6-sim: ffmpeg failed: %s\n", cmd.c_str());
      return false;
    }
    std::printf("video:    %s/%s.mp4\n", a.frames_dir.c_str(), view_name);
  }
  return true;
}
#endif

// --switch-matrix: the daemon's defaults (slew limit, deadman) and the tables' joint limits.
int run_switch_matrix(const SimArgs& a, const tables::TableSet& set) {
  if (set.gait_count == 0) {
    std::fprintf(stderr, "crawl6-sim: --switch-matrix: no gait is compiled into this build (stand-only table set)\n");
    return 2;
  }
  host_sim::SwitchMatrixOptions opt;
  opt.phases = a.phases;
  opt.drive = a.switch_command == "drive";
  opt.controller = firmware::core_config(firmware::DaemonConfig{}).controller;
  opt.controller.rewind = !a.no_rewind;
  opt.controller.hurry = !a.no_hurry;
  std::copy(set.limits.min_angle_rad, set.limits.min_angle_rad + tables::kJoints, opt.controller.min_angle_rad);
  std::copy(set.limits.max_angle_rad, set.limits.max_angle_rad + tables::kJoints, opt.controller.max_angle_rad);
  std::printf("crawl6-sim --switch-matrix: %zu gaits, %zu direct switches in the tables, %d command phases, %g ms "
              "ticks, default periods, command %s, max slew %.3f rad/s, rewind %s, hurry %s\n\n",
              set.gait_count, set.switch_count, opt.phases, opt.tick_s * 1e3, a.switch_command.c_str(),
              opt.controller.max_slew_rad_per_s, opt.controller.rewind ? "on" : "off",
              opt.controller.hurry ? "on" : "off");
  const host_sim::SwitchMatrix m = host_sim::compute_switch_matrix(set, opt);
  std::printf("%s", host_sim::format_switch_matrix(m, opt.phases).c_str());
  if (!a.csv_path.empty()) {
    host_sim::write_switch_matrix_csv(m, a.csv_path);
    std::printf("\ncsv: %s (%zu runs)\n", a.csv_path.c_str(), m.runs.size());
  }
  for (const host_sim::SwitchRun& r : m.runs) {
    if (!r.ok) return 1;
  }
  return 0;
}

// Parse, check, build the simulation, wire the pictures, run the scenario, write the outputs.
int run(int argc, char** argv) {
  CLI::App app{"crawl6-sim: the crawl6d real-time core walking a MuJoCo robot (lockstep, deterministic)", "crawl6-sim"};
  SimArgs a;
  add_options(app, a);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11's own codes (105 for a value out of range, ...) are not the documented 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!output_options_usable(&a)) return 2;

  const tables::TableSet& set = tables::builtin_table_set();
  if (a.list) {
    list_gaits(set);
    return 0;
  }
  if (a.switch_matrix) return run_switch_matrix(a, set);

  const gait::RobotDescription robot = gait::load_robot_description(a.robot_path);
  host_sim::SimulationConfig config = simulation_config(a, robot);
  if (!apply_servo_offsets(a.offsets, &config)) return 2;
  host_sim::ScenarioConfig sc;
  if (!scenario_config(a, set, &sc)) return 2;
  std::unique_ptr<host_sim::DriveScript> script;
  if (!a.script_path.empty()) {
    try {
      script = std::make_unique<host_sim::DriveScript>(
          host_sim::load_drive_script(a.script_path, firmware::table_limits(set)));
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "crawl6-sim: --script %s\n", e.what());
      return 2;
    }
  }

  host_sim::MujocoErrorScope mujoco_errors;
  host_sim::Simulation sim(config, set);
  std::printf("crawl6-sim: robot %s (%s), %s\n", robot.name.c_str(), robot.content_hash.c_str(),
              script ? ("script " + a.script_path).c_str() : sc.gait.empty() ? "stand scenario" : ("gait " + sc.gait).c_str());
  std::fflush(stdout);
#ifdef CRAWL6_SIM_FRAMES
  std::unique_ptr<host_sim::FrameRenderer> renderer;
  int frames = 0;
  if (!a.frames_dir.empty()) {
    host_sim::make_directories(a.frames_dir);
    renderer = std::make_unique<host_sim::FrameRenderer>(sim.robot());
    sim.set_on_sample([&](const host_sim::Sample& s) {
      if (s.tick % a.frame_every_ticks == 0) renderer->render(sim.robot(), a.frames_dir, frames++);
    });
  }
#endif
#ifdef CRAWL6_SIM_VIEW
  std::unique_ptr<host_sim::Viewer> viewer;
  if (a.view) {
    host_sim::ViewerOptions vo;
    vo.title = "crawl6-sim: " + (sc.gait.empty() ? std::string("stand") : "gait " + sc.gait);
    vo.close_at_s = a.view_close_at_s;
    try {
      viewer = std::make_unique<host_sim::Viewer>(sim.robot(), vo);
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "crawl6-sim: %s\n", e.what());
      return 2;
    }
    sim.set_on_sample([&](const host_sim::Sample& s) {
      if (!viewer->on_sample(sim.robot(), s)) sim.request_stop();
    });
  }
#endif
  if (script) return host_sim::run_script_and_report(sim, *script, a.heading_trim_deg, a.out_dir, !a.no_plots);
  host_sim::Summary summary = host_sim::run_scenario(sim, sc);
  if (sim.stop_requested() && !summary.completed) {
    char why[96];
    std::snprintf(why, sizeof why, "run cut short by the viewer: window closed at t = %.2f s", sim.time_s());
    summary.problems.push_back(why);
  }

  write_outputs(a, sim, summary);
#ifdef CRAWL6_SIM_FRAMES
  if (renderer) {
    std::printf("frames:   %d top + %d side views in %s\n", frames, frames, a.frames_dir.c_str());
    if (a.video && !assemble_videos(a, config.loop_rate_hz)) return 1;
  }
#endif
#ifdef CRAWL6_SIM_VIEW
  if (viewer && !viewer->closed()) {
    if (a.view_close_at_s < 0) std::printf("viewer:   the run ended; close the window (Esc) to exit\n");
    std::fflush(stdout);
    viewer->hold_until_closed(sim.robot());
  }
#endif
  return summary.completed && summary.falls == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crawl6-sim: %s\n", e.what());
    return 1;
  }
}
