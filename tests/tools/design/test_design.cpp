// tools/design in process: parameters -> description keeps the parallelogram pairs, the 180 deg
// symmetry and validity; a 90 deg symmetric candidate is rejected as singular; the shipped v2 loads
// and is what its parameters build; bounds files with
// errors name key and range; the journal's metrics text round-trips exactly.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gait/kinematics.h"
#include "gait/robot_description.h"
#include "tests/support/test_helpers.h"
#include "tools/design/evaluate.h"
#include "tools/design/geometry.h"
#include "tools/design/settings.h"

namespace design = crawl6::tools::design;
namespace g = crawl6::gait;
using nlohmann::json;

namespace {

json reference_json() {
  return json::parse(crawl6::test::slurp(crawl6::test::source_dir() + "/gait/robots/reference.json"));
}

Eigen::Vector3d v3(const json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

// Deterministic pseudo-random numbers (splitmix64) for parameter vectors inside the shipped bounds.
struct Rng {
  uint64_t s;
  double uniform() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
  }
};

void rebuilding_the_reference_from_its_parameters_gives_the_reference(void**) {
  const json ref = reference_json();
  const json back = design::build_description(ref, design::extract_params(ref));
  g::parse_robot_description(back.dump(), "rebuilt");
  for (int leg = 0; leg < 4; ++leg) {
    for (int k = 0; k < 5; ++k) {
      const json& a = ref["legs"][leg]["links"][k];
      const json& b = back["legs"][leg]["links"][k];
      // The reference's numbers are rounded to 1e-6 m (points) and 1e-7 m (lengths).
      assert_true((v3(a["point_on_servo_link_at_q0_m"]) - v3(b["point_on_servo_link_at_q0_m"])).norm() < 2e-6);
      assert_near(a["length_m"].get<double>(), b["length_m"].get<double>(), 2e-6);
      assert_near(a["rod_s_m"].get<double>(), b["rod_s_m"].get<double>(), 1e-12);
    }
    assert_true((v3(ref["legs"][leg]["foot_centre_at_standing_pose_m"]) - v3(back["legs"][leg]["foot_centre_at_standing_pose_m"])).norm() < 1e-9);
  }
  for (int j = 0; j < 6; ++j)
    assert_true((v3(ref["servos"][j]["link_com_at_q0_m"]) - v3(back["servos"][j]["link_com_at_q0_m"])).norm() < 2e-6);
  assert_near(ref["standing_base_height_m"].get<double>(), back["standing_base_height_m"].get<double>(), 1e-12);
}

void every_candidate_keeps_parallelograms_and_180_degree_symmetry(void**) {
  const json ref = reference_json();
  const std::vector<double> p0 = design::extract_params(ref);
  const design::Settings s = design::load_settings(crawl6::test::source_dir() + "/tools/design/default.toml", p0);
  Rng rng{42};
  int assembled = 0;
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<double> free;
    for (const design::FreeParam& f : s.free) free.push_back(f.min + rng.uniform() * (f.max - f.min));
    const std::vector<double> p = design::full_params(s, p0, free);
    const json d = design::build_description(ref, p);
    const g::RobotDescription rd = g::parse_robot_description(d.dump(), "candidate");  // validation passes
    const double spacing = p[design::param_index("pair_spacing_m")];
    for (int leg = 0; leg < 4; ++leg) {
      const g::LegDescription& L = rd.legs[leg];
      for (int pair = 0; pair < 2; ++pair) {  // a_upper/a_lower, b_upper/b_lower
        const g::LinkDescription& up = L.links[2 * pair];
        const g::LinkDescription& lo = L.links[2 * pair + 1];
        assert_true((up.servo_point_at_q0_m - lo.servo_point_at_q0_m - Eigen::Vector3d(0, 0, spacing)).norm() < 1e-12);
        assert_near(up.rod_s_m - lo.rod_s_m, spacing, 1e-12);
        assert_near(up.length_m, lo.length_m, 1e-12);
      }
      // Leg i+2 is leg i turned by 180 deg about z; servo i+2 is servo i turned.
      const g::LegDescription& T = rd.legs[(leg + 2) % 4];
      for (int k = 0; k < 5; ++k) {
        const Eigen::Vector3d a = L.links[k].servo_point_at_q0_m, b = T.links[k].servo_point_at_q0_m;
        assert_true((Eigen::Vector3d(-a.x(), -a.y(), a.z()) - b).norm() < 1e-12);
        assert_near(L.links[k].length_m, T.links[k].length_m, 1e-12);
        assert_near(L.links[k].rod_s_m, T.links[k].rod_s_m, 1e-12);
      }
    }
    for (int j = 0; j < 2; ++j)
      assert_true((rd.servos[j].axis_point_m + rd.servos[j + 2].axis_point_m).norm() < 1e-12);
    // Where the standing pose assembles, the rods stay vertical at any motor angles (the
    // parallelograms' purpose) and the feet sit where the parameters put them.
    try {
      const g::Kinematics kin(rd);
      ++assembled;
      for (int leg = 0; leg < 4; ++leg)
        assert_true((kin.home_fk().legs[leg].foot_centre_m - rd.legs[leg].foot_centre_at_standing_pose_m).norm() < 1e-9);
      g::MotorAngles q;
      for (int i = 0; i < 6; ++i) q[i] = rd.standing_pose_rad[i] + (rng.uniform() - 0.5) * 0.2;
      const g::FkResult fk = kin.forward(q);
      if (fk.report.converged) {
        for (int leg = 0; leg < 4; ++leg) assert_true((fk.legs[leg].rod_direction - Eigen::Vector3d(0, 0, 1)).norm() < 1e-9);
      }
    } catch (const std::runtime_error&) {
      // A candidate whose standing pose does not assemble is penalised by the evaluation.
    }
  }
  assert_true(assembled >= 6);
}

