// crawl6-gait paths / spin / plot: path evaluation of the best candidates, spinning gaits, and the
// PNG figures (gnuplot scripts written next to their data, then run).
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/path_eval.h"
#include "gait/search/sample_eval.h"
#include "tools/gait/commands.h"
#include "tools/tablegen/robustness_report.h"
#include "tools/tablegen/selection_json.h"
#include "units/units.h"

namespace search = crawl6::gait::search;

namespace crawl6::tools::gait {
namespace {

std::ofstream open_out(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out.precision(9);
  return out;
}

void make_dir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) throw std::runtime_error(dir + ": cannot create directory");
}

// One row per time sample: the joint trajectory of Figs. 3.19-3.20.
void write_trajectory(const search::PathResult& p, const std::string& path) {
  std::ofstream out = open_out(path);
  out << "cycle_phase,step,swing_foot,q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,com_x_m,com_y_m,margin_m,tipping,"
         "swing_x_m,swing_y_m,swing_z_m\n";
  for (const search::PathSample& s : p.samples) {
    out << s.cycle_phase << ',' << s.step + 1 << ',' << s.swing_foot;
    for (double q : s.q_rad) out << ',' << q;
    out << ',' << s.com_xy_m.x << ',' << s.com_xy_m.y << ',' << s.margin_m << ',' << (s.tipping ? 1 : 0) << ','
        << s.swing_foot_m.x << ',' << s.swing_foot_m.y << ',' << s.swing_foot_m.z << '\n';
  }
}

std::string feet_of(const search::PathResult& p) {
  char buf[200];
  const auto& f = p.initial_feet_m;
  std::snprintf(buf, sizeof buf, "(%.4f %.4f) (%.4f %.4f) (%.4f %.4f) (%.4f %.4f)", f[0].x, f[0].y, f[1].x, f[1].y,
                f[2].x, f[2].y, f[3].x, f[3].y);
  return buf;
}

// Summary CSV and console table; returns the index of the best feasible path or -1.
int report_paths(const std::vector<search::PathResult>& paths, const std::string& csv, const char* title) {
  std::ofstream out = open_out(csv);
  out << "rank,initial,beta_rad,centre_x_m,centre_y_m,feasible,avg_margin_m,avg_margin_tip_zero_m,min_margin_m,tipping_fraction,"
         "transition_margin_m,min_clearance_m,closure_error_rad,meets_avg_margin,robust_worst_margin_m,robust_min_liftoff_margin_m,"
         "edge_lifts,feet,failure\n";
  int feasible = 0, meets = 0;
  for (size_t i = 0; i < paths.size(); ++i) {
    const search::PathResult& p = paths[i];
    out << i + 1 << ',' << p.initial << ',' << p.motion.beta_rad << ',' << p.motion.centre_m.x << ','
        << p.motion.centre_m.y << ',' << p.feasible << ',' << p.avg_margin_m << ',' << p.avg_margin_tip_zero_m
        << ',' << p.min_margin_m << ',' << p.tipping_fraction << ',' << p.transition_margin_m << ','
        << p.min_clearance_m << ',' << p.closure_error_rad << ',' << p.meets_avg_margin << ',';
    if (p.robustness.evaluated)
      out << p.robustness.robust_worst_margin_m << ',' << p.robustness.robust_min_liftoff_margin_m << ','
          << p.robustness.edge_lifts;
    else
      out << ",,";
    out << ",\"" << feet_of(p)
        << "\",\"" << p.failure << "\"\n";
    feasible += p.feasible;
    meets += p.feasible && p.meets_avg_margin;
  }
  std::printf("%s: %zu candidates, %d with a feasible path, %d of them with average margin >= 0.02 m\n", title,
              paths.size(), feasible, meets);
  int best_tip_zero = -1;
  for (size_t i = 0; i < paths.size(); ++i) {
    if (paths[i].feasible &&
        (best_tip_zero < 0 || paths[i].avg_margin_tip_zero_m > paths[best_tip_zero].avg_margin_tip_zero_m)) {
      best_tip_zero = static_cast<int>(i);
    }
  }
  for (size_t i = 0; i < std::min<size_t>(paths.size(), 5); ++i) {
    const search::PathResult& p = paths[i];
    std::printf("  %zu. %s avg %.4f m (tipping as zero %.4f m), min %.4f m, tipping %.0f%%, closure %.1e rad, "
                "feet %s%s%s\n",
                i + 1, p.feasible ? "ok  " : "FAIL", p.avg_margin_m, p.avg_margin_tip_zero_m, p.min_margin_m,
                100 * p.tipping_fraction, p.closure_error_rad, feet_of(p).c_str(), p.failure.empty() ? "" : ": ",
                p.failure.c_str());
    if (p.robustness.evaluated)
      std::printf("     under +-1 deg: worst margin %.4f m, lift-off >= %.4f m (nominal %.4f m), %d edge lift(s)\n",
                  p.robustness.robust_worst_margin_m, p.robustness.robust_min_liftoff_margin_m,
                  p.robustness.min_liftoff_margin_m, p.robustness.edge_lifts);
  }
  if (best_tip_zero >= 0) {
    std::printf("  best with tipping counted as zero: rank %d, %.4f m\n", best_tip_zero + 1,
                paths[best_tip_zero].avg_margin_tip_zero_m);
  }
  std::printf("  summary: %s\n", csv.c_str());
  return paths.empty() || !paths[0].feasible ? -1 : 0;
}

