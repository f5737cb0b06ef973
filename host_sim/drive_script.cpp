// Drive scripts for crawl6-sim: parsing (file:line errors), lockstep execution through the
// daemon's parser and drive mapping, per-step figures, closure, the path plot.
#include "host_sim/drive_script.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "firmware/command_handler.h"
#include "host_sim/output.h"
#include "units/units.h"

namespace crawl6::host_sim {

namespace {

namespace control = firmware::control;
using firmware::CommandKind;
using firmware::CoreCommand;

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string t; in >> t;) w.push_back(t);
  return w;
}

std::string join(const std::vector<std::string>& w, std::size_t from, std::size_t to) {
  std::string s;
  for (std::size_t i = from; i < to; ++i) s += (s.empty() ? "" : " ") + w[i];
  return s;
}

// A decimal number (strtod, whole token) or nothing.
bool number(const std::string& t, double* v) {
  if (t.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && std::isfinite(*v);
}

struct Line {
  int no;
  std::vector<std::string> words;
};

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
  throw std::invalid_argument(file + ":" + std::to_string(line) + ": " + what);
}

// Expands lines[i..] up to the matching `end` (or the file's end at depth 0) into steps.
std::size_t expand(const std::vector<Line>& lines, std::size_t i, int depth, const std::string& file,
                   const control::ProtocolLimits& limits, std::vector<ScriptStep>* out) {
  while (i < lines.size()) {
    const Line& l = lines[i];
    const std::vector<std::string>& w = l.words;
    if (w[0] == "end") {
      if (depth == 0) fail(file, l.no, "'end' without 'repeat'");
      if (w.size() > 1) fail(file, l.no, "unexpected '" + w[1] + "' after end");
      return i + 1;
    }
    if (w[0] == "repeat") {
      double n = 0;
      if (w.size() != 2 || !number(w[1], &n) || n != std::floor(n) || n < 1 || n > 1000) {
        fail(file, l.no, "expected 'repeat N' with N a whole number in [1, 1000]");
      }
      std::size_t next = i + 1;
      for (int k = 0; k < static_cast<int>(n); ++k) next = expand(lines, i + 1, depth + 1, file, limits, out);
      if (next > lines.size() || (next == lines.size() && (lines.back().words[0] != "end"))) {
        fail(file, l.no, "'repeat' without a matching 'end'");
      }
      i = next;
      continue;
    }
    ScriptStep st;
    st.line = l.no;
    std::size_t a = 0, b = w.size();
    if (w[0] == "at") {
      if (w.size() < 3 || !number(w[1], &st.at_s) || st.at_s < 0) {
        fail(file, l.no, "expected 'at T COMMAND' with T seconds >= 0 since the script's start");
      }
      a = 2;
    }
    for (std::size_t k = a; k < w.size(); ++k) {
      if (w[k] != "for") continue;
      double n = 0;
      if (k + 3 != w.size() || !number(w[k + 1], &n) || !(n > 0)) {
        fail(file, l.no, "expected 'for N cycles' or 'for S s' at the end of the line (N, S > 0)");
      }
      const std::string& unit = w[k + 2];
      if (unit == "cycles" || unit == "cycle") {
        if (n != std::floor(n) || n > 100000) fail(file, l.no, "for N cycles: N must be a whole number in [1, 100000]");
        st.for_cycles = static_cast<std::int64_t>(n);
      } else if (unit == "s") {
        if (n > 1e5) fail(file, l.no, "for S s: S must be in (0, 100000]");
        st.for_s = n;
      } else {
        fail(file, l.no, "'for " + w[k + 1] + " " + unit + "': the unit is cycles or s");
      }
      b = k;
      break;
    }
    st.command = join(w, a, b);
    if (st.command.empty()) fail(file, l.no, "missing command");
    const control::ParseResult p = control::parse_command(st.command, limits);
    if (!p.ok) fail(file, l.no, p.error);
    const control::CommandKind k = p.command.kind;
    using K = control::CommandKind;
    if (k != K::drive && k != K::walk && k != K::stop && k != K::stand && k != K::period) {
      fail(file, l.no, "'" + w[a] + "' is not a script command (drive, walk, stop, stand, period)");
    }
    const bool walks = (k == K::drive && (p.command.drive_v != 0 || p.command.drive_w != 0)) || k == K::walk;
    if (st.for_cycles > 0 && !walks) fail(file, l.no, "'for N cycles' needs a command that walks (drive V W not 0 0, or walk)");
    if (k == K::walk && p.command.cycles && st.for_cycles > 0) fail(file, l.no, "walk ... cycles N and 'for N cycles' together");
    st.parsed = p.command;
    out->push_back(st);
    ++i;
  }
  if (depth > 0) fail(file, lines.empty() ? 0 : lines.back().no, "'repeat' without a matching 'end'");
  return i;
}

