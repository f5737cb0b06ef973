// crawl6-sim --view under Xvfb (the test runs inside xvfb-run): the window draws the robot, paces to
// the wall clock, Space pauses (not caught up), Esc and a scripted close end it; no display -> exit 2
// before any simulation; a viewed run writes the same CSV and summary bytes as an unviewed one, and
// a run cut short by the window a prefix of the CSV.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <GLFW/glfw3.h>

#include "host_sim/viewer.h"
#include "tests/host_sim/host_sim_test_support.h"
#include "tests/support/test_helpers.h"

namespace {

using namespace crawl6;

using test::slurp;
using test::TempDir;

host_sim::ViewerOptions window(int width_px, int height_px, double close_at_s = -1.0) {
  host_sim::ViewerOptions o;
  o.title = "test_host_sim_view";
  o.width_px = width_px;
  o.height_px = height_px;
  o.close_at_s = close_at_s;
  return o;
}

// Runs a shell command, returns its exit code (-1 when it did not exit normally).
int run(const std::string& cmd) {
  std::printf("$ %s\n", cmd.c_str());
  std::fflush(stdout);
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A short stand that moves: a miscalibrated servo, seeded pulse jitter, then the e-stop (limp).
const char* const kShortRun = " --stand --stand-time 1.0 --servo-offset 3=2 --pulse-noise 5 --estop-at 0.8 --no-plots";

void window_draws_the_robot_in_the_centre(void**) {
  assert_true(host_sim::display_named());
  host_sim::MujocoErrorScope errors;
  host_sim::RobotModel model(test::reference_robot(), gait::mjcf::MjcfOptions{});
  host_sim::Viewer viewer(model, window(320, 240));
  int w = 0, h = 0;
  viewer.draw(model, nullptr);
  const std::vector<unsigned char> scene = viewer.read_rgb(&w, &h);
  assert_int_equal(w, 320);
  assert_int_equal(h, 240);
  // The robot alone: static bodies (the floor) hidden, the rest is the clear colour.
  viewer.option().flags[mjVIS_STATIC] = 0;
  viewer.draw(model, nullptr);
  const std::vector<unsigned char> robot = viewer.read_rgb(&w, &h);
  const unsigned char* background = robot.data() + 3 * (static_cast<std::size_t>(h - 1) * w);  // top-left corner
  int robot_px = 0, centre_px = 0, robot_centre_px = 0, floor_px = 0;
  std::vector<bool> seen(1 << 12);
  int distinct = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const unsigned char* r = robot.data() + 3 * (static_cast<std::size_t>(y) * w + x);
      const unsigned char* s = scene.data() + 3 * (static_cast<std::size_t>(y) * w + x);
      const bool is_robot = r[0] != background[0] || r[1] != background[1] || r[2] != background[2];
      const bool centre = x >= w / 3 && x < 2 * w / 3 && y >= h / 3 && y < 2 * h / 3;
      robot_px += is_robot;
      centre_px += centre;
      robot_centre_px += is_robot && centre;
      floor_px += !is_robot && (s[0] != r[0] || s[1] != r[1] || s[2] != r[2]);
      const int key = (s[0] >> 4) << 8 | (s[1] >> 4) << 4 | (s[2] >> 4);
      distinct += !seen[key];
      seen[key] = true;
    }
  }
  std::printf("window %dx%d: %d distinct colours, robot %d px (%d of the %d centre px), floor %d px\n", w, h, distinct,
              robot_px, robot_centre_px, centre_px, floor_px);
  assert_true(distinct > 5);                    // not blank
  assert_true(robot_centre_px > centre_px / 10);  // the tracking camera has the robot in the middle
  assert_true(floor_px > w * h / 10);            // and the floor around it
}

void paces_samples_to_the_wall_clock_and_closes_on_request(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::RobotModel model(test::reference_robot(), gait::mjcf::MjcfOptions{});
  host_sim::Viewer viewer(model, window(160, 120, 0.3));
  host_sim::Sample s;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k <= 5; ++k) {  // 0, 0.05, ..., 0.25 s simulated: open, paced
    s.t_s = 0.05 * k;
    assert_true(viewer.on_sample(model, s));
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("0.25 s simulated took %.3f s wall\n", wall_s);
  assert_true(wall_s >= 0.245);
  assert_true(wall_s < 2.0);
  assert_false(viewer.closed());
  s.t_s = 0.3;  // the scripted close, as a user closing the window
  assert_false(viewer.on_sample(model, s));
  assert_true(viewer.closed());
}

