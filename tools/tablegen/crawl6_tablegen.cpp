// crawl6-tablegen: selects gaits from the search and writes the daemon's compiled-in gait tables.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "gait/search/config_table.h"
#include "tools/tablegen/calibration_check.h"
#include "tools/tablegen/tablegen.h"
// After the tablegen headers: its namespace crawl6::tools::gait would hide crawl6::gait in them.
#include "tools/gait/progress.h"

namespace tg = crawl6::tools::tablegen;

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Temp file + rename, so an interrupted run never leaves half a source file.
void write_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << text;
    if (!out.flush()) throw std::runtime_error("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + tmp + " to " + path);
}

// select's and switches' progress on stderr: one line per stage (the gaits, then the switches).
struct StageProgress {
  std::map<std::string, std::unique_ptr<crawl6::tools::gait::ProgressLine>> lines;
  void operator()(const char* what, std::size_t done, std::size_t total) {
    auto& line = lines[what];
    if (!line)
      line = std::make_unique<crawl6::tools::gait::ProgressLine>(stderr, what, total,
                                                                 isatty(fileno(stderr)) != 0);
    if (done == total) line->finish(done);
    else line->update(done);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crawl6-tablegen: turn gait-search results into the daemon's compiled-in gait tables.\n"
               "  select:   run the path/spin/arc search for the gaits of a requests file (tables/gaits.json) on a\n"
               "            configuration table (crawl6-gait configs) and record the chosen gaits in a\n"
               "            selection file (tables/selection.json); a candidate crawl6d would refuse under the\n"
               "            calibration (--calibration, default the shipped one) is skipped for the next\n"
               "  switches: replan only the selection's direct gait-to-gait switches, each the quickest\n"
               "            at the sequences' pace (select's last step)\n"
               "  generate: rebuild every trajectory from the selection and the robot description and write\n"
               "            the C++ table source (tables/generated/builtin_tables.cpp); --check compares instead"};
  app.require_subcommand(1);
  std::string robot = "gait/robots/reference.json", configs, requests = "tables/gaits.json",
              selection = "tables/selection.json", out = "tables/generated/builtin_tables.cpp";
  int k = 50, threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool check = false;
  tg::GenerateOptions gopt;

  CLI::App* sel = app.add_subcommand("select", "search the gaits and write the selection file");
  sel->add_option("--robot", robot, "robot description JSON")->check(CLI::ExistingFile)->capture_default_str();
  sel->add_option("--configs", configs, "configuration table from `crawl6-gait configs`")->required()->check(CLI::ExistingFile);
  sel->add_option("--requests", requests, "gait requests file: the gaits to search for")
      ->check(CLI::ExistingFile)->capture_default_str();
  sel->add_option("--out", selection, "selection file to write")->capture_default_str();
  sel->add_option("--k", k, "candidates simulated per gait")->check(CLI::Range(1, 10000))->capture_default_str();
  sel->add_option("--threads", threads, "threads")->check(CLI::Range(1, 64));
  std::string ranking = "robust";
  sel->add_option("--ranking", ranking,
                  "candidate order: robust (the worst lift-off margin under +-1 deg servo errors up to "
                  "--edge-threshold-mm, then the worst margin of the cycle under +-1 deg, then the nominal worst "
                  "margin) or nominal (the thesis: average margin); a request's own \"ranking\" overrides it")
      ->check(CLI::IsMember({"robust", "nominal"}))
      ->capture_default_str();
  double edge_mm = gopt.robustness.edge_lift_threshold_m * 1e3;
  sel->add_option("--edge-threshold-mm", edge_mm,
                  "robust ranking: a foot lifting with a margin under +-1 deg below this lifts on an edge")
      ->check(CLI::Range(-50.0, 50.0))
      ->capture_default_str();

  CLI::App* swc = app.add_subcommand("switches", "plan the direct gait-to-gait switches of a selection file's gaits "
                                                 "and write them into it (select does this too)");
  swc->add_option("--robot", robot, "robot description JSON")->check(CLI::ExistingFile)->capture_default_str();
  swc->add_option("--selection", selection, "selection file, rewritten with its switches")
      ->check(CLI::ExistingFile)->capture_default_str();
  swc->add_option("--threads", threads, "threads")->check(CLI::Range(1, 64));
  std::string calibration;
  bool no_calibration_check = false;
  sel->add_option("--calibration", calibration,
                  "check every candidate against this calibration file (crawl6d's start-up check, at the default "
                  "PWM period) and skip the ones crawl6d would refuse; default: the shipped default calibration")
      ->check(CLI::ExistingFile);
  sel->add_flag("--no-calibration-check", no_calibration_check, "skip that check (the tables may then not start)")
      ->excludes("--calibration");
  sel->add_option("--route-goal-s", gopt.route_goal_s,
                  "a transition point whose quickest route lasts longer than this at the sequences' pace gets the "
                  "slower, wider timed search too")
      ->check(CLI::Range(0.5, 60.0))
      ->capture_default_str();
  bool no_switches = false;
  sel->add_flag("--no-switches", no_switches,
                "leave the direct switches out (quicker; plan them later with `switches`)");
  sel->add_option("--spin-starts", gopt.spin_starts, "starts of each spin's off-grid refinement")
      ->check(CLI::Range(1, 1000))->capture_default_str();

