// Drive mapping: a (speed, turn rate) request -> the nearest compiled gait, from gait metadata.
//
// Written against each gait's step_m / rotation_rad per cycle (never its name), so turning
// gaits added to the tables later are picked by the same rule. Pure functions over a TableSet;
// the socket thread calls them, the real-time loop never does.
#pragma once

#include <cstddef>

#include "tables/gait_table.h"

namespace crawl6::firmware {

// A drive gait moves along its own x axis and/or turns: a gait whose lateral step per cycle
// exceeds both its forward step and a quarter of the set's largest forward step is a crab
// (drive has no lateral axis, so V W can never ask for one).
bool is_drive_gait(const tables::TableSet& set, std::size_t gait);

// Largest |forward speed| and |turn rate| over the drive gaits at their default periods:
// what the fractions 1 and -1 mean. Zero when no drive gait moves along that axis.
struct DriveAxes {
  double max_speed_m_s = 0.0;
  double max_turn_rad_s = 0.0;
};
DriveAxes drive_axes(const tables::TableSet& set);

// A gait's place in the normalised (v, w) plane: forward speed and turn rate at its default
// period divided by the axes' maxima (so straight ahead is near (1, 0), a spin near (0, +-1)).
struct DrivePoint {
  double v = 0.0;
  double w = 0.0;
};
DrivePoint drive_point(const tables::TableSet& set, std::size_t gait, const DriveAxes& axes);

struct DriveChoice {
  int gait = -1;            // -1: stop (the request was zero, or no drive gait exists)
  int untrimmed_gait = -1;  // the choice without the heading trim
  bool trim_applied = false;  // a straight request that the trim considered (w == 0, v != 0)
};

// The drive gait for a request of fractions (v_frac, w_frac) in [-1, 1]: the request is
// first scaled out to the edge of the [-1, 1] square (its size is the pace, see
// drive_period_s, not a reason to prefer a slower-looking gait), then the nearest drive gait
// in the normalised plane wins (Euclidean; ties go to the gait listed first); (0, 0) is stop.
// Heading trim (trim_rad_per_cycle, a robot's measured drift to cancel, from the calibration):
// a straight request (w_frac == 0) then takes, among the drive gaits going the same way with at
// least half the untrimmed choice's step, the one whose rotation per cycle is nearest the trim;
// the untrimmed choice wins ties, so with no turning gait that way the result stays straight.
DriveChoice choose_drive_gait(const tables::TableSet& set, double v_frac, double w_frac, double trim_rad_per_cycle);

// The pace of a request: the gait's default period divided by max(|v_frac|, |w_frac|) (a full
// request walks at the default period, half of it twice as long per cycle), clamped to the
// gait's [min_period_s, max_period_s]. A request of 0 gives the default.
double drive_period_s(const tables::GaitTable& gait, double v_frac, double w_frac);

}  // namespace crawl6::firmware
