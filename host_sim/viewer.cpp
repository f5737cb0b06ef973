// GLFW window, simulate-style mouse camera, pause and wall-clock pacing for crawl6-sim --view.
#include "host_sim/viewer.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include <GLFW/glfw3.h>

#include "firmware/controller.h"

namespace crawl6::host_sim {
namespace {

constexpr double kRedrawPeriodS = 1.0 / 60.0;  // at most ~60 redraws per wall second
// Behind the wall clock (a slow software renderer), redraw only this often so the run catches up.
constexpr double kBehindRedrawPeriodS = 0.25;
// Paused or finished without input the picture stands still: redraw rarely (an idle window on a
// software renderer would otherwise keep a core busy).
constexpr double kIdleRedrawPeriodS = 0.5;

// GLFW reports errors through a callback only: keep the last text for the exception.
std::string g_glfw_error;
void on_glfw_error(int code, const char* text) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "GLFW error 0x%x: %s", static_cast<unsigned>(code), text ? text : "(no text)");
  g_glfw_error = buf;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The current context's GL_RENDERER names one of Mesa's software rasterisers.
bool software_renderer() {
  using GetString = const unsigned char* (*)(unsigned int);
  const auto get_string = reinterpret_cast<GetString>(glfwGetProcAddress("glGetString"));
  const unsigned char* name = get_string ? get_string(GL_RENDERER) : nullptr;
  if (!name) return false;
  const std::string renderer(reinterpret_cast<const char*>(name));
  for (const char* soft : {"llvmpipe", "softpipe", "swrast"}) {
    if (renderer.find(soft) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

bool display_named() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  return (x11 && *x11) || (wayland && *wayland);
}

struct Viewer::Impl {
  ViewerOptions options;
  GLFWwindow* window = nullptr;
  bool glfw_up = false, scene_made = false, render_made = false;
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext render;
  const mjModel* model = nullptr;  // for mjv_moveCamera in the mouse callbacks
  mjData* scratch = nullptr;       // mjv_updateScene takes a mutable mjData: never the simulation's own
  // Mouse: which buttons are down and the last cursor position (window coordinates).
  bool left = false, right = false, middle = false;
  double cursor_x = 0, cursor_y = 0;
  // Pacing: wall time of the first sample, its simulated time, and the wall time spent paused.
  bool started = false, paused = false, finished = false;
  double wall0_s = 0, sim0_s = 0, paused_total_s = 0, pause_began_s = 0;
  double last_draw_s = -1;
  bool input = false;  // a key or camera move since the last redraw
  Sample last;
  bool have_last = false;
  std::string shown_title;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  // Here rather than in ~Viewer: also releases what a constructor that threw halfway made.
  ~Impl() {
    if (scratch) mj_deleteData(scratch);
    if (render_made) mjr_freeContext(&render);
    if (scene_made) mjv_freeScene(&scene);
    if (window) glfwDestroyWindow(window);
    if (glfw_up) glfwTerminate();
  }

  static Impl& of(GLFWwindow* w) { return *static_cast<Impl*>(glfwGetWindowUserPointer(w)); }

  void on_key(int key) {
    input = true;
    if (key == GLFW_KEY_SPACE && !finished) set_paused(!paused);
    if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(window, GLFW_TRUE);
  }

  void set_paused(bool p) {
    if (p == paused) return;
    paused = p;
    if (p) {
      pause_began_s = now_s();
    } else {
      paused_total_s += now_s() - pause_began_s;
    }
  }

  void update_title() {
    char buf[64];
    std::snprintf(buf, sizeof buf, ", t %.1f s", have_last ? last.t_s : 0.0);
    std::string t = options.title + buf;
    if (finished) {
      t += " (finished: Esc closes)";
    } else if (paused) {
      t += " (paused: Space resumes)";
    }
    if (t != shown_title) {
      glfwSetWindowTitle(window, t.c_str());
      shown_title = t;
    }
  }

  // Redraws and shows the window when the last redraw is at least `period_s` old.
  void redraw_if_due(Viewer& v, const RobotModel& robot, double period_s = kRedrawPeriodS) {
    const double t = now_s();
    if (last_draw_s >= 0 && t - last_draw_s < period_s) return;
    last_draw_s = t;
    input = false;
    v.draw(robot, have_last ? &last : nullptr);
    glfwSwapBuffers(window);
    update_title();
  }

  // One wait of a paused or finished window: input is drawn at most kRedrawPeriodS apart.
  void idle(Viewer& v, const RobotModel& robot) {
    redraw_if_due(v, robot, input ? kRedrawPeriodS : kIdleRedrawPeriodS);
    glfwWaitEventsTimeout(input ? std::max(1e-4, last_draw_s + kRedrawPeriodS - now_s()) : kIdleRedrawPeriodS);
  }
};

Viewer::Viewer(const RobotModel& robot, ViewerOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& v = *impl_;
  v.options = std::move(options);
  g_glfw_error.clear();
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) throw std::runtime_error("--view: glfwInit failed: " + g_glfw_error);
  v.glfw_up = true;
  // 4x multisampling as MuJoCo's simulate, except on Mesa's software rasterisers (llvmpipe under
  // Xvfb or without a GPU), where it about doubles the frame time (docs/measurements.md).
  for (const int samples : {4, 0}) {
    glfwWindowHint(GLFW_SAMPLES, samples);
    v.window = glfwCreateWindow(v.options.width_px, v.options.height_px, v.options.title.c_str(), nullptr, nullptr);
    if (!v.window) throw std::runtime_error("--view: cannot open the window: " + g_glfw_error);
    glfwMakeContextCurrent(v.window);
    if (samples == 0 || !software_renderer()) break;
    glfwDestroyWindow(v.window);
    v.window = nullptr;
  }
  glfwSwapInterval(0);  // the viewer paces itself; a vsync wait would stall the simulation
  glfwSetWindowUserPointer(v.window, &v);

  v.model = robot.model();
  mjv_defaultScene(&v.scene);
  mjv_defaultCamera(&v.camera);
  mjv_defaultOption(&v.option);
  mjr_defaultContext(&v.render);
  mjv_makeScene(robot.model(), &v.scene, 2000);
  v.scene_made = true;
  mjr_makeContext(robot.model(), &v.render, mjFONTSCALE_150);
  v.render_made = true;
  mjr_setBuffer(mjFB_WINDOW, &v.render);
  // Follow the whole robot's centre of mass (MuJoCo's tracking camera smooths its motion).
  v.camera.type = mjCAMERA_TRACKING;
  v.camera.trackbodyid = robot.index().base_body;
  v.camera.distance = 0.8;
  v.camera.elevation = -25.0;
  v.camera.azimuth = 120.0;
  v.scratch = mj_makeData(robot.model());

  glfwSetKeyCallback(v.window, [](GLFWwindow* w, int key, int /*scancode*/, int action, int /*mods*/) {
    if (action == GLFW_PRESS) Impl::of(w).on_key(key);
  });
  glfwSetMouseButtonCallback(v.window, [](GLFWwindow* w, int /*button*/, int /*action*/, int /*mods*/) {
    Impl& s = Impl::of(w);
    s.left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    s.right = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
    s.middle = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
    s.input = true;
    glfwGetCursorPos(w, &s.cursor_x, &s.cursor_y);
  });
  glfwSetCursorPosCallback(v.window, [](GLFWwindow* w, double x, double y) {
    Impl& s = Impl::of(w);
    const double dx = x - s.cursor_x, dy = y - s.cursor_y;
    s.cursor_x = x;
    s.cursor_y = y;
    if (!s.left && !s.right && !s.middle) return;
    const bool shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    int action = mjMOUSE_ZOOM;
    if (s.right) action = shift ? mjMOUSE_MOVE_H : mjMOUSE_MOVE_V;
    if (s.left) action = shift ? mjMOUSE_ROTATE_H : mjMOUSE_ROTATE_V;
    int width = 0, height = 0;
    glfwGetWindowSize(w, &width, &height);
    if (height <= 0) return;
    // simulate's scaling: motion relative to the window height
    mjv_moveCamera(s.model, action, dx / height, dy / height, &s.scene, &s.camera);
    s.input = true;
  });
  glfwSetScrollCallback(v.window, [](GLFWwindow* w, double /*x*/, double y) {
    Impl& s = Impl::of(w);
    mjv_moveCamera(s.model, mjMOUSE_ZOOM, 0, -0.05 * y, &s.scene, &s.camera);
    s.input = true;
  });
}

Viewer::~Viewer() = default;

mjvOption& Viewer::option() { return impl_->option; }

bool Viewer::closed() const { return glfwWindowShouldClose(impl_->window) != 0; }

void Viewer::press_key(int glfw_key) { impl_->on_key(glfw_key); }

void Viewer::request_close() {
  glfwSetWindowShouldClose(impl_->window, GLFW_TRUE);
  glfwPostEmptyEvent();  // wakes a paused on_sample waiting for events
}

void Viewer::draw(const RobotModel& robot, const Sample* sample) {
  Impl& v = *impl_;
  glfwMakeContextCurrent(v.window);
  mj_copyData(v.scratch, robot.model(), robot.data());
  mjv_updateScene(robot.model(), v.scratch, &v.option, nullptr, &v.camera, mjCAT_ALL, &v.scene);
  mjrRect viewport{0, 0, 0, 0};
  glfwGetFramebufferSize(v.window, &viewport.width, &viewport.height);
  mjr_render(viewport, &v.scene, &v.render);
  if (sample) {
    char values[160];
    std::snprintf(values, sizeof values, "%.2f s\n%s / %s\n%s", sample->t_s, firmware::to_string(sample->state),
                  firmware::to_string(sample->stage), v.finished ? "finished" : v.paused ? "paused" : "running");
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, "time\ndaemon\nrun", values, &v.render);
  }
  mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, viewport, "Space\nEsc\nleft / right drag\nscroll",
              "pause / resume\nend the run\nrotate / pan\nzoom", &v.render);
}

