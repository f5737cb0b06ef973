// Tests of tables/interpolate: exact at keyframes, C1 everywhere, accuracy order, sequences.
#include <cmath>

#include "tables/interpolate.h"
#include "tests/firmware/core_fixture.h"
#include "tests/support/test_helpers.h"  // last: its fail() macro clashes with member names

using namespace crawl6;
using tables::JointSample;

static void passes_through_every_keyframe_exactly(void**) {
  test::WaveFixture f;
  JointSample s;
  for (std::size_t k = 0; k < test::kWaveKeyframes; ++k) {
    tables::sample_gait(f.wave, static_cast<double>(k) / test::kWaveKeyframes, &s);
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      assert_near(s.angle_rad[j], f.keyframes[k].angle_rad[j], 1e-15);
    }
  }
  // Phase 1 and -1 wrap to keyframe 0.
  tables::sample_gait(f.wave, 1.0, &s);
  assert_near(s.angle_rad[0], f.keyframes[0].angle_rad[0], 1e-15);
  tables::sample_gait(f.wave, -1.0, &s);
  assert_near(s.angle_rad[3], f.keyframes[0].angle_rad[3], 1e-15);
}

static void value_and_slope_are_continuous_across_keyframes_and_the_wrap(void**) {
  test::WaveFixture f;
  const double eps = 1e-9;
  JointSample left, right;
  for (std::size_t k = 0; k <= test::kWaveKeyframes; ++k) {
    const double ph = static_cast<double>(k) / test::kWaveKeyframes;
    tables::sample_gait(f.wave, ph - eps, &left);
    tables::sample_gait(f.wave, ph + eps, &right);
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      assert_near(left.angle_rad[j], right.angle_rad[j], 1e-8);
      // A kink would show as an O(1) jump in slope; C1 leaves O(eps * curvature).
      assert_near(left.rate_rad_per_arg[j], right.rate_rad_per_arg[j], 1e-5);
    }
  }
}

static void rate_is_the_derivative_of_the_angle(void**) {
  test::WaveFixture f;
  JointSample a, b, m;
  const double h = 1e-6;
  for (double ph = 0.013; ph < 1.0; ph += 0.07) {
    tables::sample_gait(f.wave, ph - h, &a);
    tables::sample_gait(f.wave, ph + h, &b);
    tables::sample_gait(f.wave, ph, &m);
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      const double fd = (b.angle_rad[j] - a.angle_rad[j]) / (2 * h);
      assert_near(fd, m.rate_rad_per_arg[j], 1e-6);
    }
  }
}

// Max error against the exact sinusoid for n keyframes.
static double max_error_rad(std::size_t n) {
  tables::Pose kf[96];
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t j = 0; j < tables::kJoints; ++j) kf[k].angle_rad[j] = test::wave_angle_rad(j, double(k) / n);
  }
  double worst = 0;
  JointSample s;
  for (int i = 0; i < 5000; ++i) {
    const double ph = i / 5000.0;
    tables::sample_periodic(kf, n, ph, &s);
    for (std::size_t j = 0; j < tables::kJoints; ++j) {
      worst = std::fmax(worst, std::fabs(s.angle_rad[j] - test::wave_angle_rad(j, ph)));
    }
  }
  return worst;
}

static void error_shrinks_with_the_cube_of_the_keyframe_spacing(void**) {
  const double e24 = max_error_rad(24);
  const double e48 = max_error_rad(48);
  const double e96 = max_error_rad(96);
  // Catmull-Rom is third-order: halving the spacing divides the error by ~8.
  assert_true(e24 / e48 > 6.5 && e24 / e48 < 9.5);
  assert_true(e48 / e96 > 6.5 && e48 / e96 < 9.5);
  // 0.2 rad amplitude, 96 keyframes: well inside the 0.01 deg table target.
  assert_true(e96 < 0.01 * test::kPi / 180);
  assert_true(e24 < 1e-3);
}

static void sequence_starts_and_ends_on_its_poses_at_rest(void**) {
  test::WaveFixture f;
  JointSample s;
  const double dur = tables::sequence_duration_s(f.entry);
  assert_near(dur, 1.0, 1e-15);
  tables::sample_sequence(f.entry, 0.0, &s);
  for (std::size_t j = 0; j < tables::kJoints; ++j) {
    assert_true(s.angle_rad[j] == f.entry_poses[0].angle_rad[j]);
    assert_true(s.rate_rad_per_arg[j] == 0.0);
  }
  tables::sample_sequence(f.entry, dur, &s);
  for (std::size_t j = 0; j < tables::kJoints; ++j) {
    assert_near(s.angle_rad[j], f.entry_poses[2].angle_rad[j], 1e-15);
    assert_near(s.rate_rad_per_arg[j], 0.0, 1e-15);
  }
  // Middle pose exact, slope continuous across it; clamped beyond the ends.
  tables::sample_sequence(f.entry, 0.5, &s);
  assert_near(s.angle_rad[2], f.entry_poses[1].angle_rad[2], 1e-15);
  JointSample l, r;
  tables::sample_sequence(f.entry, 0.5 - 1e-9, &l);
  tables::sample_sequence(f.entry, 0.5 + 1e-9, &r);
  assert_near(l.rate_rad_per_arg[4], r.rate_rad_per_arg[4], 1e-5);
  tables::sample_sequence(f.entry, 7.0, &s);
  assert_near(s.angle_rad[1], f.entry_poses[2].angle_rad[1], 1e-15);
  tables::sample_sequence(f.entry, -3.0, &s);
  assert_true(s.angle_rad[1] == f.entry_poses[0].angle_rad[1]);
}