search::PathOptions path_options(int samples_per_part, const std::string& ranking) {
  search::PathOptions o;
  o.samples_per_part = samples_per_part;
  if (!search::parse_ranking(ranking.c_str(), &o.ranking))
    throw std::invalid_argument("--ranking: robust or nominal, got \"" + ranking + "\"");
  return o;
}

void add_ranking_option(CLI::App* c, std::string* ranking) {
  c->add_option("--ranking", *ranking,
                "candidate order: robust (the worst lift-off margin under +-1 deg servo errors up to 0 mm, then the "
                "worst margin of the cycle under +-1 deg, then the nominal worst margin) or nominal (average margin)")
      ->check(CLI::IsMember({"robust", "nominal"}))
      ->capture_default_str();
}

search::SpinObjective spin_objective(const std::string& name) {
  return name == "lift"          ? search::SpinObjective::lift
         : name == "transitions" ? search::SpinObjective::transitions
         : name == "liftoff"     ? search::SpinObjective::liftoff
                                 : search::SpinObjective::cycle;
}

void run_gnuplot(const std::string& script) {
  const std::string cmd = "gnuplot '" + script + "'";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("`" + cmd + "` failed (is gnuplot-nox installed?)");
  std::printf("  %s\n", script.c_str());
}

}  // namespace

void add_path_options(CLI::App* c, PathsArgs* a) {
  c->add_option("--configs", a->configs, "configuration table")->required();
  c->add_option("--robot", a->robot, "robot description (the table must be made for it)")->required();
  c->add_option("--gait", a->gait, "gait sequence, e.g. 1342");
  c->add_option("--step", a->step, "step vector in grid steps 'mx,my'");
  c->add_option("--k", a->k, "candidates to simulate (best transition margins)")->check(CLI::Range(1, 100000));
  c->add_option("--lift", a->lift_height_m, "swing height h in m")->check(CLI::Range(0.001, 0.2));
  c->add_option("--samples-per-part", a->samples_per_part, "time samples per lift/traverse/lower")
      ->check(CLI::Range(2, 1000));
  c->add_option("--trajectories", a->trajectories, "write joint trajectories of this many best paths")
      ->check(CLI::Range(0, 100000));
  c->add_option("--threads", a->threads, "threads")->check(CLI::Range(1, 64));
  c->add_option("--out-dir", a->out_dir, "where paths.csv and trajectory_*.csv go");
  add_ranking_option(c, &a->ranking);
}

