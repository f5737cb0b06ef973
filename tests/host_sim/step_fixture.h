// TEST FIXTURE, NOT A GAIT FROM THE GAIT SEARCH: "step in place", solved here with the whole-robot
// IK so the host simulation can be tested end to end before generated crawl/spin tables exist.
//
// Each leg in turn (order 1, 3, 4, 2) lifts its foot straight up by lift_m * sin^2(pi s), s = 0..1,
// and puts it back where it was; the other three feet stay put (Kinematics::solve_step). Lifting a
// foot tilts the base away from it, which moves the CoM into the other three feet's triangle
// (about lift / 2 margin), so the step is statically stable. Transition points = the home pose
// between steps (all four feet down); entry and exit are two-pose sequences stand -> stand.
#pragma once

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "gait/kinematics.h"
#include "tables/gait_table.h"

namespace crawl6::test {

constexpr std::size_t kStepKeyframes = 12;  // per step
constexpr std::size_t kStepFixtureKeyframes = 4 * kStepKeyframes;
constexpr int kStepOrder[4] = {0, 2, 3, 1};  // legs 1, 3, 4, 2 (0-based)

struct StepInPlaceFixture {
  std::string robot_hash;
  tables::Pose keyframes[kStepFixtureKeyframes];
  tables::Pose seq_poses[2];
  tables::PoseSequence entry;
  tables::PoseSequence exit;
  tables::GaitTable gait;
  const tables::GaitTable* gaits[1];
  tables::TableSet set;
  double lift_m;

  explicit StepInPlaceFixture(const gait::Kinematics& kin, double lift = 0.015, double period_s = 4.0)
      : robot_hash(kin.description().content_hash), lift_m(lift) {
    const gait::IkResult& home = kin.home();
    tables::Pose stand{};
    for (std::size_t j = 0; j < tables::kJoints; ++j) stand.angle_rad[j] = kin.description().standing_pose_rad[j];
    for (std::size_t step = 0; step < 4; ++step) {
      const int leg = kStepOrder[step];
      const gait::IkResult* warm = nullptr;
      gait::IkResult previous;
      for (std::size_t j = 0; j < kStepKeyframes; ++j) {
        tables::Pose& p = keyframes[step * kStepKeyframes + j];
        if (j == 0) {
          p = stand;  // transition point: exactly the home pose
          continue;
        }
        const double s = std::sin(3.14159265358979323846 * static_cast<double>(j) / kStepKeyframes);
        const Eigen::Vector3d target = home.foot_centre_world_m(leg) + Eigen::Vector3d(0, 0, lift * s * s);
        const gait::IkResult r = kin.solve_step(home, leg, target, warm);
        if (!r.feasible()) throw std::runtime_error("step fixture: IK infeasible: " + r.problem());
        for (std::size_t k = 0; k < tables::kJoints; ++k) p.angle_rad[k] = r.q_rad[k];
        previous = r;
        warm = &previous;
      }
    }
    seq_poses[0] = stand;
    seq_poses[1] = stand;
    entry = {"step_in_place_entry", seq_poses, 2, 0.5};
    exit = {"step_in_place_exit", seq_poses, 2, 0.5};
    gait = {"step_in_place",
            "TEST FIXTURE: each foot lifts and lands in place (order 1,3,4,2)",
            period_s,
            1.0,
            60.0,
            keyframes,
            kStepFixtureKeyframes,
            {0, kStepKeyframes, 2 * kStepKeyframes, 3 * kStepKeyframes},
            {0.0, 0.0},
            0.0,
            &entry,
            {&exit, &exit, &exit, &exit},
            robot_hash.c_str(),
            "0000000000000000"};
    gaits[0] = &gait;
    tables::JointLimits limits{};
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      limits.min_angle_rad[j] = kin.description().servos[j].min_angle_rad;
      limits.max_angle_rad[j] = kin.description().servos[j].max_angle_rad;
    }
    set = {robot_hash.c_str(), stand, limits, gaits, 1};
  }
  StepInPlaceFixture(const StepInPlaceFixture&) = delete;
  StepInPlaceFixture& operator=(const StepInPlaceFixture&) = delete;
};

}  // namespace crawl6::test
