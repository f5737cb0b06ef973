// Campaign runs, their CSV rows, the checkpoint, and the per-gait summary and histograms.
#include "host_sim/campaign/campaign.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "host_sim/output.h"
#include "host_sim/scenario.h"
#include "host_sim/simulation.h"
#include "units/units.h"

namespace crawl6::host_sim::campaign {
namespace {

std::string fmt(double v, int decimals = 3) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// Columns of the perturbation (what was drawn), then of the result.
const char* const kResultColumns[] = {
    "completed",        "cycles",         "progress_min_pct",  "progress_mean_pct", "progress_max_pct",
    "heading_drift_deg_per_cycle",        "lateral_drift_mm_per_cycle",           "foot_slid_mm",
    "tipping_s",        "tipping_pct",    "tipping_depth_mm",  "body_contact_samples", "body_clearance_mm",
    "unplanned_lifts",  "unplanned_lift_mm", "tilt_excess_deg", "max_tilt_deg",     "falls",
    "success",          "failed"};

// One metric of the summary: its column and which end is the worst.
struct Metric {
  const char* column;
  enum Worst { kMin, kMax, kAbs } worst;
};
const Metric kSummaryMetrics[] = {
    {"progress_min_pct", Metric::kMin},          {"progress_max_pct", Metric::kMax},
    {"heading_drift_deg_per_cycle", Metric::kAbs}, {"lateral_drift_mm_per_cycle", Metric::kAbs},
    {"foot_slid_mm", Metric::kMax},              {"tipping_pct", Metric::kMax},
    {"tipping_depth_mm", Metric::kMax},          {"unplanned_lifts", Metric::kMax},
    {"tilt_excess_deg", Metric::kMax},           {"max_tilt_deg", Metric::kMax},
    {"body_clearance_mm", Metric::kMin},         {"falls", Metric::kMax}};

std::string sanitize(std::string s) {
  for (char& c : s) {
    if (c == ',' || c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

std::runtime_error io_error(const std::string& what, const std::string& path) {
  return std::runtime_error(what + " " + path + ": " + std::strerror(errno));
}

// "key=value;key=value" -> map (values may hold '=' but not ';').
std::map<std::string, std::string> fields_of(const std::string& canonical) {
  std::map<std::string, std::string> out;
  for (const std::string& f : split(canonical, '|')) {
    const std::size_t eq = f.find('=');
    if (eq != std::string::npos) out[f.substr(0, eq)] = f.substr(eq + 1);
  }
  return out;
}

constexpr const char* kCheckpointPrefix = "# crawl6-campaign checkpoint; ";

}  // namespace

std::string CampaignParams::canonical(const gait::RobotDescription& robot, const tables::TableSet& tables) const {
  std::ostringstream os;
  os.precision(17);
  os << "seed=" << seed << "|runs=" << runs << "|cycles=" << cycles << "|period_s=" << period_s
     << "|timestep_s=" << timestep_s << "|gaits=";
  for (std::size_t i = 0; i < gaits.size(); ++i) os << (i ? "," : "") << gaits[i];
  os << "|robot=" << robot.content_hash << "|tables=" << tables.robot_hash << "|perturbation=" << perturbation.canonical();
  return os.str();
}

std::vector<Task> all_tasks(const CampaignParams& p) {
  std::vector<Task> out;
  for (int g = 0; g < static_cast<int>(p.gaits.size()); ++g) {
    for (std::int64_t i = 0; i < p.runs; ++i) out.push_back({g, i});
  }
  return out;
}

std::string csv_header() {
  std::string h = "gait,run,key";
  for (int k = 1; k <= gait::kServoCount; ++k) h += ",offset" + std::to_string(k) + "_deg";
  h += ",friction,jitter_us,lag_ms,deadband_deg,link_max_mm,com_dx_mm,com_dy_mm,com_dz_mm,mass_pct,tilt_deg,tilt_azimuth_deg";
  for (const char* c : kResultColumns) h += std::string(",") + c;
  return h;
}

std::string run_row(const CampaignParams& p, const Task& t, const gait::RobotDescription& robot,
                    const tables::TableSet& tables) {
  const std::string& gait_name = p.gaits[t.gait];
  const Perturbation pert = draw(p.perturbation, p.seed, gait_name, static_cast<std::uint64_t>(t.index));
  std::ostringstream row;
  char key[32];
  std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(pert.key));
  row << gait_name << ',' << t.index << ',' << key;
  for (double v : pert.servo_offset_deg) row << ',' << fmt(v);
  double link_max_mm = 0.0;
  for (double v : pert.link_length_mm) link_max_mm = std::max(link_max_mm, std::abs(v));
  row << ',' << fmt(pert.friction) << ',' << fmt(pert.pulse_jitter_us) << ',' << fmt(pert.servo_lag_ms) << ','
      << fmt(pert.deadband_deg) << ',' << fmt(link_max_mm) << ',' << fmt(pert.base_com_offset_mm[0]) << ','
      << fmt(pert.base_com_offset_mm[1]) << ',' << fmt(pert.base_com_offset_mm[2]) << ',' << fmt(pert.base_mass_pct)
      << ',' << fmt(pert.floor_tilt_deg) << ',' << fmt(pert.floor_tilt_azimuth_deg);

  SimulationConfig config = default_simulation_config(robot);
  config.mjcf.timestep_s = p.timestep_s;
  apply(pert, robot, &config);
  ScenarioConfig sc;
  sc.gait = gait_name;
  sc.cycles = p.cycles;
  sc.period_s = p.period_s;
  Summary s;
  std::string error;
  try {
    MujocoErrorScope mujoco_errors;
    Simulation sim(config, tables);
    s = run_scenario(sim, sc);
  } catch (const std::exception& e) {
    error = sanitize(e.what());
  }
  if (!error.empty()) {
    row << ",0,0";
    for (std::size_t i = 2; i + 2 < std::size(kResultColumns); ++i) row << ",nan";
    row << ",0,error: " << error;
    return row.str();
  }

  // Progress along the commanded step (straight gaits) or turn (spins), % per cycle; heading drift
  // (straight: the turn per cycle; spins: turn minus the commanded turn) and lateral drift
  // (straight: across the step; spins: the centre's displacement) per cycle.
  const double sx = s.commanded_step_m[0], sy = s.commanded_step_m[1];
  const double step_m = std::hypot(sx, sy);
  const bool spin = s.commanded_rotation_rad != 0.0;
  double pmin = std::numeric_limits<double>::quiet_NaN(), pmax = pmin, psum = 0.0, hsum = 0.0, lsum = 0.0;
  for (const CycleFigures& c : s.cycles) {
    double pct = 0.0, lateral_m = 0.0;
    if (spin) {
      pct = 100.0 * c.dyaw_rad / s.commanded_rotation_rad;
      lateral_m = std::hypot(c.dx_m, c.dy_m);
      hsum += units::deg_from_rad(c.dyaw_rad - s.commanded_rotation_rad);
    } else if (step_m > 0) {
      pct = 100.0 * (c.dx_m * sx + c.dy_m * sy) / (step_m * step_m);
      lateral_m = (-c.dx_m * sy + c.dy_m * sx) / step_m;
      hsum += units::deg_from_rad(c.dyaw_rad);
    }
    pmin = std::isnan(pmin) ? pct : std::min(pmin, pct);
    pmax = std::isnan(pmax) ? pct : std::max(pmax, pct);
    psum += pct;
    lsum += lateral_m;
  }
  const double n = static_cast<double>(s.cycles.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double heading = n > 0 ? hsum / n : nan, lateral_mm = n > 0 ? 1e3 * lsum / n : nan;
  std::vector<std::string> failed;
  if (!s.completed) failed.push_back("not completed");
  if (static_cast<std::int64_t>(s.cycles.size()) < p.cycles) failed.push_back("cycles missing");
  if (s.falls > 0) failed.push_back("fall");
  if (s.body_contact_samples > 0) failed.push_back("body contact");
  if (n > 0 && !(pmin >= kMinProgressPct && pmax <= kMaxProgressPct)) failed.push_back(spin ? "turn" : "progress");
  if (!spin && n > 0 && !(std::abs(heading) <= kMaxHeadingDriftDegPerCycle)) failed.push_back("heading");
  std::string failed_text;
  for (const std::string& f : failed) failed_text += (failed_text.empty() ? "" : "; ") + f;
  row << ',' << (s.completed ? 1 : 0) << ',' << s.cycles.size() << ',' << fmt(pmin, 2) << ','
      << fmt(n > 0 ? psum / n : nan, 2) << ',' << fmt(pmax, 2) << ',' << fmt(heading) << ',' << fmt(lateral_mm, 2)
      << ',' << fmt(1e3 * s.max_foot_slid_m, 2) << ',' << fmt(s.tipping_s, 2) << ','
      << fmt(s.walk_s > 0 ? 100.0 * s.tipping_s / s.walk_s : 0.0, 2) << ',' << fmt(1e3 * s.tipping_depth_m, 2) << ','
      << s.body_contact_samples << ',' << fmt(1e3 * s.min_body_clearance_m, 2) << ',' << s.unplanned_lifts << ','
      << fmt(1e3 * s.max_unplanned_lift_m, 2) << ',' << fmt(units::deg_from_rad(s.max_tilt_excess_rad), 2) << ','
      << fmt(units::deg_from_rad(s.max_tilt_rad), 2) << ',' << s.falls << ',' << (failed.empty() ? 1 : 0) << ','
      << sanitize(failed_text);
  return row.str();
}

bool row_key(const std::string& row, std::string* gait, std::int64_t* index) {
  const std::vector<std::string> f = split(row, ',');
  if (f.size() != split(csv_header(), ',').size() || f[0].empty()) return false;
  char* end = nullptr;
  const long long i = std::strtoll(f[1].c_str(), &end, 10);
  if (end == f[1].c_str() || *end != '\0' || i < 0) return false;
  *gait = f[0];
  *index = i;
  return true;
}

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

Checkpoint::Checkpoint(const std::string& path, const std::string& canonical) : path_(path) {
  const std::string header = kCheckpointPrefix + canonical + "\n";
  std::string text;
  if (file_exists(path)) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    text = os.str();
  }
  if (!text.empty()) {
    const std::size_t nl = text.find('\n');
    const std::string first = text.substr(0, nl);
    if (first.rfind(kCheckpointPrefix, 0) != 0) {
      throw std::runtime_error(path + ": not a crawl6-campaign checkpoint (first line: '" + first.substr(0, 80) + "')");
    }
    if (first + "\n" != header) {
      const auto theirs = fields_of(first.substr(std::strlen(kCheckpointPrefix)));
      const auto ours = fields_of(canonical);
      std::string diff;
      for (const auto& [k, v] : ours) {
        const auto it = theirs.find(k);
        const std::string was = it == theirs.end() ? "(missing)" : it->second;
        if (was != v) diff += "\n  " + k + ": checkpoint " + was + ", now " + v;
      }
      throw std::runtime_error(path + ": checkpoint of a campaign with other parameters; resume it with the same "
                               "ones or use another --out directory. Differences:" + diff);
    }
    resumed_ = true;
    // Complete lines only: a run killed mid-write leaves a line without its newline.
    std::size_t complete = text.rfind('\n') + 1;
    std::size_t pos = nl + 1;
    while (pos < complete) {
      const std::size_t e = text.find('\n', pos);
      const std::string row = text.substr(pos, e - pos);
      std::string g;
      std::int64_t i = 0;
      if (!row_key(row, &g, &i)) throw std::runtime_error(path + ": unreadable checkpoint row: '" + row.substr(0, 80) + "'");
      rows_[{g, i}] = row;
      pos = e + 1;
    }
    if (complete < text.size() && ::truncate(path.c_str(), static_cast<off_t>(complete)) != 0) {
      throw io_error("cannot cut the torn last line of", path);
    }
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw io_error("cannot open", path);
  if (!resumed_) {
    if (::write(fd_, header.data(), header.size()) != static_cast<ssize_t>(header.size()) || ::fsync(fd_) != 0) {
      throw io_error("cannot write", path);
    }
  }
}

Checkpoint::~Checkpoint() {
  if (fd_ >= 0) ::close(fd_);
}

void Checkpoint::append(const std::string& row) {
  const std::string line = row + "\n";
  if (::write(fd_, line.data(), line.size()) != static_cast<ssize_t>(line.size()) || ::fsync(fd_) != 0) {
    throw io_error("cannot append to", path_);
  }
  std::string g;
  std::int64_t i = 0;
  if (row_key(row, &g, &i)) rows_[{g, i}] = row;
}

namespace {

// Nearest-rank percentile of sorted values.
double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank > 0 ? rank - 1 : 0)];
}

std::string summary_text(const CampaignParams& p, const std::vector<std::vector<std::string>>& table,
                         const std::vector<std::string>& header) {
  auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::ostringstream os;
  os << "crawl6-campaign: " << p.runs << " runs per gait, " << p.cycles << " cycles"
     << (p.period_s > 0 ? " at " + fmt(p.period_s, 1) + " s" : std::string(" at each gait's default period"))
     << ", seed " << p.seed << ", time step " << p.timestep_s << " s\n";
  os << "perturbation: " << (p.perturbation.source.empty() ? "(nominal)" : p.perturbation.source) << ": "
     << p.perturbation.canonical() << "\n";
  os << "success = no fall, no body contact, every cycle within " << kMinProgressPct << "-" << kMaxProgressPct
     << " % of the commanded progress (turn for spins), |heading drift| <= " << kMaxHeadingDriftDegPerCycle
     << " deg/cycle for straight gaits, the run completed\n";
  for (const std::string& g : p.gaits) {
    std::vector<const std::vector<std::string>*> rows;
    for (const auto& r : table) {
      if (r[0] == g) rows.push_back(&r);
    }
    int ok = 0;
    std::map<std::string, int> reasons;
    for (const auto* r : rows) {
      ok += (*r)[col("success")] == "1" ? 1 : 0;
      for (const std::string& why : split((*r)[col("failed")], ';')) {
        std::string w = why;
        while (!w.empty() && w.front() == ' ') w.erase(w.begin());
        if (!w.empty()) ++reasons[w.rfind("error:", 0) == 0 ? "error" : w];
      }
    }
    os << "\n" << g << ": " << rows.size() << " runs, " << ok << " succeeded ("
       << fmt(rows.empty() ? 0.0 : 100.0 * ok / static_cast<double>(rows.size()), 1) << " %)";
    if (!reasons.empty()) {
      os << "; failed by:";
      for (const auto& [w, count] : reasons) os << " " << w << " " << count;
    }
    os << "\n";
    char line[256];
    std::snprintf(line, sizeof line, "  %-28s %10s %10s %10s %10s\n", "metric", "median", "p10", "p90", "worst");
    os << line;
    for (const Metric& m : kSummaryMetrics) {
      std::vector<double> v;
      for (const auto* r : rows) {
        const double x = std::strtod((*r)[col(m.column)].c_str(), nullptr);
        if (!std::isnan(x)) v.push_back(x);
      }
      std::sort(v.begin(), v.end());
      double worst = std::numeric_limits<double>::quiet_NaN();
      if (!v.empty()) {
        worst = m.worst == Metric::kMin ? v.front() : v.back();
        if (m.worst == Metric::kAbs) worst = std::abs(v.front()) > std::abs(v.back()) ? v.front() : v.back();
      }
      std::snprintf(line, sizeof line, "  %-28s %10s %10s %10s %10s\n", m.column, fmt(percentile(v, 0.5), 2).c_str(),
                    fmt(percentile(v, 0.1), 2).c_str(), fmt(percentile(v, 0.9), 2).c_str(), fmt(worst, 2).c_str());
      os << line;
    }
  }
  return os.str();
}

void write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw io_error("cannot create", path);
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw io_error("cannot write", path);
}

// One PNG per gait: histograms of the worst cycle's progress, heading drift, tipping and the fall
// test's tilt from the plan, from runs.csv.
bool write_plots(const std::string& dir, const CampaignParams& p, const std::vector<std::string>& header,
                 std::string* why) {
  auto col = [&](const char* name) {
    return 1 + static_cast<int>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::ostringstream gp;
  gp << "# generated by crawl6-campaign, do not edit: gnuplot plots.gp (in this directory)\n"
        "set datafile separator ','\nset style fill solid 0.5\nset grid\nset key off\n"
        "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo size 1200,900 } else { set terminal png "
        "size 1200,900 }\n"
        "set termoption noenhanced\n"  // gait names have underscores
        "bin(x, w) = w * floor(x / w + 0.5)\n";
  struct Hist {
    const char* column;
    const char* title;
    double width;
  };
  const Hist hists[] = {{"progress_min_pct", "progress of the worst cycle (turn for spins), % of the commanded", 5.0},
                        {"heading_drift_deg_per_cycle", "heading drift, deg/cycle (spins: turn - commanded)", 0.5},
                        {"tipping_pct", "time tipping, % of the walk", 1.0},
                        {"tilt_excess_deg", "largest tilt from the planned attitude, deg", 1.0}};
  std::vector<std::string> pngs;
  for (const std::string& g : p.gaits) {
    gp << "set output 'hist_" << g << ".png'\nset multiplot layout 2,2 title '" << g << ": " << p.runs
       << " runs (runs.csv)'\n";
    for (const Hist& h : hists) {
      gp << "set title '" << h.title << "'\nset ylabel 'runs'\nset boxwidth " << 0.9 * h.width << "\n"
         << "plot 'runs.csv' every ::1 using (strcol(1) eq '" << g << "' ? bin($" << col(h.column) << ", " << h.width
         << ") : NaN):(1.0) smooth frequency with boxes\n";
    }
    gp << "unset multiplot\n";
    pngs.push_back(dir + "/hist_" + g + ".png");
  }
  write_file(dir + "/plots.gp", gp.str());
  const int rc = std::system(("cd '" + dir + "' && gnuplot plots.gp > gnuplot.log 2>&1").c_str());
  if (rc != 0) {
    *why = "gnuplot failed (exit " + std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1) + ", see " + dir +
           "/gnuplot.log; install gnuplot-nox)";
    return false;
  }
  return true;
}

}  // namespace