void add_spin_options(CLI::App* c, SpinArgs* a) {
  c->add_option("--configs", a->configs, "configuration table (initial layouts)")->required();
  c->add_option("--robot", a->robot, "robot description (the table must be made for it)")->required();
  c->add_option("--beta-deg", a->beta_deg, "rotation angles per step to search, degrees")
      ->check(CLI::Range(0.5, 45.0))
      ->delimiter(',');
  c->add_option("--centre-steps", a->centre_steps, "also try rotation centres up to this many grid steps from the origin")
      ->check(CLI::Range(0, 4));
  c->add_option("--k", a->k, "layouts to simulate per direction")->check(CLI::Range(1, 100000));
  c->add_option("--lift", a->lift_height_m, "swing height h in m")->check(CLI::Range(0.001, 0.2));
  c->add_option("--samples-per-part", a->samples_per_part, "time samples per lift/traverse/lower")
      ->check(CLI::Range(2, 1000));
  c->add_option("--refine", a->refine_starts,
                 "also refine each angle off the grid (feet 2-4 and centre free) from this many starts, "
                 "maximising the worst margin of the cycle")
      ->check(CLI::Range(1, 100000));
  c->add_option("--objective", a->objective,
                "what --refine maximises: cycle (worst margin of the whole cycle, path feasible), liftoff (the "
                "thesis criterion at the transitions, path feasible), lift (thesis criterion, no path), transitions "
                "(lift-off and touch-down margins, no path)")
      ->check(CLI::IsMember({"cycle", "liftoff", "lift", "transitions"}));
  c->add_flag("--centre-on-body", a->centre_on_body,
              "--refine: rotate about the base's floor point at the first transition (turn on the spot) "
              "instead of a free centre");
  c->add_option("--threads", a->threads, "threads")->check(CLI::Range(1, 64));
  c->add_option("--out-dir", a->out_dir, "where spin_*.csv go");
  add_ranking_option(c, &a->ranking);
}

