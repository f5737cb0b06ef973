// Tests of gait/search/grid: the grid derived from the reference robot reproduces Table 3.3, the
// index of eq. 3.2, the snake order of Fig. 3.7, chunks, gait sequences, and the index shifting
// of eq. 3.3 against a brute-force walk of the feet on small grids (n = 3..5).
#include <cmath>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <string>

#include "gait/robot_description.h"
#include "gait/search/grid.h"
#include "search_fixtures.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using crawl6::gait::search::testing::brute_force_transitions;

namespace {

template <typename Fn>
void expect_invalid(Fn&& fn, const char* needle) {
  try {
    fn();
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).find(needle) == std::string::npos) fail_msg("message '%s' lacks '%s'", e.what(), needle);
    return;
  }
  fail_msg("no std::invalid_argument (expected '%s')", needle);
}

void reference_robot_gives_table_3_3_grid(void**) {
  const auto robot = crawl6::gait::test::reference();
  const GridDefinition g = make_grid(robot, GridParams{});
  assert_int_equal(g.n, 9);
  // The reference feet stand at +-0.110026 m, so the derived grid is Table 3.3 within 0.1 mm.
  assert_near(g.average_width_m, 0.22, 1e-4);
  assert_near(g.spacing_m, 0.015, 1e-4);
  assert_near(g.foot1_xy_m.x, 0.11, 1e-4);
  assert_near(g.foot1_xy_m.y, 0.11, 1e-4);
  // Table 3.3: x2 in [-0.17, -0.05], y2 in [0.05, 0.17]; x3, y3 in [-0.17, -0.05];
  // x4 in [0.05, 0.17], y4 in [-0.17, -0.05].
  const auto lo = g.feet_xy_m(GridCoords{0, 0, 0, 0, 0, 0});
  const auto hi = g.feet_xy_m(GridCoords{8, 8, 8, 8, 8, 8});
  assert_near(lo[1].x, -0.17, 1e-4); assert_near(hi[1].x, -0.05, 1e-4);
  assert_near(lo[1].y, 0.05, 1e-4);  assert_near(hi[1].y, 0.17, 1e-4);
  assert_near(lo[2].x, -0.17, 1e-4); assert_near(hi[2].x, -0.05, 1e-4);
  assert_near(lo[2].y, -0.17, 1e-4); assert_near(hi[2].y, -0.05, 1e-4);
  assert_near(lo[3].x, 0.05, 1e-4);  assert_near(hi[3].x, 0.17, 1e-4);
  assert_near(lo[3].y, -0.17, 1e-4); assert_near(hi[3].y, -0.05, 1e-4);
  assert_near(lo[0].x, hi[0].x, 1e-12);  // foot 1 never moves
  assert_int_equal(g.config_count(), 531441);
}

void grid_scales_with_another_geometry_and_n(void**) {
  // A robot 1.5 times wider, n = 5: same ratios, spacing = d / (n - 1).
  const double w = 0.33;
  const std::array<Vec2, kFeet> feet{{{w / 2, w / 2}, {-w / 2, w / 2}, {-w / 2, -w / 2}, {w / 2, -w / 2}}};
  GridParams p;
  p.n = 5;
  const GridDefinition g = make_grid(feet, p);
  assert_near(g.average_width_m, w, 1e-9);
  assert_near(g.spacing_m, 0.18 / 4, 1e-9);
  assert_near(g.grid_centre_m(3).x, -w / 2, 1e-9);
  assert_near(g.grid_centre_m(3).y, -w / 2, 1e-9);
  assert_near(g.grid_centre_m(4).x, w / 2, 1e-9);
  p.range_m = 0.08;
  assert_near(make_grid(feet, p).spacing_m, 0.02, 1e-9);
}

void bad_grid_parameters_are_rejected_by_name(void**) {
  const std::array<Vec2, kFeet> feet{{{0.11, 0.11}, {-0.11, 0.11}, {-0.11, -0.11}, {0.11, -0.11}}};
  GridParams p;
  p.n = 1;
  expect_invalid([&] { make_grid(feet, p); }, "n must be in [2, 15], got 1");
  p.n = 16;
  expect_invalid([&] { make_grid(feet, p); }, "got 16");
  p.n = 9;
  p.range_m = 0.5;
  expect_invalid([&] { make_grid(feet, p); }, "grid range d");
  const std::array<Vec2, kFeet> collapsed{};
  expect_invalid([&] { make_grid(collapsed, GridParams{}); }, "average width");
}