void space_pauses_without_catching_up_and_escape_closes(void**) {
  host_sim::MujocoErrorScope errors;
  host_sim::RobotModel model(test::reference_robot(), gait::mjcf::MjcfOptions{});
  host_sim::Viewer viewer(model, window(160, 120));
  host_sim::Sample s;
  const auto t0 = std::chrono::steady_clock::now();
  auto since_s = [&t0] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  assert_true(viewer.on_sample(model, s));
  // Paused 0.2 s between samples: the next one, 0.1 s later in simulated time, is due 0.3 s in.
  viewer.press_key(GLFW_KEY_SPACE);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  viewer.press_key(GLFW_KEY_SPACE);
  s.t_s = 0.1;
  assert_true(viewer.on_sample(model, s));
  const double resumed_s = since_s();
  // Paused, a sample blocks until the window is closed (here from another thread after 0.3 s).
  viewer.press_key(GLFW_KEY_SPACE);
  std::thread closer([&viewer] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    viewer.request_close();
  });
  s.t_s = 0.12;
  const bool open = viewer.on_sample(model, s);
  closer.join();
  const double closed_s = since_s();
  std::printf("resumed sample returned at %.3f s (due 0.3), paused one at %.3f s (closed at %.3f + 0.3)\n", resumed_s,
              closed_s, resumed_s);
  assert_true(resumed_s >= 0.295 && resumed_s < 2.0);
  assert_false(open);
  assert_true(closed_s - resumed_s >= 0.29);
  // Esc closes.
  host_sim::Viewer other(model, window(160, 120));
  assert_false(other.closed());
  other.press_key(GLFW_KEY_ESCAPE);
  assert_true(other.closed());
  s.t_s = 0.0;
  assert_false(other.on_sample(model, s));
}

void view_without_a_display_exits_2_naming_it_before_simulating(void**) {
  const TempDir tmp;
  const std::string& d = tmp.path();
  const std::string cmd = std::string("env -u DISPLAY -u WAYLAND_DISPLAY ") + CRAWL6_SIM_EXE + " --view --stand --out " +
                          d + "/out > " + d + "/log 2>&1";
  assert_int_equal(run(cmd), 2);
  const std::string log = slurp(d + "/log");
  std::printf("%s", log.c_str());
  assert_true(log.find("--view needs a display") != std::string::npos);
  assert_true(log.find("--frames") != std::string::npos);
  assert_true(log.find("robot") == std::string::npos);  // no simulation started
  assert_int_equal(::access((d + "/out").c_str(), F_OK), -1);
}

void glfw_failure_reports_glfw_text(void**) {
  const TempDir tmp;
  const std::string& d = tmp.path();
  // A display name no server answers: glfwInit fails with GLFW's own reason.
  const std::string cmd = std::string("DISPLAY=:4711 ") + CRAWL6_SIM_EXE + " --view --stand --out " + d + "/out > " + d +
                          "/log 2>&1";
  assert_int_equal(run(cmd), 2);
  const std::string log = slurp(d + "/log");
  std::printf("%s", log.c_str());
  assert_true(log.find("GLFW error") != std::string::npos);
  assert_true(log.find(":4711") != std::string::npos);
}

void viewed_run_writes_the_same_csv_bytes_and_a_closed_one_a_prefix(void**) {
  const TempDir tmp;
  const std::string& d = tmp.path();
  const std::string exe = CRAWL6_SIM_EXE;
  assert_int_equal(run(exe + kShortRun + " --out " + d + "/plain > /dev/null"), 0);
  // Closed after the run ended: the whole run was viewed.
  assert_int_equal(run("CRAWL6_SIM_VIEW_CLOSE_AT=1000 " + exe + " --view" + kShortRun + " --out " + d + "/viewed > /dev/null"), 0);
  const std::string plain = slurp(d + "/plain/sim.csv");
  const std::string viewed = slurp(d + "/viewed/sim.csv");
  assert_true(plain.size() > 1000);
  assert_true(plain == viewed);
  assert_true(slurp(d + "/plain/summary.txt") == slurp(d + "/viewed/summary.txt"));
  // Closed at 0.5 s simulated: cut short (exit 1, the summary says why), the samples so far unchanged.
  assert_int_equal(run("CRAWL6_SIM_VIEW_CLOSE_AT=0.5 " + exe + " --view" + kShortRun + " --out " + d + "/cut > /dev/null"), 1);
  const std::string cut = slurp(d + "/cut/sim.csv");
  const std::string summary = slurp(d + "/cut/summary.txt");
  std::printf("plain %zu bytes, viewed %zu, cut %zu\n%s", plain.size(), viewed.size(), cut.size(), summary.c_str());
  assert_true(summary.find("NOT completed") != std::string::npos);
  assert_true(summary.find("run cut short by the viewer: window closed at t = 0.50 s") != std::string::npos);
  assert_true(cut.size() > 200 && cut.size() < plain.size());
  assert_true(plain.compare(0, cut.size(), cut) == 0);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(window_draws_the_robot_in_the_centre),
      cmocka_unit_test(paces_samples_to_the_wall_clock_and_closes_on_request),
      cmocka_unit_test(space_pauses_without_catching_up_and_escape_closes),
      cmocka_unit_test(view_without_a_display_exits_2_naming_it_before_simulating),
      cmocka_unit_test(glfw_failure_reports_glfw_text),
      cmocka_unit_test(viewed_run_writes_the_same_csv_bytes_and_a_closed_one_a_prefix),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
