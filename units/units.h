// Angle units for every layer: pi and the degree <-> radian conversions. A top-level header-only
// folder with no dependencies, so gait/, hal/, firmware/, host_sim/, tools/ and the tests may all
// include it without one layer including another (gait/ would drag Eigen in, firmware/ the HAL).
#pragma once

namespace crawl6::units {

inline constexpr double kPi = 3.14159265358979323846;
// 180 / pi rounded once: `x * kDegPerRad` and `deg_from_rad(x)` can differ in the last bit, so a
// call site keeps the form it has (tables and simulation outputs are compared bit for bit).
inline constexpr double kDegPerRad = 180.0 / kPi;

// deg * pi / 180, in that order.
constexpr double rad_from_deg(double deg) { return deg * kPi / 180.0; }
// rad * 180 / pi, in that order.
constexpr double deg_from_rad(double rad) { return rad * 180.0 / kPi; }

}  // namespace crawl6::units