void index_follows_eq_3_2_and_round_trips(void**) {
  assert_int_equal(config_index(GridCoords{1, 0, 0, 0, 0, 0}, 9), 59049);
  assert_int_equal(config_index(GridCoords{0, 0, 0, 0, 1, 0}, 9), 9);
  assert_int_equal(config_index(GridCoords{0, 0, 0, 0, 0, 1}, 9), 1);
  assert_int_equal(config_index(GridCoords{8, 8, 8, 8, 8, 8}, 9), 531440);
  for (int n = 2; n <= 5; ++n) {
    uint32_t total = 1;
    for (int i = 0; i < 6; ++i) total *= static_cast<uint32_t>(n);
    for (uint32_t I = 0; I < total; ++I) assert_int_equal(config_index(grid_coords(I, n), n), I);
  }
}

void snake_visits_each_configuration_once_one_step_apart(void**) {
  for (int n = 2; n <= 6; ++n) {
    uint64_t total = 1;
    for (int i = 0; i < 6; ++i) total *= static_cast<uint64_t>(n);
    std::vector<uint8_t> seen(total, 0);
    GridCoords prev = snake_coords(0, n);
    for (int d = 0; d < 6; ++d) assert_int_equal(prev[d], 0);
    seen[config_index(prev, n)] = 1;
    for (uint64_t k = 1; k < total; ++k) {
      const GridCoords c = snake_coords(k, n);
      int diff = 0;
      for (int d = 0; d < 6; ++d) {
        assert_true(c[d] >= 0 && c[d] < n);
        diff += std::abs(c[d] - prev[d]);
      }
      if (diff != 1) fail_msg("n=%d k=%llu: %d grid steps from the previous configuration", n,
                              static_cast<unsigned long long>(k), diff);
      const uint32_t I = config_index(c, n);
      assert_false(seen[I]);
      seen[I] = 1;
      prev = c;
    }
  }
}

void chunks_tile_the_snake_independently_of_threads(void**) {
  for (int n : {2, 3, 9}) {
    const auto chunks = snake_chunks(n);
    assert_int_equal(chunks.size(), static_cast<size_t>(n * n));
    uint64_t at = 0;
    for (const Chunk& c : chunks) {
      assert_int_equal(c.begin, at);
      assert_true(c.end > c.begin);
      at = c.end;
    }
    uint64_t total = 1;
    for (int i = 0; i < 6; ++i) total *= static_cast<uint64_t>(n);
    assert_int_equal(at, total);
  }
}

void gait_sequences_and_the_reduction_of_fig_3_3(void**) {
  const auto& all = all_gait_sequences();
  assert_int_equal(all.size(), 6);
  std::set<std::string> names;
  for (const auto& g : all) names.insert(gait_name(g));
  assert_int_equal(names.size(), 6);
  assert_true(is_crossing_gait(parse_gait("1342")));
  assert_true(is_crossing_gait(parse_gait("[1,3,2,4]")));
  assert_true(is_crossing_gait(parse_gait("1243")));
  assert_true(is_crossing_gait(parse_gait("1423")));
  assert_false(is_crossing_gait(parse_gait("1234")));
  assert_false(is_crossing_gait(parse_gait("1432")));
  expect_invalid([] { parse_gait("2134"); }, "must be one of");
  expect_invalid([] { parse_gait("1344"); }, "1344");
  // [1,3,4,2] walking forward, left, backward, right is [1,3,4,2], [1,4,2,3], [1,2,4,3], [1,3,2,4]
  // in the walking frame: the four crossing gaits are one gait turned by 90 degrees.
  const GaitSequence lateral = parse_gait("1342");
  assert_string_equal(gait_name(walking_frame_type(lateral, 4, 0)).c_str(), "1342");
  assert_string_equal(gait_name(walking_frame_type(lateral, 4, 3)).c_str(), "1342");
  assert_string_equal(gait_name(walking_frame_type(lateral, 4, 4)).c_str(), "1342");
  assert_string_equal(gait_name(walking_frame_type(lateral, 0, 4)).c_str(), "1423");
  assert_string_equal(gait_name(walking_frame_type(lateral, -4, 1)).c_str(), "1243");
  assert_string_equal(gait_name(walking_frame_type(lateral, 1, -4)).c_str(), "1324");
  assert_string_equal(gait_name(walking_frame_type(lateral, 4, -4)).c_str(), "1324");
  // Rotary gaits do not change type with direction.
  for (int mx = -3; mx <= 3; ++mx) {
    for (int my = -3; my <= 3; ++my) {
      assert_string_equal(gait_name(walking_frame_type(parse_gait("1234"), mx, my)).c_str(), "1234");
      assert_string_equal(gait_name(walking_frame_type(parse_gait("1432"), mx, my)).c_str(), "1432");
    }
  }
  std::set<std::string> types;
  for (int mx = -3; mx <= 3; ++mx) {
    for (int my = -3; my <= 3; ++my) types.insert(gait_name(walking_frame_type(lateral, mx, my)));
  }
  assert_int_equal(types.size(), 4);
  assert_int_equal(all_step_vectors(9).size(), 17u * 17u);
}

