// Interactive GLFW window on a running simulation (crawl6-sim --view): MuJoCo's renderer, camera tracking the base.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "host_sim/mujoco_model.h"
#include "host_sim/simulation.h"

namespace crawl6::host_sim {

// True when the environment names a display (DISPLAY for X11, WAYLAND_DISPLAY for Wayland).
bool display_named();

struct ViewerOptions {
  std::string title;       // window title prefix, e.g. "crawl6-sim: gait crawl"; simulated time is appended
  int width_px = 1280;
  int height_px = 800;
  // Scripted close (tests): act as if the user closed the window at the first sample at or after
  // this simulated time, and at once in hold_until_closed(). < 0: never.
  double close_at_s = -1.0;
};

// The window reads the simulation's mjData (through a private copy) and never writes it, so a
// viewed run gives the same samples as an unviewed one. Mouse as in MuJoCo's simulate: left drag
// rotates, right drag pans (shift: horizontal plane for both), scroll or middle drag zooms. Keys:
// Space pauses and resumes, Esc (or closing the window) ends the run.
class Viewer {
 public:
  // Opens the window and MuJoCo's render context for robot's model. Throws std::runtime_error with
  // GLFW's own error text when glfwInit or the window fails (no display, no GLX).
  Viewer(const RobotModel& robot, ViewerOptions options);
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  // Per sample (Simulation::set_on_sample): handles input, redraws at most ~60 times per wall
  // second, and paces the run to the wall clock (1 s simulated per 1 s real, not counting pauses);
  // blocks while paused. False once the window was closed (the caller ends the run).
  bool on_sample(const RobotModel& robot, const Sample& sample);
  // After the run: shows the last state ("finished" in the title) until the window is closed.
  void hold_until_closed(const RobotModel& robot);
  bool closed() const;
  // As the user pressing a key (GLFW_KEY_SPACE, GLFW_KEY_ESCAPE), for tests: the window's own handler.
  void press_key(int glfw_key);
  // As the user closing the window; callable from any thread (GLFW allows both calls there).
  void request_close();

  // Draws the robot's present state into the back buffer (no swap), camera tracking the base.
  void draw(const RobotModel& robot, const Sample* sample);
  // The back buffer as RGB rows, bottom row first (glReadPixels through mjr_readPixels).
  std::vector<unsigned char> read_rgb(int* width_px, int* height_px);
  // MuJoCo's visualisation options of the window (tests hide static bodies with mjVIS_STATIC).
  mjvOption& option();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crawl6::host_sim
