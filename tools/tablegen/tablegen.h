// Gait table generator: picks gaits from the search, samples them densely with the IK, keyframes
// them for the daemon's interpolation, plans entry/exit sequences, and writes C++ table sources.
//
// Two stages so that regeneration is cheap and exact: `select` runs the search (configuration
// table, path evaluation, spin search) for the requests of tables/gaits.json and records each
// chosen gait's defining inputs in a small JSON selection file; `generate` rebuilds every
// trajectory from that file and the robot description alone, so a test can regenerate the
// committed sources and diff them. One header per job:
//   gait_spec.h       requests, gait specs, the selection, generation options
//   selection_json.h  the requests and selection files
//   search_driver.h   select: the search per request, the chosen gait's spec and routes
//   routes.h          entry/exit routes on the grid, off it, and their IK replay
//   keyframes.h       fewest keyframes within the interpolation budget
//   generate.h        generate: cycles, keyframes, sequences of a selection
//   emit_cpp.h        the C++ table source
//   robustness_report.h  a selected gait's margin under servo errors, and its report line
#pragma once

#include "tools/tablegen/emit_cpp.h"
#include "tools/tablegen/gait_spec.h"
#include "tools/tablegen/generate.h"
#include "tools/tablegen/keyframes.h"
#include "tools/tablegen/robustness_report.h"
#include "tools/tablegen/routes.h"
#include "tools/tablegen/search_driver.h"
#include "tools/tablegen/selection_json.h"