// Runs the lockstep simulation, re-sending the drive in force before the deadman.
class Runner {
 public:
  Runner(Simulation& sim, ScriptResult* r) : sim_(sim), r_(r), deadman_s_(sim.config().core.controller.drive_deadman_s) {}

  bool post(const CoreCommand& c, const std::string& where) {
    std::string err;
    const std::size_t refused_before = sim_.refused().size();
    if (!sim_.post(c, &err)) {
      r_->problems.push_back(where + ": refused: " + err);
      return false;
    }
    if (sim_.run_ticks(1) != 1) return false;
    if (sim_.refused().size() > refused_before) {
      r_->problems.push_back(where + ": refused: " + sim_.refused().back());
      return false;
    }
    last_sent_s_ = sim_.time_s();
    return true;
  }

  // One tick, with the drive re-sent when due. False when the simulation ended.
  bool tick() {
    if (keep_alive_ && sim_.time_s() - last_sent_s_ >= 0.4 * deadman_s_) {
      return post(drive_, "re-sent drive");
    }
    return sim_.run_ticks(1) == 1;
  }

  void set_drive(const CoreCommand& c) {
    drive_ = c;
    keep_alive_ = c.gait[0] != '\0';
  }
  void drop_drive() { keep_alive_ = false; }

 private:
  Simulation& sim_;
  ScriptResult* r_;
  double deadman_s_;
  CoreCommand drive_;
  bool keep_alive_ = false;
  double last_sent_s_ = 0.0;
};

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

const firmware::Controller& ctl(Simulation& sim) { return sim.core().controller(); }

bool standing_still(Simulation& sim) {
  return ctl(sim).state() == firmware::State::standing && ctl(sim).stage() == firmware::Stage::hold;
}

}  // namespace

DriveScript parse_drive_script(const std::string& text, const std::string& file, const control::ProtocolLimits& limits) {
  std::vector<Line> lines;
  std::istringstream in(text);
  int no = 0;
  for (std::string s; std::getline(in, s);) {
    ++no;
    const std::size_t hash = s.find('#');
    if (hash != std::string::npos) s.erase(hash);
    std::vector<std::string> w = split_words(s);
    if (!w.empty()) lines.push_back({no, std::move(w)});
  }
  DriveScript d;
  d.file = file;
  expand(lines, 0, 0, file, limits, &d.steps);
  if (d.steps.empty()) throw std::invalid_argument(file + ": no commands (see crawl6-sim --help for the format)");
  double t = 0;
  for (const ScriptStep& s : d.steps) {
    if (s.at_s >= 0 && s.at_s < t) {
      fail(file, s.line, "at " + control::format_value(s.at_s) + " is before the previous line's time " +
                             control::format_value(t) + " s");
    }
    if (s.at_s >= 0) t = s.at_s;
  }
  return d;
}

DriveScript load_drive_script(const std::string& path, const control::ProtocolLimits& limits) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument(path + ": cannot open the script");
  std::ostringstream text;
  text << f.rdbuf();
  return parse_drive_script(text.str(), path, limits);
}