void add_arc_options(CLI::App* c, ArcArgs* a) {
  c->add_option("--configs", a->configs, "configuration table (initial layouts)")->required();
  c->add_option("--robot", a->robot, "robot description (the table must be made for it)")->required();
  c->add_option("--gait", a->gait, "crawl sequence, e.g. 1342 (forward), 1243 (backward); starts with foot 1")
      ->capture_default_str();
  c->add_option("--step", a->step, "step 'mx,0' in grid steps along the body's x axis (the arc's chord per cycle)")
      ->capture_default_str();
  c->add_option("--turn-deg", a->turn_deg, "turns per cycle to search, degrees; each to the left and to the right")
      ->check(CLI::Range(0.1, 45.0))
      ->delimiter(',');
  c->add_option("--k", a->k, "grid layouts to simulate per turn (0: no grid search)")->check(CLI::Range(0, 100000));
  c->add_option("--refine", a->refine_starts, "refinement starts off the grid per turn (0: none)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  c->add_option("--objective", a->objective, "what --refine maximises (see `spin --objective`)")
      ->check(CLI::IsMember({"cycle", "liftoff", "lift", "transitions"}))
      ->capture_default_str();
  c->add_option("--lift", a->lift_height_m, "swing height h in m")->check(CLI::Range(0.001, 0.2));
  c->add_option("--samples-per-part", a->samples_per_part, "time samples per lift/traverse/lower")
      ->check(CLI::Range(2, 1000));
  c->add_option("--threads", a->threads, "threads")->check(CLI::Range(1, 64));
  c->add_option("--out-dir", a->out_dir, "where arc_*.csv go");
  add_ranking_option(c, &a->ranking);
}

void add_robustness_options(CLI::App* c, RobustnessArgs* a) {
  c->add_option("--robot", a->robot, "robot description the selection was made for")->check(CLI::ExistingFile)->capture_default_str();
  c->add_option("--selection", a->selection, "selection file (crawl6-tablegen select)")->check(CLI::ExistingFile)->capture_default_str();
  c->add_option("--servo-error-deg", a->servo_error_deg, "half-width of the error box on every servo")
      ->check(CLI::Range(1e-3, 10.0))->capture_default_str();
  c->add_option("--edge-threshold-mm", a->edge_threshold_mm,
                "a foot lifts on an edge when its lift-off margin under the error box is below this")
      ->check(CLI::Range(-50.0, 50.0))->capture_default_str();
}

void add_plot_options(CLI::App* c, PlotArgs* a) {
  c->add_option("--configs", a->configs, "configuration table (feasibility map, Fig. 3.8)");
  c->add_option("--samples", a->samples_csv, "CSV from `samples --csv` (Figs. 3.15, 3.17)");
  c->add_option("--trajectory", a->trajectory_csv, "trajectory CSV from `paths` or `spin` (Figs. 3.19, 3.20)");
  c->add_option("--gait", a->gait, "gait of the sample maps");
  c->add_option("--foot", a->foot, "foot moved over its grid in the feasibility map")->check(CLI::Range(2, 4));
  c->add_option("--sample", a->sample, "initial configuration index for the transition maps (Fig. 3.18)");
  c->add_option("--step", a->step, "step vector of --sample in grid steps 'mx,my'");
  c->add_option("--out-dir", a->out_dir, "where the .dat, .gp and .png files go");
}

int run_paths(const PathsArgs& a) {
  const search::ConfigTable t = load_checked(a.configs, a.robot);
  const crawl6::gait::Kinematics kin(crawl6::gait::load_robot_description(a.robot));
  const search::GaitSequence gait = search::parse_gait(a.gait);
  const search::StepVector step = parse_step(a.step);
  make_dir(a.out_dir);
  const auto paths = search::evaluate_paths(kin, t, gait, step, a.k, path_options(a.samples_per_part, a.ranking), a.threads,
                                            a.lift_height_m);
  char title[120];
  std::snprintf(title, sizeof title, "paths of gait %s, step (%.4f, %.4f) m, h = %.3f m", a.gait.c_str(),
                step.mx * t.id.grid.spacing_m, step.my * t.id.grid.spacing_m, a.lift_height_m);
  report_paths(paths, a.out_dir + "/paths.csv", title);
  for (int i = 0; i < std::min<int>(a.trajectories, static_cast<int>(paths.size())); ++i) {
    if (!paths[i].feasible) break;
    const std::string p = a.out_dir + "/trajectory_" + std::to_string(i + 1) + ".csv";
    write_trajectory(paths[i], p);
    std::printf("  joint trajectory: %s\n", p.c_str());
  }
  return 0;
}

int run_spin(const SpinArgs& a) {
  const search::ConfigTable t = load_checked(a.configs, a.robot);
  const crawl6::gait::Kinematics kin(crawl6::gait::load_robot_description(a.robot));
  make_dir(a.out_dir);
  std::vector<search::Vec2> centres;
  for (int ix = -a.centre_steps; ix <= a.centre_steps; ++ix) {
    for (int iy = -a.centre_steps; iy <= a.centre_steps; ++iy) {
      centres.push_back({ix * t.id.grid.spacing_m, iy * t.id.grid.spacing_m});
    }
  }
  struct Dir {
    const char* name;
    const char* gait;
    double sign;
  };
  for (const Dir& d : {Dir{"anticlockwise", "1234", 1.0}, Dir{"clockwise", "1432", -1.0}}) {
    std::vector<double> betas;
    for (double deg : a.beta_deg) betas.push_back(units::rad_from_deg(d.sign * deg));
    const search::SpinSearch s = search::search_spin(kin, t, search::parse_gait(d.gait), betas, centres, a.k,
                                                     path_options(a.samples_per_part, a.ranking), a.threads, a.lift_height_m);
    char title[200];
    std::snprintf(title, sizeof title, "spin %s [%s]: %zu angles x %zu centres x layouts = %llu trials, %llu with "
                  "feasible transitions", d.name, d.gait, betas.size(), centres.size(),
                  static_cast<unsigned long long>(s.trials), static_cast<unsigned long long>(s.transition_feasible));
    const int best = report_paths(s.paths, a.out_dir + "/spin_" + d.name + ".csv", title);
    if (best >= 0) {
      const search::CycleMotion& m = s.paths[best].motion;
      std::printf("  best: beta %.3f deg about (%.4f, %.4f) m\n", units::deg_from_rad(m.beta_rad), m.centre_m.x, m.centre_m.y);
      const std::string p = a.out_dir + "/spin_" + d.name + "_trajectory.csv";
      write_trajectory(s.paths[best], p);
      std::printf("  joint trajectory: %s\n", p.c_str());
    }
    if (a.refine_starts <= 0) continue;
    search::GridCoords centre;
    centre.fill(t.id.grid.n / 2);
    search::SpinRefineOptions ro;
    ro.starts = a.refine_starts;
    ro.centre_on_body = a.centre_on_body;
    search::parse_ranking(a.ranking.c_str(), &ro.pick);
    ro.objective = spin_objective(a.objective);
    std::vector<search::PathResult> refined;
    for (double beta : betas) {
      const search::SpinRefinement r =
          search::refine_spin(kin, t.id.grid.feet_xy_m(centre), search::parse_gait(d.gait), beta, ro,
                              path_options(a.samples_per_part, a.ranking), a.threads, a.lift_height_m);
      std::printf("refined (%s) %s [%s] beta %.3f deg: %s, objective %.4f m (lift-off %.4f, touch-down %.4f), "
                  "%llu evaluations\n",
                  a.objective.c_str(), d.name, d.gait, units::deg_from_rad(beta), r.found ? "feasible" : "none feasible", r.worst_margin_m,
                  r.best.transition_margin_m, r.touchdown_margin_m, static_cast<unsigned long long>(r.evaluations));
      refined.push_back(r.best);
    }
    report_paths(refined, a.out_dir + "/spin_" + d.name + "_refined.csv", "refined (one per angle)");
    for (size_t i = 0; i < refined.size(); ++i) {
      if (!refined[i].feasible) continue;
      const std::string p = a.out_dir + "/spin_" + d.name + "_refined_" + std::to_string(i + 1) + "_trajectory.csv";
      write_trajectory(refined[i], p);
      std::printf("  joint trajectory (beta %.3f deg, centre %.4f %.4f m): %s\n", units::deg_from_rad(refined[i].motion.beta_rad),
                  refined[i].motion.centre_m.x, refined[i].motion.centre_m.y, p.c_str());
    }
  }
  return 0;
}

int run_arc(const ArcArgs& a) {
  const search::ConfigTable t = load_checked(a.configs, a.robot);
  const crawl6::gait::Kinematics kin(crawl6::gait::load_robot_description(a.robot));
  const search::GaitSequence gait = search::parse_gait(a.gait);
  const search::StepVector step = parse_step(a.step);
  if (step.mx == 0 || step.my != 0) throw std::invalid_argument("--step: an arc's step is 'mx,0' with mx != 0, got " + a.step);
  if (gait[0] != 1) throw std::invalid_argument("--gait: an arc's sequence starts with foot 1, got " + a.gait);
  make_dir(a.out_dir);
  search::ArcOptions ao;
  ao.grid_k = a.k;
  ao.refine.starts = a.refine_starts;
  ao.refine.objective = spin_objective(a.objective);
  search::parse_ranking(a.ranking.c_str(), &ao.refine.pick);
  search::GridCoords centre;
  centre.fill(t.id.grid.n / 2);
  const double step_m = step.mx * t.id.grid.spacing_m;
  for (double deg : a.turn_deg) {
    for (double sign : {1.0, -1.0}) {
      const double turn = units::rad_from_deg(sign * deg);
      const search::ArcSearch s = search::search_arc(kin, t, t.id.grid.feet_xy_m(centre), gait, step_m, turn, ao,
                                                     path_options(a.samples_per_part, a.ranking), a.threads,
                                                     a.lift_height_m);
      const std::string name = std::string(step_m > 0 ? "forward" : "backward") + (sign > 0 ? "_left_" : "_right_") +
                               std::to_string(static_cast<int>(std::lround(deg * 10))) + "ddeg";
      const search::Vec2 off = search::arc_centre_offset_m(step_m, turn);
      char title[300];
      std::snprintf(title, sizeof title, "arc %s [%s], step %.4f m, turn %+.2f deg per cycle (centre %+.3f m to the side): "
                    "%llu grid trials, %llu with feasible transitions, %zu simulated; refined %s",
                    name.c_str(), a.gait.c_str(), step_m, sign * deg, off.y,
                    static_cast<unsigned long long>(s.grid_trials), static_cast<unsigned long long>(s.grid_transition_feasible),
                    s.grid_paths, a.refine_starts <= 0 ? "(not run)" : s.refined.found ? "feasible" : "none feasible");
      const int best = report_paths(s.paths, a.out_dir + "/arc_" + name + ".csv", title);
      if (best < 0) continue;
      const search::PathResult& p = s.paths[best];
      const search::TransitionMargins tm = search::transition_margins(kin, p.initial_feet_m, gait, p.motion);
      std::printf("  best: %s, lift-off margin %.2f mm, touch-down %.2f mm\n",
                  p.initial == search::kNoConfig ? "refined off the grid" : ("grid layout " + std::to_string(p.initial)).c_str(),
                  tm.lift_m * 1e3, tm.touchdown_m * 1e3);
      const std::string tp = a.out_dir + "/arc_" + name + "_trajectory.csv";
      write_trajectory(p, tp);
      std::printf("  joint trajectory: %s\n", tp.c_str());
    }
  }
  return 0;
}

int run_robustness(const RobustnessArgs& a) {
  namespace tg = crawl6::tools::tablegen;
  const crawl6::gait::Kinematics kin(crawl6::gait::load_robot_description(a.robot));
  std::ifstream in(a.selection, std::ios::binary);
  if (!in) throw std::runtime_error(a.selection + ": cannot open");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const tg::Selection sel = tg::selection_from_json(text, a.selection);
  if (sel.robot_hash != kin.description().content_hash)
    throw std::runtime_error(a.selection + ": robot_hash " + sel.robot_hash + " is not that of " + a.robot + " (" +
                             kin.description().content_hash + ")");
  search::RobustnessOptions opt;
  opt.servo_error_rad = units::rad_from_deg(a.servo_error_deg);
  opt.edge_lift_threshold_m = a.edge_threshold_mm * 1e-3;
  int failed = 0;
  for (const tg::GaitSpec& g : sel.gaits) {
    std::string why;
    const search::CycleRobustness r = tg::gait_robustness(kin, g, opt, &why);
    std::printf("%s\n", tg::robustness_line(g.name, r, opt).c_str());
    if (!r.evaluated) {
      std::printf("  %s\n", why.c_str());
      ++failed;
    }
  }
  return failed ? 1 : 0;
}

namespace {

// Figs. 3.15 / 3.17 from `samples` CSV rows of --gait: feasible initial configurations and the best
// transition-point margin per step vector.
void plot_sample_maps(const PlotArgs& a) {
  std::ifstream in(a.samples_csv);
  if (!in) throw std::runtime_error(a.samples_csv + ": cannot open");
  std::string line;
  std::getline(in, line);
  // gait,walking_frame_type,mx,my,step_x_m,step_y_m,searchable,reachable,stable,feasible,best_margin_m,best_initial
  std::map<std::pair<double, double>, std::pair<double, double>> cells;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 10 || f[0] != a.gait) continue;
    const double margin = f.size() > 10 && !f[10].empty() ? std::stod(f[10]) : 0.0;
    cells[{std::stod(f[4]), std::stod(f[5])}] = {std::stod(f[9]), margin};
  }
  if (cells.empty()) throw std::runtime_error(a.samples_csv + ": no rows for gait " + a.gait);
  const std::string dat = a.out_dir + "/samples_" + a.gait + ".dat";
  std::ofstream d = open_out(dat);
  double last_x = std::nan("");
  for (const auto& [xy, v] : cells) {
    if (!std::isnan(last_x) && xy.first != last_x) d << '\n';
    last_x = xy.first;
    d << xy.first << ' ' << xy.second << ' ' << v.first << ' ' << v.second << '\n';
  }
  d.close();
  for (const auto& [name, col, label] :
       {std::tuple<std::string, int, std::string>{"feasible", 3, "feasible initial configurations"},
        std::tuple<std::string, int, std::string>{"best_margin", 4, "best transition-point margin [m]"}}) {
    const std::string gp = a.out_dir + "/samples_" + a.gait + "_" + name + ".gp";
    std::ofstream g = open_out(gp);
    g << "# Figs. 3.15 / 3.17: " << label << " per step vector, gait " << a.gait << "\n"
      << "set terminal pngcairo size 900,760\nset output '" << a.out_dir << "/samples_" << a.gait << "_" << name
      << ".png'\nset title '" << label << ", gait [" << a.gait << "]'\nset xlabel 'a_x [m]'\nset ylabel 'a_y [m]'\n"
      << "set size ratio -1\nset palette rgb 33,13,10\nset arrow from 0,0 to 0.12,0.12 nohead dt 2 lc 'green' front\n"
      << "set arrow from 0,0 to 0.12,-0.12 nohead dt 2 lc 'green' front\n"
      << "set arrow from 0,0 to -0.12,0.12 nohead dt 2 lc 'green' front\n"
      << "set arrow from 0,0 to -0.12,-0.12 nohead dt 2 lc 'green' front\n"
      << "plot '" << dat << "' using 1:2:" << col << " with image notitle\n";
    g.close();
    run_gnuplot(gp);
  }
}