void ninety_degree_symmetric_candidate_is_rejected_as_singular(void**) {
  const json ref = reference_json();
  std::vector<double> p = design::extract_params(ref);
  auto at = [&](const char* n) -> double& { return p[design::param_index(n)]; };
  // Legs 2/4 made legs 1/3 turned by 90 deg: same arms (angles + 90), same top link and pose.
  for (const char* f : {"_arm_radius_m", "_pin_z_m", "_rod_s_m"}) {
    at((std::string("a24") + f).c_str()) = at((std::string("a13") + f).c_str());
    at((std::string("b24") + f).c_str()) = at((std::string("b13") + f).c_str());
  }
  at("a24_arm_angle_deg") = at("a13_arm_angle_deg") + 90.0;
  at("b24_arm_angle_deg") = at("b13_arm_angle_deg") + 90.0;
  for (const char* f : {"_arm_radius_m", "_arm_offset_deg", "_pin_z_m", "_rod_s_m"})
    at((std::string("top6") + f).c_str()) = at((std::string("top5") + f).c_str());
  at("standing_upper6_deg") = at("standing_upper5_deg");
  const design::Settings s = design::parse_settings("[parameters]\nfoot_xy_m = { min = 0.1, max = 0.12 }\n", "inline.toml",
                                                    design::extract_params(ref));
  const design::Metrics m = design::evaluate_description(design::build_description(ref, p), s, 3, design::Collective{}, 1);
  assert_int_equal(m.status, 2);
  expect_contains(m.problem, "near-singular");
  assert_true(!(m.type1_standing <= 1e6));
  assert_true(m.objective <= -1000.0);
  // The reference itself passes the same checks.
  const design::Metrics r = design::evaluate_description(ref, s, 3, design::Collective{}, 1);
  assert_int_equal(r.status, 0);
  assert_true(r.type1_standing < 5.0);
}