static void sequence_end_tangents_are_the_given_rates(void**) {
  test::WaveFixture f;
  double start[6], end[6];
  tables::gait_rate_at_keyframe(f.wave, 0, end);
  for (int j = 0; j < 6; ++j) {
    start[j] = 0.1 * j;
    // Rate of the exact curve at phase 0 over the 2 s default period; a central difference over
    // 1/24 cycle underestimates it by 1 - sin(h)/h = 1.1% of 0.63 rad/s.
    assert_near(end[j], test::wave_rate_per_cycle(j, 0.0) / 2.0, 0.012 * 0.63);
  }
  JointSample s;
  const double dur = tables::sequence_duration_s(f.entry);
  tables::sample_sequence(f.entry, 0.0, &s, start, end);
  for (int j = 0; j < 6; ++j) assert_near(s.rate_rad_per_arg[j], start[j], 1e-12);
  tables::sample_sequence(f.entry, dur, &s, start, end);
  for (int j = 0; j < 6; ++j) {
    assert_near(s.rate_rad_per_arg[j], end[j], 1e-12);
    assert_near(s.angle_rad[j], f.entry_poses[2].angle_rad[j], 1e-15);  // poses still exact
  }
}

static void max_rate_matches_the_exact_curve(void**) {
  test::WaveFixture f;
  const double exact = test::kWaveAmpRad * 2 * test::kPi;
  const double got = tables::max_rate_per_cycle(f.wave);
  assert_true(std::fabs(got - exact) / exact < 0.02);
}

static void slew_moves_at_most_one_step_per_call(void**) {
  double cur[3] = {0.0, 1.0, 0.5};
  const double tgt[3] = {1.0, 0.0, 0.52};
  assert_false(tables::slew_toward(cur, tgt, 0.1, 3));
  assert_near(cur[0], 0.1, 1e-15 && std::fabs(cur[1] - 0.9) < 1e-15 && cur[2] == 0.52);
  for (int i = 0; i < 20; ++i) tables::slew_toward(cur, tgt, 0.1, 3);
  assert_true(tables::slew_toward(cur, tgt, 0.1, 3));
  assert_true(cur[0] == 1.0 && cur[1] == 0.0);
}

// A reversed sequence (poses stored once, played last to first) gives the same angles and rates,
// bit for bit, as the stored reversed copy, at any time and with either end's rate given.
static void a_reversed_sequence_samples_bit_for_bit_as_its_reversed_copy(void**) {
  test::WaveFixture f;
  constexpr std::size_t kPoses = 7;
  tables::Pose copy[kPoses];
  for (std::size_t i = 0; i < kPoses; ++i) copy[i] = f.keyframes[kPoses - 1 - i];
  const tables::PoseSequence stored{"copy", copy, kPoses, 0.3};
  const tables::PoseSequence reversed{"reversed", f.keyframes, kPoses, 0.3, true};
  double start_rate[tables::kJoints], end_rate[tables::kJoints];
  for (std::size_t j = 0; j < tables::kJoints; ++j) {
    start_rate[j] = 0.1 * static_cast<double>(j) - 0.2;
    end_rate[j] = -0.05 * static_cast<double>(j) + 0.1;
  }
  const double dur = tables::sequence_duration_s(reversed);
  assert_true(dur == tables::sequence_duration_s(stored));
  for (int i = -3; i <= 603; ++i) {  // a little before the start and past the end too
    const double t = dur * i / 600.0;
    for (int rates = 0; rates < 2; ++rates) {
      JointSample a, b;
      tables::sample_sequence(reversed, t, &a, rates ? start_rate : nullptr, rates ? end_rate : nullptr);
      tables::sample_sequence(stored, t, &b, rates ? start_rate : nullptr, rates ? end_rate : nullptr);
      for (std::size_t j = 0; j < tables::kJoints; ++j) {
        if (a.angle_rad[j] != b.angle_rad[j] || a.rate_rad_per_arg[j] != b.rate_rad_per_arg[j]) {
          fail_msg("t %.6f joint %zu: reversed %.17g (%.17g), copy %.17g (%.17g)", t, j, a.angle_rad[j], a.rate_rad_per_arg[j],
                   b.angle_rad[j], b.rate_rad_per_arg[j]);
        }
      }
    }
  }
  for (std::size_t i = 0; i < kPoses; ++i) assert_true(&tables::sequence_pose(reversed, i) == &f.keyframes[kPoses - 1 - i]);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(passes_through_every_keyframe_exactly),
      cmocka_unit_test(value_and_slope_are_continuous_across_keyframes_and_the_wrap),
      cmocka_unit_test(rate_is_the_derivative_of_the_angle),
      cmocka_unit_test(error_shrinks_with_the_cube_of_the_keyframe_spacing),
      cmocka_unit_test(sequence_starts_and_ends_on_its_poses_at_rest),
      cmocka_unit_test(sequence_end_tangents_are_the_given_rates),
      cmocka_unit_test(max_rate_matches_the_exact_curve),
      cmocka_unit_test(slew_moves_at_most_one_step_per_call),
      cmocka_unit_test(a_reversed_sequence_samples_bit_for_bit_as_its_reversed_copy),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