// Fig. 3.8: feasibility map of --foot, the other feet at their grid centres.
void plot_feasibility_map(const PlotArgs& a) {
  const search::ConfigTable t = search::load_table(a.configs);
  const search::GridDefinition& g = t.id.grid;
  const int c = g.n / 2;
  const std::string dat = a.out_dir + "/feasibility_foot" + std::to_string(a.foot) + ".dat";
  std::ofstream d = open_out(dat);
  // Fig. 3.8 states: 0 unreachable (IK, limits or clearance), else 1 + the SP bit mask.
  for (int ix = 0; ix < g.n; ++ix) {
    for (int iy = 0; iy < g.n; ++iy) {
      search::GridCoords cc{c, c, c, c, c, c};
      cc[2 * (a.foot - 2)] = ix;
      cc[2 * (a.foot - 2) + 1] = iy;
      const search::ConfigRecord& r = t.records[search::config_index(cc, g.n)];
      const auto feet = g.feet_xy_m(cc);
      const int state = r.has(search::kFeasible) ? 1 + r.in_sp : 0;
      d << feet[a.foot - 1].x << ' ' << feet[a.foot - 1].y << ' ' << state << '\n';
    }
    d << '\n';
  }
  d.close();
  const std::string gp = a.out_dir + "/feasibility_foot" + std::to_string(a.foot) + ".gp";
  std::ofstream s = open_out(gp);
  s << "# Fig. 3.8: feasibility map of foot " << a.foot << ", the other feet at their grid centres\n"
    << "set terminal pngcairo size 800,700\nset output '" << a.out_dir << "/feasibility_foot" << a.foot
    << ".png'\nset title 'foot " << a.foot
    << ": 0 = unreachable, else 1 + mask of support triangles containing the CoM'\n"
    << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset size ratio -1\nset cbrange [0:16]\n"
    << "set palette defined (0 'red', 1 'gray', 4 'yellow', 8 'cyan', 12 'blue', 16 'green')\n"
    << "plot '" << dat << "' using 1:2:3 with image notitle, '' using 1:2:(sprintf('%d', $3)) with labels notitle\n";
  s.close();
  run_gnuplot(gp);
}