void index_shifting_matches_brute_force_on_small_grids(void**) {
  for (int n = 3; n <= 5; ++n) {
    uint32_t total = 1;
    for (int i = 0; i < 6; ++i) total *= static_cast<uint32_t>(n);
    const uint32_t stride = n == 5 ? 7 : 1;  // n = 5: a spread subset keeps qemu runs short
    uint64_t on_grid = 0, checked = 0;
    for (const GaitSequence& g : all_gait_sequences()) {
      for (const StepVector& a : all_step_vectors(n)) {
        uint64_t count = 0;
        for (uint32_t I = 0; I < total; I += stride) {
          std::array<uint32_t, 4> want{};
          Transitions got;
          const bool ok_want = brute_force_transitions(I, a, g, n, &want);
          const bool ok_got = transition_indices(I, a, g, n, &got);
          ++checked;
          if (ok_want != ok_got) fail_msg("n=%d I=%u a=(%d,%d) g=%s: on-grid %d vs %d", n, I, a.mx, a.my,
                                          gait_name(g).c_str(), ok_want, ok_got);
          if (!ok_got) continue;
          ++count;
          for (int k = 0; k < 4; ++k) {
            assert_int_equal(got.index[k], want[k]);
            assert_int_equal(got.next_foot[k], g[k]);
            assert_int_equal(got.prev_foot[k], g[(k + 3) % 4]);
          }
          // The fourth step closes the cycle on the initial configuration.
          const int f = g[3];
          const int64_t last = static_cast<int64_t>(got.index[3]) + a.mx * std::pow(n, 9 - 2 * f) +
                               a.my * std::pow(n, 8 - 2 * f);
          assert_int_equal(last, I);
        }
        if (stride == 1) assert_int_equal(count, searchable_box(a, n).count);
        on_grid += count;
      }
    }
    assert_true(on_grid > 0 && on_grid < checked);
  }
  // A zero step keeps all four transitions on the initial configuration.
  Transitions tr;
  assert_true(transition_indices(1234, StepVector{0, 0}, parse_gait("1342"), 9, &tr));
  for (int k = 0; k < 4; ++k) assert_int_equal(tr.index[k], 1234);
  assert_false(transition_indices(0, StepVector{1, 0}, parse_gait("1342"), 9, &tr));
  expect_invalid([&] { transition_indices(0, StepVector{0, 0}, GaitSequence{2, 1, 3, 4}, 9, &tr); },
                 "start with foot 1");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(reference_robot_gives_table_3_3_grid),
      cmocka_unit_test(grid_scales_with_another_geometry_and_n),
      cmocka_unit_test(bad_grid_parameters_are_rejected_by_name),
      cmocka_unit_test(index_follows_eq_3_2_and_round_trips),
      cmocka_unit_test(snake_visits_each_configuration_once_one_step_apart),
      cmocka_unit_test(chunks_tile_the_snake_independently_of_threads),
      cmocka_unit_test(gait_sequences_and_the_reduction_of_fig_3_3),
      cmocka_unit_test(index_shifting_matches_brute_force_on_small_grids),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