ScriptResult run_drive_script(Simulation& sim, const DriveScript& script, double trim_deg) {
  ScriptResult r;
  r.file = script.file;
  Runner run(sim, &r);
  const tables::TableSet& set = sim.tables();
  const double tick_s = sim.tick_period_s();
  // Stand and settle: the script's time 0 is the robot standing still.
  if (!run.post(CoreCommand::simple(CommandKind::stand), script.file + ": stand")) return r;
  const std::int64_t max_stand = static_cast<std::int64_t>(30.0 / tick_s);
  std::int64_t n = 0;
  while (!standing_still(sim) && n++ < max_stand) run.tick();
  for (int i = 0; i < static_cast<int>(1.0 / tick_s); ++i) run.tick();
  r.script_start_t_s = sim.time_s();
  const std::size_t first_sample = sim.samples().size() - 1;
  std::vector<std::size_t> posted_at;  // sample index of each step's post
  std::vector<std::string> replies;
  bool ok = true;
  for (const ScriptStep& st : script.steps) {
    const std::string where = script.file + ":" + std::to_string(st.line);
    if (st.at_s >= 0) {
      while (sim.time_s() - r.script_start_t_s < st.at_s - 1e-9 && (ok = run.tick())) {}
    }
    if (!ok) break;
    using K = control::CommandKind;
    CoreCommand c;
    std::string reply = "ok";
    switch (st.parsed.kind) {
      case K::drive:
        c = firmware::drive_core_command(set, st.parsed, trim_deg, sim.config().core.controller.drive_deadman_s, &reply);
        break;
      case K::walk:
        c = CoreCommand::walk(st.parsed.gait.c_str(), st.parsed.period_s.value_or(0.0), st.parsed.cycles.value_or(0));
        break;
      case K::stop: c = CoreCommand::simple(CommandKind::stop); break;
      case K::stand: c = CoreCommand::simple(CommandKind::stand); break;
      case K::period: c = CoreCommand::set_period(*st.parsed.period_s); break;
      default: break;
    }
    if (!run.post(c, where + " " + st.command)) {
      ok = false;
      break;
    }
    posted_at.push_back(sim.samples().size() - 1);
    replies.push_back(reply);
    if (st.parsed.kind == K::drive) run.set_drive(c);
    else run.drop_drive();
    const std::string gait = c.kind == CommandKind::walk || c.kind == CommandKind::drive ? c.gait : "";
    if (st.for_s > 0) {
      const double until = sim.time_s() + st.for_s;
      while (sim.time_s() < until - 1e-9 && (ok = run.tick())) {}
    } else if (st.for_cycles > 0) {
      const int gi = tables::find_gait(set, gait.c_str());
      const double period = set.gaits[gi]->max_period_s;
      const std::int64_t budget = static_cast<std::int64_t>(((st.for_cycles + 4) * period + 120.0) / tick_s);
      std::int64_t ticks = 0;
      auto walking_it = [&] {
        return ctl(sim).state() == firmware::State::walking && ctl(sim).stage() == firmware::Stage::cycle &&
               gait == ctl(sim).gait_name();
      };
      while (ok && !(walking_it() && ctl(sim).cycle() >= st.for_cycles) && ticks++ < budget) ok = run.tick();
      if (ok && ticks >= budget) {
        r.problems.push_back(where + ": " + gait + " did not complete " + std::to_string(st.for_cycles) + " cycles within " +
                             control::format_value(budget * tick_s) + " s");
        ok = false;
      }
    }
    if (!ok) break;
  }
  // The end: stopped and standing still (a script that leaves a drive in force stops by the deadman).
  run.drop_drive();
  const std::int64_t max_end = static_cast<std::int64_t>(200.0 / tick_s);
  n = 0;
  while (ok && !standing_still(sim) && n++ < max_end) ok = run.tick();
  for (int i = 0; ok && i < static_cast<int>(1.0 / tick_s); ++i) ok = run.tick();
  const bool standing = standing_still(sim);
  if (!standing) r.problems.push_back(script.file + ": the robot did not end standing still");

  const std::vector<Sample>& s = sim.samples();
  const std::size_t last = s.size() - 1;
  // Step boundaries: the first stand pose at or after the post -- the sample before the step's
  // gait's entry starts, or the robot standing (a stop's end) -- else the post itself; the last
  // step ends at the end.
  std::vector<std::size_t> bound(posted_at.size() + 1, last);
  for (std::size_t k = 0; k < posted_at.size(); ++k) {
    const std::size_t to = k + 1 < posted_at.size() ? posted_at[k + 1] : last;
    bound[k] = posted_at[k];
    const auto walks = [&](std::size_t i) {
      return s[i].state == firmware::State::walking || s[i].state == firmware::State::stopping;
    };
    for (std::size_t i = posted_at[k]; i <= to; ++i) {
      // A direct switch: the new gait's cycle count starts again once the switch sequence ends.
      if (i > posted_at[k] && walks(i) && walks(i - 1) && s[i].cycle < s[i - 1].cycle) {
        bound[k] = i;
        break;
      }
      if (s[i].stage == firmware::Stage::entry) {
        bound[k] = i > 0 ? i - 1 : i;
        break;
      }
      if (s[i].state == firmware::State::standing) {
        bound[k] = i;
        break;
      }
    }
  }
  double straight_turn = 0;
  std::int64_t straight_cycles = 0;
  for (std::size_t k = 0; k < posted_at.size(); ++k) {
    const ScriptStep& st = script.steps[k];
    StepResult sr;
    sr.line = st.line;
    sr.command = st.command;
    sr.reply = replies[k];
    const std::size_t a = bound[k], b = std::max(bound[k], bound[k + 1]);
    // Between the stand poses only this step's gait walks (before a is the previous one's stop).
    for (std::size_t i = a; i <= b; ++i) {
      if (s[i].state == firmware::State::walking || s[i].state == firmware::State::stopping) {
        sr.cycles = std::max(sr.cycles, s[i].cycle);
      }
    }
    // The gait: what the step's command named (drive's choice is in its reply's CoreCommand).
    if (st.parsed.kind == control::CommandKind::walk) sr.gait = st.parsed.gait;
    if (st.parsed.kind == control::CommandKind::drive) {
      std::string unused;
      const CoreCommand c = firmware::drive_core_command(set, st.parsed, trim_deg, 0, &unused);
      sr.gait = c.gait;
    }
    if (sr.gait.empty()) sr.cycles = 0;
    const int gi = sr.gait.empty() ? -1 : tables::find_gait(set, sr.gait.c_str());
    if (gi >= 0) {
      sr.commanded_dx_m = static_cast<double>(sr.cycles) * set.gaits[gi]->step_m[0];
      sr.commanded_yaw_rad = static_cast<double>(sr.cycles) * set.gaits[gi]->rotation_rad;
    }
    const double h = s[a].yaw_rad;
    const double ex = s[b].com_m[0] - s[a].com_m[0], ey = s[b].com_m[1] - s[a].com_m[1];
    sr.dx_m = std::cos(h) * ex + std::sin(h) * ey;
    sr.dy_m = -std::sin(h) * ex + std::cos(h) * ey;
    double yaw = 0;
    for (std::size_t i = a + 1; i <= b; ++i) yaw += wrap(s[i].yaw_rad - s[i - 1].yaw_rad);
    sr.dyaw_rad = yaw;
    sr.start_t_s = s[a].t_s;
    sr.end_t_s = s[b].t_s;
    if (gi >= 0 && set.gaits[gi]->rotation_rad == 0 && set.gaits[gi]->step_m[0] != 0 && sr.cycles > 0) {
      straight_turn += sr.dyaw_rad;
      straight_cycles += sr.cycles;
    }
    r.steps.push_back(sr);
  }
  r.start_com_m[0] = s[first_sample].com_m[0];
  r.start_com_m[1] = s[first_sample].com_m[1];
  r.end_com_m[0] = s[last].com_m[0];
  r.end_com_m[1] = s[last].com_m[1];
  r.closure_m = std::hypot(r.end_com_m[0] - r.start_com_m[0], r.end_com_m[1] - r.start_com_m[1]);
  double yaw = 0;
  bool tilted = false;
  for (std::size_t i = first_sample + 1; i <= last; ++i) {
    yaw += wrap(s[i].yaw_rad - s[i - 1].yaw_rad);
    const bool t = is_falling(s[i], sim.config());
    if (t && !tilted) ++r.falls;
    tilted = t;
  }
  r.heading_change_rad = yaw;
  double side = 0;
  int sides = 0;
  for (const StepResult& sr : r.steps) {
    const int gi = sr.gait.empty() ? -1 : tables::find_gait(set, sr.gait.c_str());
    // Straight lines only: an arc's chord is a corner, not a side.
    if (gi < 0 || sr.cycles == 0 || std::fabs(set.gaits[gi]->step_m[0]) < 1e-3 || set.gaits[gi]->rotation_rad != 0) continue;
    side += std::hypot(sr.dx_m, sr.dy_m);
    ++sides;
  }
  r.mean_side_m = sides ? side / sides : 0.0;
  r.straight_trim_deg_per_cycle = straight_cycles ? -units::deg_from_rad(straight_turn / static_cast<double>(straight_cycles))
                                                  : std::numeric_limits<double>::quiet_NaN();
  const std::string reason = sim.core().safety().reason();
  if (!reason.empty()) r.problems.push_back("fault: " + reason);
  r.completed = ok && standing && posted_at.size() == script.steps.size() && reason.empty();
  return r;
}