std::vector<unsigned char> Viewer::read_rgb(int* width_px, int* height_px) {
  Impl& v = *impl_;
  glfwMakeContextCurrent(v.window);
  mjrRect viewport{0, 0, 0, 0};
  glfwGetFramebufferSize(v.window, &viewport.width, &viewport.height);
  std::vector<unsigned char> rgb(static_cast<std::size_t>(3) * viewport.width * viewport.height);
  mjr_readPixels(rgb.data(), nullptr, viewport, &v.render);
  *width_px = viewport.width;
  *height_px = viewport.height;
  return rgb;
}

bool Viewer::on_sample(const RobotModel& robot, const Sample& sample) {
  Impl& v = *impl_;
  v.last = sample;
  v.have_last = true;
  if (!v.started) {
    v.started = true;
    v.wall0_s = now_s();
    v.sim0_s = sample.t_s;
  }
  if (v.options.close_at_s >= 0 && sample.t_s >= v.options.close_at_s) glfwSetWindowShouldClose(v.window, GLFW_TRUE);
  for (;;) {
    glfwPollEvents();
    if (closed()) return false;
    if (v.paused) {
      v.idle(*this, robot);
      continue;
    }
    const double due_s = v.wall0_s + (sample.t_s - v.sim0_s) + v.paused_total_s;
    const bool behind = now_s() >= due_s;
    v.redraw_if_due(*this, robot, behind ? kBehindRedrawPeriodS : kRedrawPeriodS);
    const double t = now_s();
    if (t >= due_s) return true;
    // Sleep until the sample is due or the next redraw, waking early for input.
    glfwWaitEventsTimeout(std::max(1e-4, std::min(due_s - t, v.last_draw_s + kRedrawPeriodS - t)));
  }
}

void Viewer::hold_until_closed(const RobotModel& robot) {
  Impl& v = *impl_;
  v.set_paused(false);
  v.finished = true;
  if (v.options.close_at_s >= 0) glfwSetWindowShouldClose(v.window, GLFW_TRUE);
  v.last_draw_s = -1;  // show "finished" now
  while (!closed()) v.idle(*this, robot);
}

}  // namespace crawl6::host_sim