// Fig. 3.18: at each transition of initial configuration --sample, the map of the foot that lifts next.
void plot_transition_maps(const PlotArgs& a) {
  if (a.configs.empty()) throw std::runtime_error("--sample needs --configs");
  const search::ConfigTable t = search::load_table(a.configs);
  const search::GridDefinition& g = t.id.grid;
  const search::GaitSequence gait = search::parse_gait(a.gait);
  const search::StepVector step = parse_step(a.step);
  search::Transitions tr;
  if (a.sample >= static_cast<int64_t>(t.records.size()) ||
      !search::transition_indices(static_cast<uint32_t>(a.sample), step, gait, g.n, &tr)) {
    throw std::runtime_error("--sample " + std::to_string(a.sample) + ": its transitions leave the grid");
  }
  const std::string base = a.out_dir + "/transitions_" + std::to_string(a.sample);
  std::ofstream s = open_out(base + ".gp");
  s << "# Fig. 3.18: at each transition, the map of the foot that lifts next (foot 1 is fixed on the grid,\n"
    << "# so for it the foot that just landed): 0 unreachable, 1 reachable, 2 reachable and the next foot can\n"
    << "# lift (CoM in its SP). The square marks the configuration of the gait.\n"
    << "set terminal pngcairo size 1100,1000\nset output '" << base << ".png'\nset multiplot layout 2,2\n"
    << "set size ratio -1\nset cbrange [0:2]\nset palette defined (0 'red', 1 'gray', 2 'green')\nunset colorbox\n";
  for (int k = 0; k < 4; ++k) {
    const int lifts = tr.next_foot[k];
    const int shown = lifts != 1 ? lifts : tr.prev_foot[k];
    const search::GridCoords at = search::grid_coords(tr.index[k], g.n);
    const std::string dat = base + "_" + std::to_string(k + 1) + ".dat";
    std::ofstream d = open_out(dat);
    for (int ix = 0; ix < g.n; ++ix) {
      for (int iy = 0; iy < g.n; ++iy) {
        search::GridCoords cc = at;
        cc[2 * (shown - 2)] = ix;
        cc[2 * (shown - 2) + 1] = iy;
        const search::ConfigRecord& r = t.records[search::config_index(cc, g.n)];
        const int state = !r.has(search::kFeasible) ? 0 : r.in_support(lifts) ? 2 : 1;
        d << g.feet_xy_m(cc)[shown - 1].x << ' ' << g.feet_xy_m(cc)[shown - 1].y << ' ' << state << '\n';
      }
      d << '\n';
    }
    const auto here = g.feet_xy_m(at)[shown - 1];
    s << "set title 'transition " << k + 1 << ": foot " << shown << " map, foot " << lifts << " lifts next'\n"
      << "plot '" << dat << "' using 1:2:3 with image notitle, '-' with points pt 4 ps 3 lw 3 lc 'black' notitle\n"
      << here.x << ' ' << here.y << "\ne\n";
  }
  s << "unset multiplot\n";
  s.close();
  run_gnuplot(base + ".gp");
}