std::string format_script_result(const ScriptResult& r) {
  std::ostringstream o;
  char buf[512];
  o << "script " << r.file << ": " << r.steps.size() << " steps, " << (r.completed ? "completed" : "NOT completed") << "\n";
  for (const std::string& p : r.problems) o << "  problem: " << p << "\n";
  for (const StepResult& s : r.steps) {
    std::snprintf(buf, sizeof buf, "  line %-3d %-22s t %7.1f..%7.1f s", s.line, s.command.c_str(), s.start_t_s, s.end_t_s);
    o << buf;
    if (!s.gait.empty()) {
      std::snprintf(buf, sizeof buf, "  %s x%lld: progress %+.4f m (commanded %+.4f), lateral %+.4f m, turn %+.1f deg (commanded %+.1f",
                    s.gait.c_str(), static_cast<long long>(s.cycles), s.dx_m, s.commanded_dx_m, s.dy_m,
                    units::deg_from_rad(s.dyaw_rad), units::deg_from_rad(s.commanded_yaw_rad));
      o << buf;
      if (s.commanded_yaw_rad != 0) {
        std::snprintf(buf, sizeof buf, ", %.0f %%", 100.0 * s.dyaw_rad / s.commanded_yaw_rad);
        o << buf;
      }
      o << ")";
    } else {
      std::snprintf(buf, sizeof buf, "  moved %+.4f m, turn %+.1f deg", std::hypot(s.dx_m, s.dy_m), units::deg_from_rad(s.dyaw_rad));
      o << buf;
    }
    o << "\n";
  }
  std::snprintf(buf, sizeof buf,
                "  CoM start (%+.4f, %+.4f) m, end (%+.4f, %+.4f) m: closure error %.4f m; heading change %+.1f deg\n",
                r.start_com_m[0], r.start_com_m[1], r.end_com_m[0], r.end_com_m[1], r.closure_m,
                units::deg_from_rad(r.heading_change_rad));
  o << buf;
  if (r.mean_side_m > 0) {
    std::snprintf(buf, sizeof buf, "  mean straight side %.4f m: closure %.0f %% of it\n", r.mean_side_m,
                  100.0 * r.closure_m / r.mean_side_m);
    o << buf;
  }
  if (std::isfinite(r.straight_trim_deg_per_cycle)) {
    std::snprintf(buf, sizeof buf,
                  "  heading trim that would cancel the straight steps' drift: %+.2f deg per cycle (calib trim %.2f)\n",
                  r.straight_trim_deg_per_cycle, r.straight_trim_deg_per_cycle);
    o << buf;
  }
  o << "  falls " << r.falls << "\n";
  return o.str();
}