void bounds_file_errors_name_key_and_range(void**) {
  const std::vector<double> ref = design::extract_params(reference_json());
  struct Case {
    const char* toml;
    const char* want;
  } cases[] = {
      {"[parameters]\nfoo_m = { min = 0, max = 1 }\n", "bad.toml: parameters.foo_m: unknown parameter"},
      {"[parameters]\npivot_radius_m = { min = 0.05, max = 0.1 }\n",
       "bad.toml: parameters.pivot_radius_m.min: 0.05 outside the allowed range [0.06, 0.12]"},
      {"[parameters]\npivot_radius_m = { min = 0.1, max = 0.09 }\n", "parameters.pivot_radius_m: min 0.1 must be < max 0.09"},
      {"[parameters]\npivot_radius_m = { min = 0.09, max = 0.1 }\n", "must contain the template's value 0.088"},
      {"[parameters]\npivot_radius_m = { min = 0.08 }\n", "parameters.pivot_radius_m: needs both min and max"},
      {"[parameters]\npivot_radius_m = { min = 0.08, max = 0.1, step = 1 }\n", "parameters.pivot_radius_m.step: unknown key"},
      {"[grid]\nscreen_n = 2\n[parameters]\nfoot_xy_m = { min = 0.1, max = 0.12 }\n",
       "bad.toml: grid.screen_n: 2 outside the allowed range [3, 9]"},
      {"[weights]\nspin_margin_per_mm = \"high\"\n", "bad.toml: weights.spin_margin_per_mm: must be a number"},
      {"[wieghts]\n", "bad.toml: wieghts: unknown key (allowed: grid, weights, spin, checks, parameters)"},
      {"[grid]\nscreen_n = 5\n", "bad.toml: parameters: no free parameter"},
      {"[grid\n", "bad.toml:1:"},
  };
  for (const Case& c : cases) {
    std::string msg;
    try {
      design::parse_settings(c.toml, "bad.toml", ref);
    } catch (const std::runtime_error& e) {
      msg = e.what();
    }
    expect_contains(msg, c.want);
  }
}

void metrics_text_round_trips_exactly(void**) {
  design::Metrics m;
  m.status = 2;
  m.n = 9;
  m.feasible_configs = 156790;
  m.grid_configs = 531441;
  m.transition_margin_m = 0.1 + 1e-17;
  m.best_sequence = 3;
  m.best_mx = -4;
  m.spin_found[1] = true;
  m.spin_margin_m[1] = -0.0055;
  m.type1_standing = INFINITY;
  m.sequence_margin_m[5] = 1.0 / 3.0;
  m.sequence_feasible[2] = 7;
  m.problem = "standing pose: a | b\nc";
  m.objective = -1000.0;
  design::Metrics b;
  assert_true(design::metrics_from_text(design::metrics_to_text(m), &b));
  assert_string_equal(design::metrics_to_text(b).c_str(), design::metrics_to_text(m).c_str());
  assert_true(b.transition_margin_m == m.transition_margin_m && b.sequence_margin_m[5] == m.sequence_margin_m[5]);
  assert_true(std::isinf(b.type1_standing));
  assert_false(design::metrics_from_text("2 9 garbage", &b));
}

// 1 when a and b have the same structure and strings, and numbers within tol.
int same_numbers(const json& a, const json& b, double tol) {
  if (a.is_number() && b.is_number()) return std::fabs(a.get<double>() - b.get<double>()) <= tol;
  if (a.type() != b.type() || a.size() != b.size()) return 0;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      if (!b.contains(it.key()) || !same_numbers(it.value(), b[it.key()], tol)) return 0;
    return 1;
  }
  if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i)
      if (!same_numbers(a[i], b[i], tol)) return 0;
    return 1;
  }
  return a == b;
}

void shipped_v2_description_loads_and_is_what_its_parameters_build(void**) {
  const std::string path = crawl6::test::source_dir() + "/gait/robots/reference-v2.json";
  const g::RobotDescription rd = g::load_robot_description(path);
  const g::Kinematics kin(rd);  // the standing pose assembles
  const json v2 = json::parse(crawl6::test::slurp(path));
  const json back = design::build_description(v2, design::extract_params(v2));
  // Same document up to floating-point round-off of the angle <-> point conversions.
  assert_int_equal(same_numbers(v2, back, 1e-12), 1);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(rebuilding_the_reference_from_its_parameters_gives_the_reference),
      cmocka_unit_test(every_candidate_keeps_parallelograms_and_180_degree_symmetry),
      cmocka_unit_test(ninety_degree_symmetric_candidate_is_rejected_as_singular),
      cmocka_unit_test(bounds_file_errors_name_key_and_range),
      cmocka_unit_test(metrics_text_round_trips_exactly),
      cmocka_unit_test(shipped_v2_description_loads_and_is_what_its_parameters_build),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
