// Route replay: plays a route's foot moves through the IK, every sample checked (feasible, clear of
// self-collision, statically stable), for the planners' verification and for the sequences.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gait/statics.h"
#include "tools/tablegen/route_check.h"
#include "tools/tablegen/routes.h"

namespace crawl6::tools::tablegen {

using gait::IkResult;
using gait::Kinematics;

namespace {

Eigen::Vector3d centre_of(const search::Vec3& p, double r) { return {p.x, p.y, p.z + r}; }

search::Vec2 xy_of(const Eigen::Vector3d& v) { return {v.x(), v.y()}; }

}  // namespace

Attempt simulate_route(const Kinematics& kin, const IkResult& start, const Route& route, double lift_m, int m,
                       double min_margin_m, std::size_t* failed_move, const std::vector<std::vector<double>>* schedule) {
  const gait::RobotDescription& d = kin.description();
  const double radius = d.rod.foot_radius_m;
  Attempt a;
  IkResult stance = start, prev = start;
  a.samples.push_back(to_pose(start.q_rad));
  for (std::size_t mv = 0; mv < route.size(); ++mv) {
    const int leg = route[mv].foot - 1;
    const search::Vec2 from = xy_of(stance.foot_centre_world_m(leg));
    search::CycleMotion motion;
    motion.step_m = {route[mv].to_m.x - from.x, route[mv].to_m.y - from.y};
    motion.lift_height_m = lift_m;
    const int per_move = schedule ? static_cast<int>((*schedule)[mv].size()) : 3 * m;
    for (int i = 1; i <= per_move; ++i) {
      const double s = schedule ? (*schedule)[mv][i - 1] : static_cast<double>(i) / per_move;
      const IkResult r = kin.solve_step(stance, leg, centre_of(motion.swing_point(from, s), radius), &prev);
      const std::string where = "move " + std::to_string(mv + 1) + " (foot " + std::to_string(leg + 1) + ") at " +
                                std::to_string(s) + ": ";
      std::string bad;
      if (!r.feasible()) bad = r.report.converged ? r.problem() : "IK did not converge";
      else if (!gait::self_clearance(d, r.legs).ok) bad = "self-collision clearance";
      else if (i < per_move) {
        const double margin = gait::stability(d, r).sp[leg].margin_m;
        a.min_margin_m = std::min(a.min_margin_m, margin);
        if (margin < min_margin_m - 1e-9)
          bad = "CoM outside the support triangle by " + std::to_string(-margin * 1e3) + " mm";
      }
      if (!bad.empty()) {
        a.failure = where + bad;
        if (failed_move) *failed_move = mv;
        return a;
      }
      a.samples.push_back(to_pose(r.q_rad));
      prev = r;
    }
    stance = prev;  // the swing foot is down at `to`: a four-feet stance again
  }
  a.ok = true;
  return a;
}

std::vector<std::vector<double>> paced_schedule(const std::vector<Pose6>& dense, std::size_t moves, int m,
                                                double dt_s, double max_rate_rad_s) {
  const std::size_t per = static_cast<std::size_t>(3 * m);
  if (dense.size() != moves * per + 1) throw std::runtime_error("paced_schedule: the replay is not 3 m samples a move");
  std::vector<std::vector<double>> out;
  std::vector<double> t_s(per + 1);  // time at each dense sample of the move
  for (std::size_t mv = 0; mv < moves; ++mv) {
    // Each dense step lasts its base share of the move or as long as its fastest joint needs at
    // the rate, whichever is longer: only the fast part of a move (mostly the traverse) slows.
    t_s[0] = 0.0;
    for (std::size_t i = 0; i < per; ++i) {
      const double step = max_abs_diff(dense[mv * per + i], dense[mv * per + i + 1]);
      t_s[i + 1] = t_s[i] + std::max(dt_s, step / max_rate_rad_s);
    }
    // Whole sample steps: n >= the move's time, spread evenly, so no sample step is longer than
    // dt_s in the move's own time and the replay at dt_s a sample is at most that fast.
    const int n = std::max(3 * m, static_cast<int>(std::ceil(t_s[per] / dt_s - 1e-9)));
    std::vector<double> s_of(static_cast<std::size_t>(n));
    std::size_t i = 0;
    for (int k = 1; k <= n; ++k) {
      const double t = t_s[per] * k / n;
      while (i + 1 < per && t_s[i + 1] < t) ++i;
      const double u = std::clamp((t - t_s[i]) / (t_s[i + 1] - t_s[i]), 0.0, 1.0);
      s_of[static_cast<std::size_t>(k - 1)] = (static_cast<double>(i) + u) / static_cast<double>(per);
    }
    s_of.back() = 1.0;
    out.push_back(std::move(s_of));
  }
  return out;
}

GeneratedSequence play_route(const Kinematics& kin, const IkResult& start, const Route& route, double lift_m, int m,
                             double min_margin_m, std::string* failure, const std::vector<std::vector<double>>* schedule) {
  GeneratedSequence out;
  Attempt a = simulate_route(kin, start, route, lift_m, m, min_margin_m, nullptr, schedule);
  if (!a.ok) {
    if (failure) *failure = a.failure;
    return out;
  }
  out.poses = std::move(a.samples);
  if (out.poses.size() == 1) out.poses.push_back(out.poses.front());  // nothing to move: hold
  out.min_margin_m = route.empty() ? 0.0 : a.min_margin_m;
  for (const FootMove& mv : route) out.foot_order.push_back(mv.foot);
  return out;
}

double paced_duration_s(const Kinematics& kin, const IkResult& start, const Route& route, double lift_m,
                        const GenerateOptions& opt, std::string* failure) {
  const int m = opt.dense_samples_per_part / 2;
  const double dt_s = opt.move_duration_s / (3.0 * m);
  const GeneratedSequence uniform = play_route(kin, start, route, lift_m, m, opt.min_sequence_margin_m, failure);
  if (uniform.poses.empty()) return -1.0;
  double samples = 0;
  for (const std::vector<double>& move : paced_schedule(uniform.poses, route.size(), m, dt_s, opt.max_sequence_rate_rad_s))
    samples += static_cast<double>(move.size());
  return samples * dt_s;
}

IkResult stance_of(const Kinematics& kin, const std::array<search::Vec2, search::kFeet>& feet, const std::string& what) {
  std::array<Eigen::Vector2d, 4> xy;
  for (int i = 0; i < 4; ++i) xy[i] = {feet[i].x, feet[i].y};
  IkResult r = kin.solve_stance(gait::feet_on_floor(xy, kin.description().rod.foot_radius_m));
  if (!r.feasible()) throw std::runtime_error(what + ": the stance does not solve (" + r.problem() + ")");
  return r;
}

}  // namespace crawl6::tools::tablegen