std::string write_script_plot(const ScriptResult& r, const std::string& dir, std::string* why) {
  {
    std::ofstream f(dir + "/script_steps.csv");
    f << "line,start_t_s,end_t_s,gait,cycles,progress_m,commanded_progress_m,lateral_m,turn_deg,commanded_turn_deg\n";
    char buf[256];
    for (const StepResult& s : r.steps) {
      std::snprintf(buf, sizeof buf, "%d,%.3f,%.3f,%s,%lld,%.6f,%.6f,%.6f,%.4f,%.4f\n", s.line, s.start_t_s, s.end_t_s,
                    s.gait.c_str(), static_cast<long long>(s.cycles), s.dx_m, s.commanded_dx_m, s.dy_m,
                    units::deg_from_rad(s.dyaw_rad), units::deg_from_rad(s.commanded_yaw_rad));
      f << buf;
    }
    if (!f) {
      if (why) *why = "cannot write " + dir + "/script_steps.csv";
      return "";
    }
  }
  char title[160];
  std::snprintf(title, sizeof title, "%s: CoM path (W, top view), closure error %.1f mm", r.file.c_str(), r.closure_m * 1e3);
  std::ofstream gp(dir + "/script_path.gp");
  gp << "# generated by crawl6-sim --script, do not edit: gnuplot script_path.gp (in this directory)\n"
     << "set datafile separator ','\nset key outside right\nset grid\n"
     << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo size 1000,900 } else { set terminal png size 1000,900 }\n"
     << "set output 'script_path.png'\nset title '" << title << "' noenhanced\n"
     << "set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n"
     << "plot 'sim.csv' every ::1 using 14:15 with lines lw 2 title 'CoM', \\\n"
     << "     '' every ::1 using 17:18 with dots title 'foot 1', '' every ::1 using 22:23 with dots title 'foot 2', \\\n"
     << "     '' every ::1 using 27:28 with dots title 'foot 3', '' every ::1 using 32:33 with dots title 'foot 4', \\\n"
     << "     '<echo \"" << r.start_com_m[0] << "," << r.start_com_m[1] << "\"' using 1:2 with points pt 7 ps 2 title 'start', \\\n"
     << "     '<echo \"" << r.end_com_m[0] << "," << r.end_com_m[1] << "\"' using 1:2 with points pt 5 ps 2 title 'end'\n";
  gp.close();
  const std::string cmd = "cd '" + dir + "' && gnuplot script_path.gp > script_gnuplot.log 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    if (why) *why = "gnuplot failed (exit " + std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1) + ", see " + dir + "/script_gnuplot.log)";
    return "";
  }
  return dir + "/script_path.png";
}

}  // namespace crawl6::host_sim

namespace crawl6::host_sim {

int run_script_and_report(Simulation& sim, const DriveScript& script, double heading_trim_deg_per_cycle,
                          const std::string& out_dir, bool plots) {
  const ScriptResult r = run_drive_script(sim, script, heading_trim_deg_per_cycle);
  make_directories(out_dir);
  write_csv(sim, out_dir + "/sim.csv");
  const std::string text = format_script_result(r);
  {
    std::ofstream f(out_dir + "/script_summary.txt");
    f << text;
  }
  std::printf("%s", text.c_str());
  std::printf("outputs:  %s/sim.csv, %s/script_summary.txt\n", out_dir.c_str(), out_dir.c_str());
  if (plots) {
    std::string why;
    std::vector<std::string> pngs = write_plots(out_dir, &why);
    const std::string path = pngs.empty() ? "" : write_script_plot(r, out_dir, &why);
    if (path.empty()) {
      std::printf("plots:    not written: %s\n", why.c_str());
    } else {
      std::printf("plots:    %s", path.c_str());
      for (const std::string& p : pngs) std::printf(" %s", p.c_str());
      std::printf("\n");
    }
  }
  return r.completed && r.falls == 0 ? 0 : 1;
}

}  // namespace crawl6::host_sim
