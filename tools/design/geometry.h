// Design parameters of a crawl6 geometry and the map parameters -> robot description: every
// candidate keeps the parallelogram pairs, the 180 deg symmetry and the topology by construction
// (the link lengths and dependent points are derived, never free).
//
// Frames: base frame B at the standing pose (robot_description.h). Legs 1, 3 share one set of
// parameters and legs 2, 4 another (leg i+2 = leg i turned by 180 deg about z); the two sets are
// independent, so 90 deg and mirror symmetry are not imposed (the evaluation rejects a candidate
// whose standing pose is Type-1 near-singular, which is what such symmetry would cause).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace crawl6::tools::design {

struct ParamSpec {
  const char* name;      // key in the bounds file, e.g. "pivot_radius_m"
  double hard_min;       // buildable range: bounds outside it are refused
  double hard_max;
  const char* meaning;   // one line for --list-params and the README
};

// Every parameter, in the order of a full parameter vector.
const std::vector<ParamSpec>& param_specs();
// Index of `name` in param_specs(), -1 if unknown.
int param_index(const std::string& name);

// Parameters of a description that has the crawl6 design symmetries (the reference does): inverse
// of build_description for such a template. Throws std::runtime_error naming the field when the
// template lacks a field this map reads.
std::vector<double> extract_params(const nlohmann::json& tmpl);

// The template with every geometric field recomputed from `p` (servo pivots, pins, rod pins, link
// lengths, standing feet, standing pose, base CoM, servo-link CoMs); masses, capsules, channels,
// limits and the rod stay. Throws std::runtime_error when p breaks a structural rule (a rod pin off
// the rod, a parameter outside its buildable range) naming the parameter.
nlohmann::json build_description(const nlohmann::json& tmpl, const std::vector<double>& p);

}  // namespace crawl6::tools::design