// Figs. 3.19 / 3.20: stability margin and joint angles over one cycle of a `paths` trajectory.
void plot_cycle(const PlotArgs& a) {
  const std::string base = a.out_dir + "/cycle";
  const std::string gp = base + ".gp";
  std::ofstream s = open_out(gp);
  s << "# Figs. 3.19 / 3.20: stability margin and joint angles over one cycle\n"
    << "set datafile separator ','\nset key outside right\nset xlabel 't / T'\nset grid\n"
    << "set terminal pngcairo size 1000,450\nset output '" << base << "_margin.png'\n"
    << "set ylabel 'stability margin [m]'\n"
    << "plot '" << a.trajectory_csv << "' using 1:12 with lines lw 2 title 'margin', "
    << "'' using 1:($13 > 0 ? $12 : 1/0) with points pt 7 ps 0.4 lc 'red' title 'tipping', "
    << "'' using 1:($3 * 0.005) with steps lc 'orange' title 'swing foot x 5 mm'\n"
    << "set output '" << base << "_joints.png'\nset ylabel 'motor angle [rad]'\n"
    << "plot for [j=1:6] '" << a.trajectory_csv << "' using 1:(column(3+j)) with lines lw 2 title sprintf('q%d', j)\n";
  s.close();
  run_gnuplot(gp);
}

}  // namespace

// Writes gnuplot scripts with their data and runs them. Each script is standalone: rerun it with
// `gnuplot <out-dir>/<name>.gp` after editing.
int run_plot(const PlotArgs& a) {
  make_dir(a.out_dir);
  std::printf("figures:\n");
  if (!a.samples_csv.empty()) plot_sample_maps(a);
  if (!a.configs.empty()) plot_feasibility_map(a);
  if (a.sample >= 0) plot_transition_maps(a);
  if (!a.trajectory_csv.empty()) plot_cycle(a);
  return 0;
}

}  // namespace crawl6::tools::gait
