// Hand-made test fixture (NOT generated from the gait search): a smooth periodic gait whose
// exact curve is known, so interpolation error, stops and sequences can be checked exactly.
//
// Gait "wave": joint j follows c_j + A sin(2 pi phase + psi_j), 24 keyframes, transition points
// at keyframes 0, 6, 12, 18; exits only from transition points 0 and 2 (so a stop near 1 or 3
// must run on). Gait "wave_slow": same curve, period range [4, 40] s, exit only from 0.
#pragma once

#include <cmath>
#include <cstddef>

#include "tables/gait_table.h"
#include "units/units.h"

namespace crawl6::test {

constexpr std::size_t kWaveKeyframes = 24;
constexpr double kWaveAmpRad = 0.2;
using crawl6::units::kPi;

inline double wave_center_rad(std::size_t j) { return -0.1 + 0.04 * static_cast<double>(j); }
inline double wave_psi_rad(std::size_t j) { return 0.7 * static_cast<double>(j); }
// The exact curve the keyframes sample.
inline double wave_angle_rad(std::size_t j, double phase) {
  return wave_center_rad(j) + kWaveAmpRad * std::sin(2 * kPi * phase + wave_psi_rad(j));
}
inline double wave_rate_per_cycle(std::size_t j, double phase) {
  return kWaveAmpRad * 2 * kPi * std::cos(2 * kPi * phase + wave_psi_rad(j));
}

struct WaveFixture {
  tables::Pose keyframes[kWaveKeyframes];
  tables::Pose entry_poses[3];
  tables::Pose exit0_poses[3];
  tables::Pose exit2_poses[2];
  tables::PoseSequence entry;
  tables::PoseSequence exit0;
  tables::PoseSequence exit2;
  tables::GaitTable wave;
  tables::GaitTable wave_slow;
  const tables::GaitTable* gaits[2];
  tables::TableSet set;

  WaveFixture() {
    tables::Pose stand{};
    for (std::size_t j = 0; j < tables::kJoints; ++j) stand.angle_rad[j] = wave_center_rad(j);
    for (std::size_t k = 0; k < kWaveKeyframes; ++k) {
      for (std::size_t j = 0; j < tables::kJoints; ++j) {
        keyframes[k].angle_rad[j] = wave_angle_rad(j, static_cast<double>(k) / kWaveKeyframes);
      }
    }
    tables::Pose mid0{}, mid_exit{};
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      mid0.angle_rad[j] = 0.5 * (stand.angle_rad[j] + keyframes[0].angle_rad[j]) + 0.01;
      mid_exit.angle_rad[j] = 0.5 * (stand.angle_rad[j] + keyframes[0].angle_rad[j]) - 0.01;
    }
    entry_poses[0] = stand;
    entry_poses[1] = mid0;
    entry_poses[2] = keyframes[0];
    exit0_poses[0] = keyframes[0];
    exit0_poses[1] = mid_exit;
    exit0_poses[2] = stand;
    exit2_poses[0] = keyframes[12];
    exit2_poses[1] = stand;
    entry = {"wave_entry", entry_poses, 3, 0.5};
    exit0 = {"wave_exit0", exit0_poses, 3, 0.5};
    exit2 = {"wave_exit2", exit2_poses, 2, 0.5};
    wave = {"wave", "test fixture: sinusoid on every joint", 2.0, 1.0, 20.0, keyframes, kWaveKeyframes,
            {0, 6, 12, 18}, {0.06, 0.0}, 0.0, &entry, {&exit0, nullptr, &exit2, nullptr},
            "0123456789abcdef", "fedcba9876543210"};
    wave_slow = wave;
    wave_slow.name = "wave_slow";
    wave_slow.default_period_s = 8.0;
    wave_slow.min_period_s = 4.0;
    wave_slow.max_period_s = 40.0;
    wave_slow.exit[2] = nullptr;
    gaits[0] = &wave;
    gaits[1] = &wave_slow;
    const tables::JointLimits limits{{-0.5236, -0.5236, -0.5236, -0.5236, -0.5236, -0.5236},
                                     {0.5236, 0.5236, 0.5236, 0.5236, 0.5236, 0.5236}};
    set = {"0123456789abcdef", stand, limits, gaits, 2};
  }
  WaveFixture(const WaveFixture&) = delete;
  WaveFixture& operator=(const WaveFixture&) = delete;
};

}  // namespace crawl6::test
