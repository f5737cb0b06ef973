// Stand-only table set for crawl6d builds without generated gait tables: the home pose and
// joint limits of gait/robots/reference.json and no gaits, so the daemon can still stand, jog,
// set and calibrate. Replaced by the generated set (target crawl6_tables_builtin) when it
// exists; tests/firmware/test_daemon.cpp checks pose, limits and hash against the description.
#include "tables/builtin_tables.h"

namespace crawl6::tables {

const TableSet& builtin_table_set() {
  // standing_pose_rad, joint limits and content_hash of gait/robots/reference.json.
  static const TableSet set{"9b95b06188daa610", Pose{{0.0, 0.0, 0.0, 0.0, -0.2617993877991494, -0.2617993877991494}},
                            JointLimits{{-0.523599, -0.523599, -0.523599, -0.523599, -0.785398, -0.785398},
                                        {0.523599, 0.523599, 0.523599, 0.523599, 0.261799, 0.261799}},
                            nullptr, 0};
  return set;
}

}  // namespace crawl6::tables
