// Tests of gait/robot_description: the reference file loads with the design's numbers, and broken
// files are rejected with messages naming the file and the field.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "gait/robot_description.h"
#include "tests/gait/gait_test_support.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using crawl6::gait::RobotDescription;
using nlohmann::json;

namespace {

using crawl6::gait::test::reference_path;

json reference_json() {
  std::ifstream in(reference_path());
  assert_true(static_cast<bool>(in));
  std::stringstream ss;
  ss << in.rdbuf();
  return json::parse(ss.str());
}

// Parse `doc` after `edit`; return the error text ("" if it parsed).
std::string error_after(const std::function<void(json&)>& edit) {
  json doc = reference_json();
  edit(doc);
  try {
    crawl6::gait::parse_robot_description(doc.dump(1), "bad.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::function<void(json&)>& edit, const std::string& must_contain) {
  std::string msg = error_after(edit);
  if (msg.find(must_contain) == std::string::npos) {
    std::fprintf(stderr, "expected error containing \"%s\", got \"%s\"\n", must_contain.c_str(),
                 msg.c_str());
    fail();
  }
}

void loads_reference_design_numbers(void** /*state*/) {
  RobotDescription d = crawl6::gait::load_robot_description(reference_path());
  assert_string_equal(d.format.c_str(), "crawl6-robot-description");
  assert_int_equal(d.format_version, 1);
  assert_int_equal(d.content_hash.size(), 16);
  assert_near(d.total_mass_kg(), 1.490, 1e-9);
  assert_near(d.servos[0].axis_point_m.x(), 0.088, 1e-12);
  assert_true(d.servos[4].is_upper && d.servos[5].is_upper && !d.servos[3].is_upper);
  for (int i = 0; i < crawl6::gait::kServoCount; ++i) assert_int_equal(d.servos[i].pwm_channel, i);
  assert_near(d.servos[4].min_angle_rad, -0.785398, 1e-12);
  // Leg 4 hangs from servos 4 and 1 and from upper servo 6.
  assert_int_equal(d.legs[3].servo_a_idx, 3);
  assert_int_equal(d.legs[3].servo_b_idx, 0);
  assert_int_equal(d.legs[3].servo_top_idx, 5);
  assert_int_equal(d.legs[3].links[crawl6::gait::kBLower].servo_idx, 0);
  assert_near(d.legs[1].links[crawl6::gait::kTop].length_m, 0.1539479, 1e-12);
  assert_near(d.rod.length_m, 0.29, 1e-12);
  assert_near(d.rod.foot_radius_m, 0.01, 1e-12);
  assert_near(d.standing_pose_rad[5], -0.2617993877991494, 1e-15);
  assert_near(d.min_clearance_m, 0.005, 1e-12);
}

void hash_ignores_formatting_but_not_content(void** /*state*/) {
  json doc = reference_json();
  std::string h1 = crawl6::gait::parse_robot_description(doc.dump(), "a").content_hash;
  std::string h2 = crawl6::gait::parse_robot_description(doc.dump(4), "b").content_hash;
  assert_string_equal(h1.c_str(), h2.c_str());
  doc["legs"][0]["links"][0]["length_m"] = 0.1060754;
  std::string h3 = crawl6::gait::parse_robot_description(doc.dump(), "c").content_hash;
  assert_true(h1 != h3);
  // FNV-1a 64 reference value: the empty string hashes to the offset basis.
  assert_string_equal(crawl6::gait::fnv1a64_hex("").c_str(), "cbf29ce484222325");
  assert_string_equal(crawl6::gait::fnv1a64_hex("a").c_str(), "af63dc4c8601ec8c");
}

void rejects_bad_values_naming_the_field(void** /*state*/) {
  expect_error([](json& d) { d["legs"][2]["links"][4]["length_m"] = -0.1; },
               "bad.json: legs[2].links[4].length_m: must be > 0, got -0.1");
  expect_error([](json& d) { d["servos"][4]["limits_rad"] = {0.2, -0.2}; },
               "bad.json: servos[4].limits_rad: must be ordered");
  expect_error([](json& d) { d["legs"][0]["links"][1]["mass_kg"] = -0.008; },
               "legs[0].links[1].mass_kg: must be >= 0");
  expect_error([](json& d) { d["base"]["mass_kg"] = -1; }, "base.mass_kg: must be >= 0");
  expect_error([](json& d) { d["rod"]["length_m"] = 0; }, "rod.length_m: must be > 0");
  expect_error([](json& d) { d["legs"][1]["links"][0]["rod_s_m"] = 0.5; },
               "legs[1].links[0].rod_s_m: must be in [0, 0.29], got 0.5");
  expect_error([](json& d) { d["standing_pose_rad"][4] = 0.5; }, "standing_pose_rad[4]: must be in");
  expect_error([](json& d) { d["servos"][2]["pwm_channel"] = 16; },
               "servos[2].pwm_channel: must be in [0, 15], got 16");
  expect_error([](json& d) { d["servos"][2]["pwm_channel"] = 0; },
               "servos[2].pwm_channel: channel 0 is already used");
  expect_error([](json& d) { d["servos"][0]["axis"] = {0, 0, 0}; }, "servos[0].axis: must be a non-zero");
}

void rejects_bad_types_and_counts(void** /*state*/) {
  expect_error([](json& d) { d["legs"][3]["links"][2]["length_m"] = "long"; },
               "legs[3].links[2].length_m: must be a number, got string");
  expect_error([](json& d) { d["servos"][0]["axis_point_m"] = {0.088, 0.0}; },
               "servos[0].axis_point_m: must have 3 elements, got 2");
  expect_error([](json& d) { d["servos"].erase(5); }, "servos: must have 6 elements, got 5");
  expect_error([](json& d) { d["legs"][0]["links"].erase(4); }, "legs[0].links: must have 5 elements");
  expect_error([](json& d) { d["rod"].erase("foot_radius_m"); }, "rod.foot_radius_m: missing");
  expect_error([](json& d) { d["rod"]["foot_radus_m"] = 0.01; }, "rod.foot_radus_m: unknown key");
  expect_error([](json& d) { d["format_version"] = 2; }, "format_version: unsupported version 2");
  expect_error([](json& d) { d["format_version"] = 1.5; }, "format_version: must be an integer");
  expect_error([](json& d) { d["format"] = "urdf"; }, "format: must be \"crawl6-robot-description\"");
  std::string msg;
  try {
    crawl6::gait::parse_robot_description("{\"format\": ", "trunc.json");
  } catch (const std::runtime_error& e) {
    msg = e.what();
  }
  assert_true(msg.find("trunc.json: (root): not valid JSON") == 0);
  msg.clear();
  try {
    crawl6::gait::load_robot_description("/nonexistent/robot.json");
  } catch (const std::runtime_error& e) {
    msg = e.what();
  }
  assert_string_equal(msg.c_str(), "/nonexistent/robot.json: cannot open robot description file");
}

void rejects_links_inconsistent_with_topology(void** /*state*/) {
  expect_error([](json& d) { d["legs"][0]["links"][4]["servo"] = 6; },
               "legs[0].links[4].servo: must be 5");
  expect_error([](json& d) { d["legs"][3]["servo_b"] = 3; }, "legs[3].servo_b: must be 1 for leg 4");
  expect_error([](json& d) { std::swap(d["legs"][1]["links"][0], d["legs"][1]["links"][2]); },
               "legs[1].links[0].name: must be \"a_upper\"");
  expect_error([](json& d) { d["servos"][4]["role"] = "lower"; }, "servos[4].role: servo 5 must be \"upper\"");
  expect_error([](json& d) { d["legs"][2]["index"] = 2; }, "legs[2].index: must be 3");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(loads_reference_design_numbers),
      cmocka_unit_test(hash_ignores_formatting_but_not_content),
      cmocka_unit_test(rejects_bad_values_naming_the_field),
      cmocka_unit_test(rejects_bad_types_and_counts),
      cmocka_unit_test(rejects_links_inconsistent_with_topology),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
