// crawl6-sim: the daemon's real-time core walks a simulated robot (MuJoCo), lockstep and
// deterministic. With no arguments (`make sim`): walk the default crawl gait 3 cycles from the
// home pose, print the summary, write CSV + plots.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "firmware/builtin_tables.h"
#include "host_sim/output.h"
#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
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

int run(int argc, char** argv) {
  CLI::App app{"crawl6-sim: the crawl6d real-time core walking a MuJoCo robot (lockstep, deterministic)", "crawl6-sim"};
  std::string robot_path = default_robot_path();
  std::string gait_name;
  std::int64_t cycles = 3;
  double period_s = 0.0;
  double friction = 0.3;
  double timestep_s = 1e-4;
  std::vector<std::string> offsets;
  bool from_home = true;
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
  std::uint64_t seed = 1;
  double estop_at_s = -1, i2c_fault_at_s = -1, stop_at_s = -1;
  std::string frames_dir;
  int frame_every_ticks = 5;
  bool video = false, view = false;

  app.add_option("--robot", robot_path, "robot description JSON")->capture_default_str()->check(CLI::ExistingFile);
  app.add_option("--gait", gait_name, "gait to walk (default: the compiled-in crawl gait; see --list)");
  app.add_option("--cycles", cycles, "gait cycles to walk")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--period", period_s, "cycle time in s (default: the gait's own)")->check(CLI::Range(0.1, 600.0));
  app.add_option("--friction", friction, "foot-floor sliding friction")->capture_default_str()->check(CLI::Range(0.01, 3.0));
  app.add_option("--timestep", timestep_s, "physics time step in s (must divide the 20 ms tick)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 2e-3));
  app.add_option("--servo-offset", offsets, "SERVO=DEG: servo-side horn offset (miscalibration), repeatable");
  app.add_flag("--from-home,!--no-from-home", from_home,
               "start standing at the home pose and enter the gait through its entry sequence (the only start "
               "the daemon has)");
  app.add_option("--out", out_dir, "output directory (CSV, summary, plots)")->capture_default_str();
  app.add_flag("--realtime", realtime, "pace the simulation to the wall clock (results are identical)");
  app.add_flag("--no-plots", no_plots, "skip the gnuplot PNGs");
  app.add_flag("--stand", stand_only, "stand scenario (no gait) even when a crawl gait is compiled in");
  app.add_option("--stand-time", stand_s, "stand scenario: seconds to hold")->capture_default_str()->check(CLI::Range(0.1, 600.0));
  app.add_option("--pulse-noise", noise_us, "servo pulse jitter, standard deviation in us")->check(CLI::Range(0.0, 100.0));
  app.add_option("--servo-lag", servo_lag_ms,
                 "servo response time constant in ms (first-order lag to each new setpoint; 0 = every setpoint "
                 "change is a full-torque jump)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 200.0));
  app.add_option("--deadband", deadband_deg,
                 "the servos' dead zone in deg (crawl6d's motion.deadband_deg is set to match; 0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  app.add_option("--seed", seed, "seed of the pulse jitter")->capture_default_str();
  app.add_option("--estop-at", estop_at_s, "press the e-stop at this simulated time (s)")->check(CLI::Range(0.0, 1e5));
  app.add_option("--i2c-fault-at", i2c_fault_at_s, "every I2C transfer NACKs from this simulated time (s)")
      ->check(CLI::Range(0.0, 1e5));
  app.add_option("--stop-at", stop_at_s, "send `stop` at this simulated time (s)")->check(CLI::Range(0.0, 1e5));
  app.add_option("--cone", cone,
                 "friction cone of the foot-floor contacts: elliptic (mu in every direction) or pyramidal (MuJoCo's "
                 "default: mu along two world axes, mu/sqrt(2) between them; ~20% faster)")
      ->capture_default_str()
      ->check(CLI::IsMember({"elliptic", "pyramidal"}));
  app.add_flag("--chain-model", chain_model,
               "rods on the full passive-joint chains (MjcfOptions kChain, the broad-phase collision) instead of "
               "the exact translating-rod model (the model before; ~1.4x slower per step)");
  app.add_flag("--list", list, "list the compiled-in gaits and exit");
  app.add_option("--frames", frames_dir, "render top and side views to DIR/top_NNNNN.png, DIR/side_NNNNN.png");
  app.add_option("--frame-every", frame_every_ticks, "--frames: one frame every N ticks (5 = 10 frames/s)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_flag("--video", video, "assemble the --frames into DIR/top.mp4 and DIR/side.mp4 with ffmpeg");
  app.add_flag("--view", view,
               "interactive MuJoCo window on the run (needs a display and a build with GLFW), paced to the wall "
               "clock; camera follows the robot: left drag rotates, right drag pans, scroll zooms; Space pauses, "
               "Esc or closing the window ends the run early (outputs still written, the summary says so)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  // --view: checked before anything runs. CRAWL6_SIM_VIEW_CLOSE_AT (simulated s) closes the
  // window as a user would (the tests' scripted close).
#ifdef CRAWL6_SIM_VIEW
  double view_close_at_s = -1.0;
#endif
  if (view) {
#ifndef CRAWL6_SIM_VIEW
    std::fprintf(stderr,
                 "crawl6-sim: --view is not available in this build: it was built without GLFW (install "
                 "libglfw3-dev and reconfigure); use --frames DIR [--video] for pictures and an MP4\n");
    return 2;
#else
    if (!host_sim::display_named()) {
      std::fprintf(stderr,
                   "crawl6-sim: --view needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); for headless "
                   "runs use --frames DIR [--video]\n");
      return 2;
    }
    if (!frames_dir.empty()) {
      std::fprintf(stderr, "crawl6-sim: --view and --frames cannot be combined (one OpenGL context each); pick one\n");
      return 2;
    }
    if (const char* env = std::getenv("CRAWL6_SIM_VIEW_CLOSE_AT")) {
      char* end = nullptr;
      view_close_at_s = std::strtod(env, &end);
      if (end == env || *end != '\0' || !(view_close_at_s >= 0)) {
        std::fprintf(stderr, "crawl6-sim: CRAWL6_SIM_VIEW_CLOSE_AT='%s': expected simulated seconds >= 0\n", env);
        return 2;
      }
    }
#endif
  }
#ifndef CRAWL6_SIM_FRAMES
  if (!frames_dir.empty() || video) {
    std::fprintf(stderr, "crawl6-sim: --frames/--video are not available in this build (no EGL or zlib found)\n");
    return 2;
  }
#endif
  if (video && frames_dir.empty()) {
    std::fprintf(stderr, "crawl6-sim: --video needs --frames DIR\n");
    return 2;
  }
  if (video && std::system("command -v ffmpeg > /dev/null 2>&1") != 0) {
    std::fprintf(stderr,
                 "crawl6-sim: --video is not available on this host: ffmpeg is not installed (apt-get install "
                 "ffmpeg); --frames alone writes the PNGs\n");
    return 2;
  }
  if (!from_home) {
    std::fprintf(stderr,
                 "crawl6-sim: --no-from-home is not supported: crawl6d enters every gait from the stand pose through "
                 "the gait's entry sequence, so the simulation does too\n");
    return 2;
  }

  const tables::TableSet& set = tables::builtin_table_set();
  if (list) {
    list_gaits(set);
    return 0;
  }

  const gait::RobotDescription robot = gait::load_robot_description(robot_path);
  host_sim::SimulationConfig config = host_sim::default_simulation_config(robot);
  config.mjcf.timestep_s = timestep_s;
  config.mjcf.floor_friction = friction;
  config.mjcf.visual_geoms = !frames_dir.empty() || view;  // only the pictures need them
  config.mjcf.cone = cone == "pyramidal" ? gait::mjcf::FrictionCone::kPyramidal : gait::mjcf::FrictionCone::kElliptic;
  if (chain_model) {
    config.mjcf.rod_mount = gait::mjcf::RodMount::kChain;
    config.mjcf.explicit_contact_pairs = false;
  }
  config.realtime = realtime && !view;  // the viewer paces itself (pauses must not be caught up)
  config.servos.pulse_noise_us = noise_us;
  config.servos.seed = seed;
  config.servos.response_time_s = servo_lag_ms * 1e-3;
  config.servos.deadband_rad = units::rad_from_deg(deadband_deg);
  config.core.deadband.deadband_rad = units::rad_from_deg(deadband_deg);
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
      return 2;
    }
    if (servo < 1 || servo > gait::kServoCount || !(std::abs(deg) <= 20.0)) {
      std::fprintf(stderr, "crawl6-sim: --servo-offset '%s': servo must be 1..6 and DEG within [-20, 20]\n", o.c_str());
      return 2;
    }
    config.servos.servos[servo - 1].offset_rad = units::rad_from_deg(deg);
  }

  host_sim::ScenarioConfig sc;
  sc.cycles = cycles;
  sc.period_s = period_s;
  sc.stand_s = stand_s;
  sc.estop_at_s = estop_at_s;
  sc.i2c_fault_at_s = i2c_fault_at_s;
  sc.stop_at_s = stop_at_s;
  if (!stand_only) {
    if (gait_name.empty()) {
      sc.gait = host_sim::default_gait_name(set);
      if (sc.gait.empty()) {
        std::printf(
            "crawl6-sim: NOTE: no crawl gait is compiled into this build (table set has %zu gaits): running the "
            "STAND scenario instead. Generate gait tables (tools/gait) and rebuild to walk.\n\n",
            set.gait_count);
      }
    } else {
      if (tables::find_gait(set, gait_name.c_str()) < 0) {
        std::fprintf(stderr, "crawl6-sim: --gait '%s' is not compiled in\n", gait_name.c_str());
        list_gaits(set);
        return 2;
      }
      sc.gait = gait_name;
    }
  }

  host_sim::MujocoErrorScope mujoco_errors;
  host_sim::Simulation sim(config, set);
  std::printf("crawl6-sim: robot %s (%s), %s\n", robot.name.c_str(), robot.content_hash.c_str(),
              sc.gait.empty() ? "stand scenario" : ("gait " + sc.gait).c_str());
  std::fflush(stdout);
#ifdef CRAWL6_SIM_FRAMES
  std::unique_ptr<host_sim::FrameRenderer> renderer;
  int frames = 0;
  if (!frames_dir.empty()) {
    host_sim::make_directories(frames_dir);
    renderer = std::make_unique<host_sim::FrameRenderer>(sim.robot());
    sim.set_on_sample([&](const host_sim::Sample& s) {
      if (s.tick % frame_every_ticks == 0) renderer->render(sim.robot(), frames_dir, frames++);
    });
  }
#endif
#ifdef CRAWL6_SIM_VIEW
  std::unique_ptr<host_sim::Viewer> viewer;
  if (view) {
    host_sim::ViewerOptions vo;
    vo.title = "crawl6-sim: " + (sc.gait.empty() ? std::string("stand") : "gait " + sc.gait);
    vo.close_at_s = view_close_at_s;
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
  host_sim::Summary summary = host_sim::run_scenario(sim, sc);
  if (sim.stop_requested() && !summary.completed) {
    char why[96];
    std::snprintf(why, sizeof why, "run cut short by the viewer: window closed at t = %.2f s", sim.time_s());
    summary.problems.push_back(why);
  }

  host_sim::make_directories(out_dir);
  host_sim::write_csv(sim, out_dir + "/sim.csv");
  host_sim::write_summary(summary, out_dir + "/summary.txt");
  std::printf("%s", host_sim::format_summary(summary, true).c_str());
  if (!host_sim::MujocoErrorScope::warnings().empty()) {
    std::printf("MuJoCo warnings:\n%s", host_sim::MujocoErrorScope::warnings().c_str());
  }
  std::printf("outputs:  %s/sim.csv, %s/summary.txt\n", out_dir.c_str(), out_dir.c_str());
  if (!no_plots) {
    std::string why;
    const std::vector<std::string> pngs = host_sim::write_plots(out_dir, &why);
    if (pngs.empty()) {
      std::printf("plots:    not written: %s\n", why.c_str());
    } else {
      std::printf("plots:   ");
      for (const std::string& p : pngs) std::printf(" %s", p.c_str());
      std::printf("\n");
    }
  }
#ifdef CRAWL6_SIM_FRAMES
  if (renderer) {
    std::printf("frames:   %d top + %d side views in %s\n", frames, frames, frames_dir.c_str());
    if (video) {
      const double fps = config.loop_rate_hz / frame_every_ticks;
      for (const char* view_name : {"top", "side"}) {
        const std::string cmd = "ffmpeg -loglevel error -y -framerate " + std::to_string(fps) + " -i '" + frames_dir +
                                "/" + view_name + "_%05d.png' -pix_fmt yuv420p '" + frames_dir + "/" + view_name + ".mp4'";
        if (std::system(cmd.c_str()) != 0) {
          std::fprintf(stderr, "crawl6-sim: ffmpeg failed: %s\n", cmd.c_str());
          return 1;
        }
        std::printf("video:    %s/%s.mp4\n", frames_dir.c_str(), view_name);
      }
    }
  }
#endif
#ifdef CRAWL6_SIM_VIEW
  if (viewer && !viewer->closed()) {
    if (view_close_at_s < 0) std::printf("viewer:   the run ended; close the window (Esc) to exit\n");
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