  CLI::App* gen = app.add_subcommand("generate", "write (or --check) the C++ gait tables from the selection");
  gen->add_option("--robot", robot, "robot description JSON")->check(CLI::ExistingFile)->capture_default_str();
  gen->add_option("--selection", selection, "selection file")->check(CLI::ExistingFile)->capture_default_str();
  gen->add_option("--out", out, "C++ source to write")->capture_default_str();
  gen->add_flag("--check", check, "do not write: exit 1 if --out differs from what would be generated");
  gen->add_option("--dense", gopt.dense_samples_per_part, "IK samples per third of a step (even)")
      ->check(CLI::Range(4, 2000))->capture_default_str();
  gen->add_option("--max-error-deg", gopt.max_interp_error_deg, "interpolation budget vs the dense trajectory")
      ->check(CLI::Range(1e-6, 1.0))->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  try {
    const crawl6::gait::RobotDescription d = crawl6::gait::load_robot_description(robot);
    const crawl6::gait::Kinematics kin(d);
    if (sel->parsed()) {
      crawl6::gait::search::LoadOptions lo;
      lo.expect_robot_hash = d.content_hash;
      const crawl6::gait::search::ConfigTable table = crawl6::gait::search::load_table(configs, lo);
      const std::vector<tg::GaitRequest> wanted = tg::requests_from_json(read_file(requests), requests);
      std::vector<std::string> notes;
      crawl6::gait::search::parse_ranking(ranking.c_str(), &gopt.ranking);
      gopt.robustness.edge_lift_threshold_m = edge_mm * 1e-3;
      tg::CandidateCheck check;
      tg::CalibrationCheck cal;
      if (!no_calibration_check) {
        cal = calibration.empty() ? tg::shipped_calibration_check() : tg::calibration_check_from_file(calibration);
        std::cerr << "crawl6-tablegen: checking candidates against " << cal.source << " (PWM period "
                  << cal.period_us << " us)\n";
        check = [&cal](const tg::GeneratedSet& set, std::string* why) { return tg::fits_calibration(set, cal, why); };
      }
      StageProgress progress;
      const tg::Selection s = tg::select_gaits(kin, table, wanted, k, threads, gopt, &notes, check, std::ref(progress), !no_switches);
      for (const auto& n : notes) std::cerr << "crawl6-tablegen: " << n << "\n";
      for (const auto& g : s.gaits) {
        std::cerr << "  " << g.name << " (ranked " << crawl6::gait::search::ranking_name(g.ranking)
                  << "): average margin " << g.avg_margin_m * 1e3 << " mm, min " << g.min_margin_m * 1e3 << " mm\n";
        std::cerr << "    " << tg::robustness_line(g.name, g.robustness, gopt.robustness) << "\n";
      }
      write_file(selection, tg::selection_to_json(s));
      std::cerr << "wrote " << selection << " (" << s.gaits.size() << " gaits)\n";
      return 0;
    }
    if (swc->parsed()) {
      tg::Selection s = tg::selection_from_json(read_file(selection), selection);
      std::vector<std::string> notes;
      StageProgress progress;
      s.switches = tg::plan_switches(kin, s, gopt, &notes, threads, std::ref(progress));
      for (const auto& n : notes) std::cerr << "crawl6-tablegen: " << n << "\n";
      for (const auto& w : s.switches)
        std::cerr << "  " << w.from << " TP" << w.from_tp << " -> " << w.to << " TP" << w.to_tp << ": " << w.route.size()
                  << " moves\n";
      write_file(selection, tg::selection_to_json(s));
      std::cerr << "wrote " << selection << " (" << s.switches.size() << " switches)\n";
      return 0;
    }
    const std::string sel_text = read_file(selection);
    const tg::Selection s = tg::selection_from_json(sel_text, selection);
    const tg::GeneratedSet set = tg::generate(kin, s, gopt, robot, selection, sel_text);
    for (const auto& g : set.gaits) {
      std::cerr << "  " << g.spec.name << ": " << g.keys.keyframes << " keyframes (max error " << g.keys.max_error_deg
                << " deg), entry to TP" << g.entry_transition << " feet";
      for (int f : g.entry.foot_order) std::cerr << " " << f;
      std::cerr << " (" << g.entry.poses.size() << " poses, " << g.entry.segment_s * (g.entry.poses.size() - 1)
                << " s, min margin " << g.entry.min_margin_m * 1e3 << " mm); exits";
      for (const auto& e : g.exit)
        std::cerr << " " << (e.poses.empty() ? std::string("-") : std::to_string(e.segment_s * (e.poses.size() - 1)));
      std::cerr << " s\n";
    }
    const std::string src = tg::emit_cpp(set);
    if (check) {
      std::string have;
      try {
        have = read_file(out);
      } catch (const std::exception&) {
      }
      if (have != src) {
        std::cerr << "crawl6-tablegen: " << out << " is out of date: regenerate with `make tables`\n";
        return 1;
      }
      std::cerr << out << " is up to date\n";
      return 0;
    }
    write_file(out, src);
    std::cerr << "wrote " << out << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "crawl6-tablegen: " << e.what() << "\n";
    return 1;
  }
}
