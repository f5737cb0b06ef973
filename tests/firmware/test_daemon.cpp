// crawl6d end to end on the sim HAL: start-up checks, commands over the real socket, systemd
// notifications, calibration save, SIGTERM shutdown; stand-only tables match the robot file.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <poll.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "firmware/calibration_store.h"
#include "firmware/control_protocol.h"
#include "gait/robot_description.h"
#include "tables/builtin_tables.h"
#include "tests/firmware/daemon_test_support.h"

using io_test::Client;
using io_test::source_dir;
using io_test::TempDir;

namespace {

using namespace daemon_test;

// Whichever set crawl6d links (stand-only or generated), it is for the reference robot.
void builtin_tables_are_for_the_reference_robot_home_pose(void**) {
  const auto robot = crawl6::gait::load_robot_description(source_dir() + "/gait/robots/reference.json");
  const crawl6::tables::TableSet& t = crawl6::tables::builtin_table_set();
  assert_string_equal(t.robot_hash, robot.content_hash.c_str());
  for (int i = 0; i < 6; ++i) {
    assert_true(t.stand.angle_rad[i] == robot.standing_pose_rad[i]);
    assert_true(t.limits.min_angle_rad[i] == robot.servos[i].min_angle_rad);
    assert_true(t.limits.max_angle_rad[i] == robot.servos[i].max_angle_rad);
  }
}

void check_config_accepts_the_shipped_files(void**) {
  TempDir d;
  const std::string log = d.path() + "/log";
  assert_int_equal(run_to_exit({"--config", source_dir() + "/firmware/etc/crawl6d.toml", "--calibration",
                                source_dir() + "/firmware/etc/calibration.toml", "--check-config"},
                               log),
                   0);
  expect_contains(io_test::slurp(log), "crawl6d.toml: OK: i2c /dev/i2c-2 @0x40");
  // A missing calibration file is the first boot: defaults, said so.
  assert_int_equal(run_to_exit({"--config", config_file(d), "--calibration", d.path() + "/none.toml", "--check-config"}, log),
                   0);
  expect_contains(io_test::slurp(log), "none.toml does not exist yet: using the uncalibrated defaults");
}

void bad_inputs_exit_78_with_the_file_and_key(void**) {
  TempDir d;
  const std::string log = d.path() + "/log";
  const std::string cal = source_dir() + "/firmware/etc/calibration.toml";
  assert_int_equal(run_to_exit({"--config", config_file(d, "\n[extra]\nx = 1\n"), "--calibration", cal, "--check-config"}, log),
                   78);
  expect_contains(io_test::slurp(log), "crawl6d.toml: extra: unknown key (line");
  assert_int_equal(
      run_to_exit({"--config", config_file(d, "", "0123456789abcdef"), "--calibration", cal, "--check-config"}, log), 78);
  expect_contains(io_test::slurp(log),
                  "robot.description_hash: \"0123456789abcdef\" does not match the compiled gait tables (built for robot");
  std::ofstream(d.path() + "/bad.toml") << "[[servo]]\nservo = 1\n";
  assert_int_equal(run_to_exit({"--config", config_file(d), "--calibration", d.path() + "/bad.toml", "--check-config"}, log), 78);
  expect_contains(io_test::slurp(log), "bad.toml: servo: has 1 tables, need exactly 6");
  assert_int_equal(run_to_exit({"--hal", "mujoco", "--check-config"}, log), 105);  // CLI11 ValidationError
  expect_contains(io_test::slurp(log), "--hal");
}

// The shipped calibration changed by `edit`, written to d/cal.toml.
std::string calibration_with(const TempDir& d, const std::function<void(crawl6::firmware::CalibrationSet&)>& edit) {
  crawl6::firmware::CalibrationSet c = crawl6::firmware::default_calibration();
  edit(c);
  const std::string path = d.path() + "/cal.toml";
  std::ofstream(path) << crawl6::firmware::format_calibration(c);
  return path;
}

// What a calibration may not ask, refused at start-up (exit 78) naming file, servo and key:
// no whole count in its window, limits beyond the description's, a range without the stand
// pose; a FIFO or /dev/zero as the file; an i2c device outside /dev/; a huge line offset.
void calibrations_and_paths_the_daemon_cannot_use_exit_78(void**) {
  TempDir d;
  const std::string log = d.path() + "/log";
  const std::string cfg = config_file(d);
  const auto check = [&](const std::string& config, const std::string& cal, const std::string& want) {
    assert_int_equal(run_to_exit({"--config", config, "--calibration", cal, "--check-config"}, log), 78);
    expect_contains(io_test::slurp(log), want);
  };
  using Set = crawl6::firmware::CalibrationSet;
  std::string cal = calibration_with(d, [](Set& c) { c.servos[0].min_pulse_us = 1500, c.servos[0].max_pulse_us = 1501; });
  check(cfg, cal, "crawl6d: " + cal + ": servo 1: no whole PCA9685 count lies in its pulse window [1500.00, 1501.00] us");
  cal = calibration_with(d, [](Set& c) { c.servos[1].min_angle_rad = -0.0005, c.servos[1].max_angle_rad = 0.0005; });
  check(cfg, cal, cal + ": servo 2: no whole PCA9685 count lies in its pulse window [1499.68, 1500.32] us");
  cal = calibration_with(d, [](Set& c) { c.servos[4].max_angle_rad = -0.5; });
  check(cfg, cal, cal + ": servo 5: the stand pose needs -0.261799 rad (-15.00 deg), outside what its calibration drives");
  cal = calibration_with(d, [](Set& c) { c.servos[0].min_angle_rad = -1.5, c.servos[0].max_angle_rad = 1.5; });
  check(cfg, cal, cal + ": servo 1: joint limits min_angle_rad..max_angle_rad [-1.5, 1.5] rad");
  const std::string fifo = d.path() + "/fifo.toml";
  assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
  check(cfg, fifo, fifo + ": is a FIFO, not a regular file");
  check(cfg, "/dev/zero", "/dev/zero: is a character device, not a regular file");
  const std::string shipped = source_dir() + "/firmware/etc/calibration.toml";
  check(config_with(d, "device = \"/dev/i2c-2\"", "device = \"/dev/../etc/passwd\""), shipped,
        "crawl6d.toml: i2c.device: \"/dev/../etc/passwd\" leads to \"/etc/passwd\", outside /dev/");
  check(config_with(d, "line = \"P9_12\"", "line = \"99999999999999999999\""), shipped,
        "crawl6d.toml: gpio.estop.line: offset 99999999999999999999 is outside [0, 65535]");
}

void runs_on_sim_serves_commands_and_stops_on_sigterm(void**) {
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const std::string cal_path = d.path() + "/calibration.toml";
  const std::string log = d.path() + "/log";
  // Fake systemd notify socket.
  const int nfd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::string npath = d.path() + "/notify";
  std::strcpy(a.sun_path, npath.c_str());
  assert_int_equal(bind(nfd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  // Read datagrams as systemd does: an unread queue (10 deep) would block the daemon's sender.
  std::string got;
  std::atomic<bool> stop_reading{false};
  std::thread reader([&] {
    char buf[512];
    while (!stop_reading.load()) {
      pollfd p{nfd, POLLIN, 0};
      if (poll(&p, 1, 20) != 1) continue;
      const ssize_t n = recv(nfd, buf, sizeof buf, 0);
      if (n > 0) got += std::string(buf, static_cast<std::size_t>(n)) + "|";
    }
  });

  const pid_t pid = spawn({"--config", config_file(d), "--calibration", cal_path, "--hal", "sim", "--socket", sock,
                           "--no-realtime"},
                          log, npath);
  assert_true(wait_for_file(sock, 5000));
  nlohmann::json s = status(sock);
  assert_string_equal(s["state"].get<std::string>().c_str(), "off");
  assert_false(s["outputs_on"].get<bool>());

  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  const crawl6::tables::TableSet& tables = crawl6::tables::builtin_table_set();
  std::string known;
  for (std::size_t i = 0; i < tables.gait_count; ++i) known += (i ? ", " : "") + std::string(tables.gaits[i]->name);
  assert_string_equal(request(sock, "walk no_such_gait").c_str(),
                      ("ERR walk: unknown gait 'no_such_gait' (known: " + (known.empty() ? "none" : known) + ")").c_str());
  // Servo 5's limits are what the chip drives: its joint limits [-45, 15] deg in whole counts.
  // 14.9 deg would be clamped to 14.77 on the chip while status said 14.9.
  assert_string_equal(request(sock, "set 5 20").c_str(), "ERR set: angle 20 is outside [-44.96398, 14.76719] deg for servo 5");
  assert_string_equal(request(sock, "set 5 14.9").c_str(), "ERR set: angle 14.9 is outside [-44.96398, 14.76719] deg for servo 5");
  assert_string_equal(request(sock, "calib zero 3").substr(0, 3).c_str(), "OK ");
  assert_string_equal(request(sock, "set 3 10").c_str(), "OK servo 3 to 10 deg");
  // Moves are slew-limited: wait until servo 3 arrives, then jog relative to it.
  auto arrive = [&](double deg) {
    for (int i = 0; i < 300 && std::fabs(status(sock)["commanded_deg"][2].get<double>() - deg) > 1e-9; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const double at = status(sock)["commanded_deg"][2].get<double>();
    if (std::fabs(at - deg) > 1e-9) {
      fail_msg("servo 3 at %.12g deg, expected %g; daemon log:\n%s", at, deg, io_test::slurp(log).c_str());
    }
  };
  arrive(10);
  assert_string_equal(request(sock, "jog 3 25").c_str(), "ERR jog: delta 25 is outside [-10, 10] deg");
  assert_string_equal(request(sock, "jog 3 -2.5").c_str(), "OK servo 3 to 7.5 deg");
  arrive(7.5);
  // The first calib zero 3 (at the stand angle) is in use already: 7.5 deg at 636.62 us/rad
  // above it. It applies at once, keeping the pulse: servo 3 now sits at 0 deg.
  const double zero1_us = 1500 + 636.62 * tables.stand.angle_rad[2];
  const double zero2_us = zero1_us + 636.62 * 7.5 * M_PI / 180;
  const std::string z = request(sock, "calib zero 3");
  expect_contains(z, "OK servo 3 zero_pulse_us ");
  expect_contains(z, " (in use now; calib save writes it to the file)");
  assert_near(std::stod(z.substr(std::strlen("OK servo 3 zero_pulse_us "))), zero2_us, 1e-3);
  arrive(0);
  assert_string_equal(request(sock, "calib save").c_str(), ("OK saved " + cal_path).c_str());
  const crawl6::firmware::CalibrationSet saved = crawl6::firmware::load_calibration(cal_path);
  assert_near(saved.servos[2].zero_pulse_us, zero2_us, 1e-9);
  assert_true(saved.servos[0].zero_pulse_us == 1500.0);
  assert_string_equal(request(sock, "calib load").c_str(), ("OK loaded " + cal_path + ", in use now").c_str());
  expect_contains(request(sock, "help"), "OK commands: status | gaits");
  const std::string gaits = request(sock, "gaits");
  assert_true(gaits.rfind("OK ", 0) == 0);
  assert_int_equal(nlohmann::json::parse(gaits.substr(3))["gaits"].size(), tables.gait_count);
  s = status(sock);
  assert_string_equal(s["state"].get<std::string>().c_str(), "jog");
  assert_true(s["loop"]["ticks"].get<int>() > 0);
  assert_true(s["loop"]["rate_hz"].get<double>() == 50.0);
  assert_true(s["loop"]["compute_p99_us"].get<double>() > 0);
  assert_string_equal(request(sock, "off").c_str(), "OK outputs off");

  kill(pid, SIGTERM);
  assert_int_equal(wait_exit(pid, 5000), 0);
  assert_int_equal(access(sock.c_str(), F_OK), -1);  // socket removed
  const std::string text = io_test::slurp(log);
  expect_contains(text, "PCA9685 ready: ");
  expect_contains(text, "Terminated: stopping at the next transition point");

  stop_reading.store(true);
  reader.join();
  close(nfd);
  expect_contains(got, "READY=1\nSTATUS=ready, off|");
  expect_contains(got, "STOPPING=1\n");
  std::size_t pings = 0;
  for (std::size_t at = got.find("WATCHDOG=1|"); at != std::string::npos; at = got.find("WATCHDOG=1|", at + 1)) ++pings;
  assert_true(pings >= 3);
}

void period_changes_while_walking_and_is_refused_otherwise(void**) {
  const crawl6::tables::TableSet& tables = crawl6::tables::builtin_table_set();
  if (tables.gait_count == 0) return;  // stand-only build: nothing walks (walk's refusal is tested above)
  const crawl6::tables::GaitTable& g = *tables.gaits[0];
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const pid_t pid = start_sim_daemon(d, sock);
  assert_string_equal(request(sock, "period 30").c_str(), "ERR period: not allowed in state off (only while walking)");
  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  assert_string_equal(request(sock, "period 30").c_str(),
                      "ERR period: not allowed in state standing (only while walking)");
  assert_string_equal(request(sock, "period -3").c_str(), "ERR period: period -3 must be > 0 s");
  const std::string name = g.name;
  expect_contains(request(sock, "walk " + name), "OK walking " + name);
  const auto fmt = [](double v) { return crawl6::firmware::control::format_value(v); };
  const double too_long = g.max_period_s + 1;
  assert_string_equal(request(sock, "period " + fmt(too_long)).c_str(),
                      ("ERR period: period " + fmt(too_long) + " is outside [" + fmt(g.min_period_s) + ", " +
                       fmt(g.max_period_s) + "] s for gait " + name)
                          .c_str());
  nlohmann::json s = status(sock);
  assert_true(s["period_target_s"].get<double>() == g.default_period_s);  // the refusal changed nothing
  const double want = 0.5 * (g.default_period_s + g.max_period_s);
  assert_string_equal(request(sock, "period " + fmt(want)).c_str(),
                      ("OK period " + fmt(want) + " s (eased in over ~0.5 s, phase kept)").c_str());
  s = status(sock);
  assert_true(s["period_target_s"].get<double>() == want);
  assert_string_equal(s["gait"].get<std::string>().c_str(), name.c_str());
  // Eased in with a 0.5 s time constant, snapped once within 1e-4: ~4.6 s from 20 to 40 s.
  wait_status(
      sock, [&](const nlohmann::json& j) { return std::fabs(j["period_s"].get<double>() - want) < 1e-9; },
      "reached the new period", 20);
  // Calibration edits wait for standing.
  const std::string cal = d.path() + "/calibration.toml";
  std::string why;
  assert_true(crawl6::firmware::save_calibration(cal, crawl6::firmware::default_calibration(), &why));
  assert_string_equal(request(sock, "calib load").c_str(),
                      ("ERR calib load: " + cal +
                       ": not allowed in state walking (stop and wait for standing) (the calibration in use is unchanged)")
                          .c_str());
  expect_contains(request(sock, "stop"), "OK stopping");
  // Still in the entry, which at 40 s per cycle outlasts the test: off, then SIGTERM.
  assert_string_equal(request(sock, "off").c_str(), "OK outputs off");
  kill(pid, SIGTERM);
  assert_int_equal(wait_exit(pid, 5000), 0);
}

void relax_hold_and_live_calibration_over_the_socket(void**) {
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const std::string cal = d.path() + "/calibration.toml";
  const pid_t pid = start_sim_daemon(d, sock);
  assert_string_equal(request(sock, "relax 3").c_str(),
                      "ERR relax: not allowed in state off (only standing still or jogging)");
  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  wait_status(sock, [](const nlohmann::json& j) { return j["stage"] == "hold"; }, "stood still");
  assert_string_equal(request(sock, "relax 3").c_str(), "OK servo 3 relaxed (channel full off; hold 3 drives it again)");
  nlohmann::json s = status(sock);
  assert_string_equal(s["state"].get<std::string>().c_str(), "jog");
  assert_true(s["relaxed"][2].get<bool>() && !s["relaxed"][1].get<bool>());
  assert_true(s["outputs_on"].get<bool>());
  assert_string_equal(request(sock, "jog 3 1").c_str(), "ERR jog: servo 3 is relaxed (send hold 3 first)");
  assert_string_equal(request(sock, "calib zero 3").c_str(),
                      "ERR calib zero: servo 3 is relaxed, its pulse is off: hold 3, then jog it to its mechanical zero");
  assert_string_equal(request(sock, "relax 0").c_str(), "ERR relax: servo 0 is outside [1, 6]");
  expect_contains(request(sock, "hold 3"), "OK servo 3 holds ");
  assert_false(status(sock)["relaxed"][2].get<bool>());

  // Invalid file content: refused naming file, table and key; the calibration in use stays.
  const std::string shown = request(sock, "calib show");
  std::ofstream(cal) << "[[servo]]\nservo = 1\n";
  assert_string_equal(request(sock, "calib load").c_str(),
                      ("ERR calib load: " + cal + ": servo: has 1 tables, need exactly 6 (servos 1..6) (the calibration "
                       "in use is unchanged)")
                          .c_str());
  crawl6::firmware::CalibrationSet next = crawl6::firmware::default_calibration();
  std::swap(next.servos[0].channel, next.servos[1].channel);
  std::string why;
  assert_true(crawl6::firmware::save_calibration(cal, next, &why));
  assert_string_equal(request(sock, "calib load").c_str(),
                      ("ERR calib load: " + cal + ": servo 1: channel 0 -> 1 cannot change while the outputs are on "
                       "(send off first) (the calibration in use is unchanged)")
                          .c_str());
  assert_string_equal(request(sock, "calib show").c_str(), shown.c_str());

  // A new zero applies at once and keeps the pulse: servo 1's commanded angle is re-expressed.
  const double before_deg = status(sock)["commanded_deg"][0].get<double>();
  next = crawl6::firmware::default_calibration();
  next.servos[0].zero_pulse_us = 1550;
  assert_true(crawl6::firmware::save_calibration(cal, next, &why));
  assert_string_equal(request(sock, "calib load").c_str(), ("OK loaded " + cal + ", in use now").c_str());
  s = status(sock);
  const double after_deg = s["commanded_deg"][0].get<double>();
  assert_near(after_deg, (before_deg - 50 / 636.62 * 180 / M_PI), 1e-6);
  const nlohmann::json shown_now = nlohmann::json::parse(request(sock, "calib show").substr(3));
  assert_true(shown_now["servos"][0]["zero_pulse_us"].get<double>() == 1550.0);
  // With the outputs off a channel change is fine.
  assert_string_equal(request(sock, "off").c_str(), "OK outputs off");
  std::swap(next.servos[0].channel, next.servos[1].channel);
  assert_true(crawl6::firmware::save_calibration(cal, next, &why));
  assert_string_equal(request(sock, "calib load").c_str(), ("OK loaded " + cal + ", in use now").c_str());
  kill(pid, SIGTERM);
  assert_int_equal(wait_exit(pid, 5000), 0);
}

// calib load checks what the start-up checks; a save killed half-way leaves a temp file that
// the next start removes.
void live_calibration_is_checked_like_the_start_and_stale_temps_go(void**) {
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const std::string cal = d.path() + "/calibration.toml";
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string stale = d.path() + "/.calibration.toml.tmp-" + std::to_string(dead);
  std::ofstream(stale) << "[[servo]]\nservo = 1\nchan";
  const pid_t pid = start_sim_daemon(d, sock);
  assert_true(access(stale.c_str(), F_OK) != 0);
  expect_contains(io_test::slurp(d.path() + "/log"), "removed " + stale + ", left by an interrupted calib save");
  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  wait_status(sock, [](const nlohmann::json& j) { return j["stage"] == "hold"; }, "stood still");
  const std::string shown = request(sock, "calib show");

  crawl6::firmware::CalibrationSet next = crawl6::firmware::default_calibration();
  next.servos[4].max_angle_rad = -0.5;
  std::string why;
  assert_true(crawl6::firmware::save_calibration(cal, next, &why));
  const std::string r = request(sock, "calib load");
  expect_contains(r, "ERR calib load: " + cal + ": servo 5: the stand pose needs -0.261799 rad (-15.00 deg), outside "
                     "what its calibration drives");
  expect_contains(r, "(the calibration in use is unchanged)");
  next = crawl6::firmware::default_calibration();
  next.servos[0].min_pulse_us = 1500;
  next.servos[0].max_pulse_us = 1501;
  assert_true(crawl6::firmware::save_calibration(cal, next, &why));
  expect_contains(request(sock, "calib load"),
                  "ERR calib load: " + cal + ": servo 1: no whole PCA9685 count lies in its pulse window [1500.00, 1501.00] us");
  assert_int_equal(unlink(cal.c_str()), 0);
  assert_int_equal(mkfifo(cal.c_str(), 0600), 0);
  assert_string_equal(request(sock, "calib load").c_str(),
                      ("ERR calib load: " + cal + ": is a FIFO, not a regular file (the calibration in use is unchanged)").c_str());
  assert_string_equal(request(sock, "calib show").c_str(), shown.c_str());
  kill(pid, SIGTERM);
  assert_int_equal(wait_exit(pid, 5000), 0);
}

void a_second_daemon_on_the_same_socket_refuses_to_start(void**) {
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const std::vector<std::string> args = {"--config", config_file(d), "--calibration", d.path() + "/c.toml", "--hal", "sim",
                                         "--socket", sock, "--no-realtime"};
  const pid_t first = spawn(args, d.path() + "/log1");
  assert_true(wait_for_file(sock, 5000));
  assert_int_equal(run_to_exit(args, d.path() + "/log2"), 1);
  expect_contains(io_test::slurp(d.path() + "/log2"), "another process is listening on it (is crawl6d already running?)");
  // SIGINT while standing: parked (stand is a rest pose), outputs off, clean exit.
  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  kill(first, SIGINT);
  assert_int_equal(wait_exit(first, 5000), 0);
  const std::string log = io_test::slurp(d.path() + "/log1");
  expect_contains(log, "Interrupt: stopping at the next transition point");
  expect_contains(log, "loop ended after ");
  expect_contains(log, "(SIGINT: outputs off)");
}

// A start-up failure only a config or system change can fix exits 78 (the unit then does not
// restart): here the socket's directory does not exist.
void a_socket_the_daemon_cannot_create_exits_78(void**) {
  TempDir d;
  const std::string sock = d.path() + "/missing/control.sock";
  assert_int_equal(run_to_exit({"--config", config_file(d), "--calibration", d.path() + "/c.toml", "--hal", "sim",
                                "--socket", sock, "--no-realtime"},
                               d.path() + "/log"),
                   78);
  expect_contains(io_test::slurp(d.path() + "/log"), "/missing does not exist");
}

// The shutdown path end to end: persistent NACKs past the retry budget -> fault, outputs off,
// reason in status; commands that need outputs are refused until off clears it.
void injected_nacks_take_the_shutdown_path_and_show_in_status(void**) {
  TempDir d;
  const std::string sock = d.path() + "/control.sock";
  const pid_t pid = spawn({"--config", config_file(d), "--calibration", d.path() + "/c.toml", "--hal", "sim", "--socket",
                           sock, "--no-realtime", "--sim-nack-after", "20"},
                          d.path() + "/log");
  assert_true(wait_for_file(sock, 5000));
  assert_string_equal(request(sock, "stand").c_str(), "OK standing");
  nlohmann::json s;
  for (int i = 0; i < 300; ++i) {
    s = status(sock);
    if (s["state"] == "fault") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (s["state"] != "fault") fail_msg("no fault; status %s", s.dump().c_str());
  // The bus stays dead: the chip keeps its last pulses, and status must say so.
  assert_true(s["outputs_on"].get<bool>());
  const std::string reason = s["shutdown_reason"].get<std::string>();
  expect_contains(reason, "nack");
  assert_int_equal(s["faults"].size(), 1);
  assert_string_equal(s["faults"][0].get<std::string>().c_str(), reason.c_str());
  assert_true(s["bus_failures"].get<int>() >= 1);
  assert_string_equal(request(sock, "stand").c_str(), "ERR stand: not allowed in state fault (send reset or off first)");
  // reset clears the latch, but the all-off it retries every tick is never read back: the
  // reply says so, status keeps outputs_on, and the still-dead bus trips the fault again.
  expect_contains(request(sock, "reset"), "ERR reset: asked, but the PCA9685 has not confirmed every channel off");
  s = status(sock);
  assert_true(s["outputs_on"].get<bool>());
  expect_contains(request(sock, "off"), "not confirmed every channel off");
  kill(pid, SIGTERM);
  assert_int_equal(wait_exit(pid, 5000), 0);
  expect_contains(io_test::slurp(d.path() + "/log"), "sim: every I2C transfer after the next 20 NACKs");
  expect_contains(io_test::slurp(d.path() + "/log"), "outputs NOT confirmed off: the PCA9685 may still drive the servos");
  // The knob is for the simulation only.
  assert_int_equal(run_to_exit({"--config", config_file(d), "--calibration", d.path() + "/c.toml", "--sim-nack-after", "3"},
                               d.path() + "/log2"),
                   78);
  expect_contains(io_test::slurp(d.path() + "/log2"), "--sim-nack-after needs --hal sim");
}

// --hal linux takes the same exclusive flock on the i2c-dev node as crawl6ctl --direct.
void linux_hal_refuses_a_bus_locked_by_another_process(void**) {
  TempDir d;
  // config requires a /dev path; /dev/shm holds a plain file standing in for /dev/i2c-N.
  const std::string dev = "/dev/shm/crawl6-io-test-i2c-" + std::to_string(getpid());
  std::ofstream(dev) << "";
  const int fd = open(dev.c_str(), O_RDONLY | O_CLOEXEC);
  assert_int_equal(flock(fd, LOCK_EX | LOCK_NB), 0);
  std::string text = io_test::slurp(config_file(d));
  text.replace(text.find("/dev/i2c-2"), 10, dev);
  std::ofstream(d.path() + "/c.toml") << text;
  const int rc = run_to_exit({"--config", d.path() + "/c.toml", "--calibration", d.path() + "/cal.toml", "--socket",
                              d.path() + "/s.sock", "--no-realtime"},
                             d.path() + "/log");
  close(fd);
  unlink(dev.c_str());
  assert_int_equal(rc, 1);
  expect_contains(io_test::slurp(d.path() + "/log"),
                  dev + " is locked by another process (crawl6ctl --direct or another crawl6d); stop it first");
}

}  // namespace

int main() {
  signal(SIGPIPE, SIG_IGN);
  const CMUnitTest tests[] = {
      cmocka_unit_test_teardown(builtin_tables_are_for_the_reference_robot_home_pose, kill_leftover_daemons),
      cmocka_unit_test_teardown(check_config_accepts_the_shipped_files, kill_leftover_daemons),
      cmocka_unit_test_teardown(bad_inputs_exit_78_with_the_file_and_key, kill_leftover_daemons),
      cmocka_unit_test_teardown(calibrations_and_paths_the_daemon_cannot_use_exit_78, kill_leftover_daemons),
      cmocka_unit_test_teardown(runs_on_sim_serves_commands_and_stops_on_sigterm, kill_leftover_daemons),
      cmocka_unit_test_teardown(period_changes_while_walking_and_is_refused_otherwise, kill_leftover_daemons),
      cmocka_unit_test_teardown(relax_hold_and_live_calibration_over_the_socket, kill_leftover_daemons),
      cmocka_unit_test_teardown(live_calibration_is_checked_like_the_start_and_stale_temps_go, kill_leftover_daemons),
      cmocka_unit_test_teardown(a_second_daemon_on_the_same_socket_refuses_to_start, kill_leftover_daemons),
      cmocka_unit_test_teardown(a_socket_the_daemon_cannot_create_exits_78, kill_leftover_daemons),
      cmocka_unit_test_teardown(injected_nacks_take_the_shutdown_path_and_show_in_status, kill_leftover_daemons),
      cmocka_unit_test_teardown(linux_hal_refuses_a_bus_locked_by_another_process, kill_leftover_daemons),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