std::string format_progress(std::uint64_t done, std::uint64_t total, double elapsed_s) {
  char buf[160];
  const double pct = total ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0;
  const double per_min = elapsed_s > 0 ? 60.0 * static_cast<double>(done) / elapsed_s : 0.0;
  int n = std::snprintf(buf, sizeof buf, "runs %llu/%llu  %5.1f%%  %.1f runs/min", static_cast<unsigned long long>(done),
                        static_cast<unsigned long long>(total), pct, per_min);
  if (done > 0 && done < total && per_min > 0) {
    const long long eta_s = std::llround(60.0 * static_cast<double>(total - done) / per_min);
    std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "  ETA %lld:%02lld:%02lld", eta_s / 3600,
                  eta_s / 60 % 60, eta_s % 60);
  }
  return buf;
}

std::string write_outputs(const std::string& dir, const CampaignParams& p, const std::vector<std::string>& rows,
                          bool no_plots, std::string* plots_why) {
  make_directories(dir);
  const std::vector<std::string> header = split(csv_header(), ',');
  std::vector<std::vector<std::string>> table;
  std::string csv = csv_header() + "\n";
  for (const std::string& r : rows) {
    table.push_back(split(r, ','));
    csv += r + "\n";
  }
  write_file(dir + "/runs.csv", csv);
  const std::string summary = summary_text(p, table, header);
  write_file(dir + "/summary.txt", summary);
  if (plots_why) plots_why->clear();
  if (!no_plots) {
    std::string why;
    if (!write_plots(dir, p, header, &why) && plots_why) *plots_why = why;
  }
  return summary;
}

}  // namespace crawl6::host_sim::campaign
