// Shared by the host_sim tests: the reference robot description, loaded once from the source tree.
#pragma once

#include "gait/robot_description.h"
#include "tests/gait/gait_test_support.h"

namespace crawl6::test {

inline const gait::RobotDescription& reference_robot() { return gait::test::reference(); }

}  // namespace crawl6::test
